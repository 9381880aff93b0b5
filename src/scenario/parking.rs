//! Parking lot: a two-way entry road (1 lane per direction, 20 m), an aisle with 8
//! parking spaces (4 per side, each 8 m deep and 3.5 m wide), then a T-junction with two
//! exits (MetaDrive's `MAParkingLot`).
//!
//! Two things differ from MetaDrive because SUMO cannot reverse:
//! - a space is two overlapping one-lane edges on the same 8 m x 3.5 m footprint: one the
//!   car drives in by (`space_<side><k>_in`, aisle to back wall), one it leaves by
//!   (`space_<side><k>_out`, back wall to aisle). A car parked in a space stands on the
//!   leave edge facing the aisle, so it drives out forwards instead of backing out;
//! - the aisle is one junction with an explicit outline (the 7 m wide lane area between
//!   the spaces), so every space opens directly onto it and SUMO builds the turns into
//!   and out of each space as internal lanes of that junction.

use super::geometry::Point;
use super::plain_xml::{NodeType, PlainNet, LANE_WIDTH};

/// Length of the entry road (west of the aisle).
pub const ENTRY_LENGTH: f64 = 20.0;
/// Length of the aisle along x.
pub const AISLE_LENGTH: f64 = 24.0;
/// Space depth (across the aisle) and the number of spaces per side.
pub const SPACE_DEPTH: f64 = 8.0;
pub const SPACES_PER_SIDE: u32 = 4;
/// Length of the link from the aisle to the T-junction's centre.
pub const LINK_LENGTH: f64 = 14.0;
/// Distance from the T-junction's centre to the end of each exit arm.
pub const EXIT_ARM: f64 = 30.0;

/// The x of space `k`'s centre line (the spaces are centred on the aisle).
fn space_x(k: u32) -> f64 {
    let row = SPACES_PER_SIDE as f64 * LANE_WIDTH;
    ENTRY_LENGTH + (AISLE_LENGTH - row) / 2.0 + (k as f64 + 0.5) * LANE_WIDTH
}

/// Space ids in a fixed order: north side west to east, then south side west to east.
pub fn space_ids() -> Vec<String> {
    ["n", "s"]
        .iter()
        .flat_map(|side| (0..SPACES_PER_SIDE).map(move |k| format!("{side}{k}")))
        .collect()
}

/// The plain network.
pub fn plain() -> PlainNet {
    let mut net = PlainNet::default();
    let half = LANE_WIDTH; // one lane per direction: the aisle is 7 m wide
    let (x0, x1) = (ENTRY_LENGTH, ENTRY_LENGTH + AISLE_LENGTH);
    let tx = x1 + LINK_LENGTH;
    net.node("w", 0.0, 0.0, NodeType::Priority);
    let lot = net.node("lot", (x0 + x1) / 2.0, 0.0, NodeType::Unregulated);
    lot.shape = Some(vec![
        Point::new(x0, -half),
        Point::new(x1, -half),
        Point::new(x1, half),
        Point::new(x0, half),
        Point::new(x0, -half),
    ]);
    net.node("t", tx, 0.0, NodeType::Unregulated);
    net.node("north", tx, EXIT_ARM, NodeType::Priority);
    net.node("south", tx, -EXIT_ARM, NodeType::Priority);

    // Roads, each one lane per direction.
    let roads = [
        ("entry_in", "w", "lot"),
        ("entry_out", "lot", "w"),
        ("link_in", "lot", "t"),
        ("link_out", "t", "lot"),
        ("north_out", "t", "north"),
        ("north_in", "north", "t"),
        ("south_out", "t", "south"),
        ("south_in", "south", "t"),
    ];
    for (id, from, to) in roads {
        net.edge(id, from, to, 1);
    }
    // Spaces: explicit geometry from the aisle's side line to the back wall.
    for id in space_ids() {
        let (side, k) = id.split_at(1);
        let k: u32 = k.parse().expect("space ids are <side><digit>");
        let sign = if side == "n" { 1.0 } else { -1.0 };
        let x = space_x(k);
        let (front, back) = (
            Point::new(x, sign * half),
            Point::new(x, sign * (half + SPACE_DEPTH)),
        );
        // Two dead-end nodes at the same spot, one per edge: with a shared node netconvert
        // would treat the pair as a two-way road and pull their ends apart.
        net.node(
            &format!("space_{id}_end"),
            back.x,
            back.y,
            NodeType::DeadEnd,
        );
        net.node(
            &format!("space_{id}_start"),
            back.x,
            back.y,
            NodeType::DeadEnd,
        );
        let e_in = net.edge(
            &format!("space_{id}_in"),
            "lot",
            &format!("space_{id}_end"),
            1,
        );
        e_in.shape = Some(vec![front, back]);
        e_in.centred = true;
        let e_out = net.edge(
            &format!("space_{id}_out"),
            &format!("space_{id}_start"),
            "lot",
            1,
        );
        e_out.shape = Some(vec![back, front]);
        e_out.centred = true;
    }
    // The aisle: from the entry and from the T-junction into every space and through;
    // out of every space to both ends.
    for id in space_ids() {
        let (e_in, e_out) = (format!("space_{id}_in"), format!("space_{id}_out"));
        net.connect("entry_in", 0, &e_in, 0);
        net.connect("link_out", 0, &e_in, 0);
        net.connect(&e_out, 0, "entry_out", 0);
        net.connect(&e_out, 0, "link_in", 0);
    }
    net.connect("entry_in", 0, "link_in", 0);
    net.connect("link_out", 0, "entry_out", 0);
    // The T-junction: the aisle turns into either exit; the exits lead into the aisle
    // and across to each other.
    net.connect("link_in", 0, "north_out", 0);
    net.connect("link_in", 0, "south_out", 0);
    net.connect("north_in", 0, "link_out", 0);
    net.connect("north_in", 0, "south_out", 0);
    net.connect("south_in", 0, "link_out", 0);
    net.connect("south_in", 0, "north_out", 0);
    net
}
