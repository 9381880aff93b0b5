//! Intersection: an unsignalised 4-way junction, 2 lanes per direction, 60 m arms, turn
//! radius 10 m, destination any arm including the one the agent came from (U-turns).
//!
//! The junction is `unregulated`: SUMO computes no right of way there, so its junction
//! model never makes a vehicle wait. Agents run with speed mode 0 and would ignore it
//! anyway, but SUMO-driven vehicles (tests, baselines, replays) behave the same way, and
//! all right of way is decided by the drivers, as in MetaDrive. Collisions are still
//! detected (`--collision.check-junctions`).

use super::plain_xml::{NodeType, PlainNet};

/// Distance from the centre to each arm's outer end. The junction (7 m half-width plus
/// the 10 m radius) takes about 17 m, leaving 60 m of lane per arm.
pub const ARM_END: f64 = 77.0;
/// The turning radius (MetaDrive's intersection radius).
pub const TURN_RADIUS: f64 = 10.0;

/// Arms in counter-clockwise order, with the direction from the centre to their end.
const ARMS: [(&str, f64, f64); 4] = [
    ("e", 1.0, 0.0),
    ("n", 0.0, 1.0),
    ("w", -1.0, 0.0),
    ("s", 0.0, -1.0),
];

/// The plain network.
pub fn plain() -> PlainNet {
    let mut net = PlainNet::default();
    net.node("c", 0.0, 0.0, NodeType::Unregulated).radius = Some(TURN_RADIUS);
    for (arm, dx, dy) in ARMS {
        net.node(arm, dx * ARM_END, dy * ARM_END, NodeType::Priority);
    }
    for (arm, _, _) in ARMS {
        net.edge(&format!("{arm}_in"), arm, "c", 2);
        net.edge(&format!("{arm}_out"), "c", arm, 2);
    }
    for (i, (arm, _, _)) in ARMS.iter().enumerate() {
        let from = format!("{arm}_in");
        // Coming in from arm i (heading towards the centre), the arm on the right is the
        // next one counter-clockwise, straight on is opposite, left is the one before.
        let right = format!("{}_out", ARMS[(i + 1) % 4].0);
        let straight = format!("{}_out", ARMS[(i + 2) % 4].0);
        let left = format!("{}_out", ARMS[(i + 3) % 4].0);
        let back = format!("{arm}_out");
        net.connect(&from, 0, &right, 0);
        net.connect(&from, 0, &straight, 0);
        net.connect(&from, 1, &straight, 1);
        net.connect(&from, 1, &left, 1);
        net.connect(&from, 1, &back, 1);
    }
    net
}
