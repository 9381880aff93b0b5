//! Tollgate: a two-way road, 3 lanes per direction for 70 m, widening to 8 toll lanes,
//! a 10 m toll block with a booth on every other lane (4 open booth lanes per
//! direction), merging back to 3 lanes for 70 m (MetaDrive's `MATollgate`).
//!
//! The widening and the merge are two 10 m steps each (3 -> 5 -> 8 lanes and back),
//! because SUMO changes lane counts only at nodes. In the toll block the booth lanes
//! exist (so the road keeps its full width) but are closed to every vehicle class:
//! SUMO-driven vehicles never use them, and the scenario reads them as booth obstacles.

use super::plain_xml::PlainNet;

/// `(section, x where it ends, lane count)` for the eastbound direction, west to east.
const SECTIONS: [(&str, f64, u32); 7] = [
    ("in", 70.0, 3),
    ("widen", 80.0, 5),
    ("plaza_in", 90.0, 8),
    ("toll", 100.0, 8),
    ("plaza_out", 110.0, 8),
    ("narrow", 120.0, 5),
    ("out", 190.0, 3),
];

/// Lanes of the toll block that hold a booth: 1, 3, 5, 7 (the innermost lane too, so
/// the booths also separate the two directions). Open lanes are 0, 2, 4, 6.
pub const BOOTH_LANES: [u32; 4] = [1, 3, 5, 7];

/// The plain network.
pub fn plain() -> PlainNet {
    let mut net = PlainNet::default();
    net.straight_chain(SECTIONS.iter().map(|(_, x, _)| *x));
    let last = SECTIONS.len();
    for (i, (name, _, lanes)) in SECTIONS.iter().enumerate() {
        let e = net.edge(
            &format!("eb_{name}"),
            &format!("n{i}"),
            &format!("n{}", i + 1),
            *lanes,
        );
        if *name == "toll" {
            e.closed_lanes = BOOTH_LANES.to_vec();
        }
    }
    for (i, (name, _, lanes)) in SECTIONS.iter().enumerate() {
        let (from, to) = (last - i, last - i - 1);
        let e = net.edge(
            &format!("wb_{name}"),
            &format!("n{from}"),
            &format!("n{to}"),
            *lanes,
        );
        if *name == "toll" {
            e.closed_lanes = BOOTH_LANES.to_vec();
        }
    }
    for dir in ["eb", "wb"] {
        for pair in SECTIONS.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let (from, to) = (format!("{dir}_{}", a.0), format!("{dir}_{}", b.0));
            match (a.0, b.0) {
                // Into the booths: each lane feeds the open booth lane at or right of it.
                (_, "toll") => {
                    for lane in 0..a.2 {
                        net.connect(&from, lane, &to, lane - lane % 2);
                    }
                }
                // Out of the booths: each open lane spreads onto its own and the next lane.
                ("toll", _) => {
                    for lane in (0..a.2).filter(|l| !BOOTH_LANES.contains(l)) {
                        net.connect(&from, lane, &to, lane);
                        net.connect(&from, lane, &to, lane + 1);
                    }
                }
                _ => net.connect_aligned_left(&from, a.2, &to, b.2),
            }
        }
    }
    net
}
