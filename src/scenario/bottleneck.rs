//! Bottleneck: a two-way road, 4 lanes per direction for 60 m, a taper to a 20 m
//! single-lane neck, a taper back to 4 lanes, 60 m (MetaDrive's `MABottleneck`).
//!
//! SUMO changes lane counts only at nodes, so each taper is two 10 m edges (3 lanes,
//! then 2): the road narrows in 3.5 m steps from its outer side, and the neck lane lies
//! next to the centre line, as in the reference.

use super::plain_xml::PlainNet;

/// `(x where the section ends, lane count)` for the eastbound direction, west to east.
const SECTIONS: [(&str, f64, u32); 7] = [
    ("in", 60.0, 4),
    ("taper3", 70.0, 3),
    ("taper2", 80.0, 2),
    ("neck", 100.0, 1),
    ("widen2", 110.0, 2),
    ("widen3", 120.0, 3),
    ("out", 180.0, 4),
];

/// The plain network.
pub fn plain() -> PlainNet {
    let mut net = PlainNet::default();
    net.straight_chain(SECTIONS.iter().map(|(_, x, _)| *x));
    let last = SECTIONS.len();
    for (i, (name, _, lanes)) in SECTIONS.iter().enumerate() {
        net.edge(
            &format!("eb_{name}"),
            &format!("n{i}"),
            &format!("n{}", i + 1),
            *lanes,
        );
    }
    // Westbound runs the same sections in reverse order: its `in` is the eastern 60 m.
    for (i, (name, _, lanes)) in SECTIONS.iter().enumerate() {
        let (from, to) = (last - i, last - i - 1);
        net.edge(
            &format!("wb_{name}"),
            &format!("n{from}"),
            &format!("n{to}"),
            *lanes,
        );
    }
    for dir in ["eb", "wb"] {
        for pair in SECTIONS.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            net.connect_aligned_left(
                &format!("{dir}_{}", a.0),
                a.2,
                &format!("{dir}_{}", b.0),
                b.2,
            );
        }
    }
    net
}
