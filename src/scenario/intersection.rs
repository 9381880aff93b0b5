//! Intersection: an unsignalised 4-way junction, 2 lanes per direction, 60 m arms, turn
//! radius 10 m, destination any arm including the one the agent came from (U-turns).
//!
//! The junction is `unregulated`: SUMO computes no right of way there, so its junction
//! model never makes a vehicle wait. Agents run with speed mode 0 and would ignore it
//! anyway, but SUMO-driven vehicles (tests, baselines, replays) behave the same way, and
//! all right of way is decided by the drivers, as in MetaDrive. Collisions are still
//! detected (`--collision.check-junctions`).

use super::geometry::Point;
use super::plain_xml::{NodeType, PlainNet};

/// Distance from the centre to each arm's outer end. The junction (7 m half-width plus
/// the 10 m radius) takes about 17 m, leaving 60 m of lane per arm.
pub const ARM_END: f64 = 77.0;
/// The turning radius (MetaDrive's intersection radius).
pub const TURN_RADIUS: f64 = 10.0;

/// Distance from the centre to the junction's border on each arm (7 m road half-width
/// plus the turn radius).
const JUNCTION_BORDER: f64 = 7.0 + TURN_RADIUS;
/// Lateral offset of the inner lanes (index 1) from the centre line.
const INNER_LANE_OFFSET: f64 = 1.75;
/// Radius of the U-turn loop.
const UTURN_RADIUS: f64 = 5.0;
/// How far into the junction the U-turn loop's centre lies.
const UTURN_DEPTH: f64 = 12.0;
/// Straight run at the end of a U-turn, so the car leaves the junction aligned with its lane.
const UTURN_EXIT_STRAIGHT: f64 = 4.5;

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
        let (_, dx, dy) = ARMS[i];
        net.connect_shaped(&from, 1, &back, 1, uturn_shape(dx, dy));
    }
    net
}

/// The U-turn of the arm pointing `(dx, dy)` from the centre, as a keyhole loop inside the
/// junction: a swerve to the right, a loop of radius [`UTURN_RADIUS`] to the left, a swerve
/// back and a straight run out.
///
/// netconvert's own U-turn is a half circle of radius 1.75 m at the junction's mouth (the
/// distance between the two inner lanes): a 4.5 m car cannot follow it, and when its front
/// reaches the outgoing lane its body still lies across the centre line, so a car that
/// follows its lane would be out of road there (README "Environment"). netconvert 1.15
/// cannot take this shape itself (it cuts a custom shape where it meets the junction's
/// border, and both ends of a U-turn lie on the same border line), so the generator puts
/// it into the network afterwards.
fn uturn_shape(dx: f64, dy: f64) -> Vec<Point> {
    // Arm frame: u runs from the junction's border towards the centre, v across, with the
    // incoming inner lane at v = -1.75 and the outgoing one at v = +1.75.
    let to_world = |u: f64, v: f64| {
        let (nx, ny) = (dy, -dx);
        Point::new(
            dx * (JUNCTION_BORDER - u) + nx * v,
            dy * (JUNCTION_BORDER - u) + ny * v,
        )
    };
    let blend = |t: f64| (1.0 - (std::f64::consts::PI * t).cos()) / 2.0;
    let (r, c, w) = (UTURN_RADIUS, UTURN_DEPTH, INNER_LANE_OFFSET);
    let mut pts = Vec::new();
    const SWERVE_POINTS: usize = 12;
    for k in 0..SWERVE_POINTS {
        let t = k as f64 / SWERVE_POINTS as f64;
        pts.push(to_world(c * t, -w - (r - w) * blend(t)));
    }
    const LOOP_POINTS: usize = 16;
    for k in 0..LOOP_POINTS {
        let phi = std::f64::consts::PI * k as f64 / LOOP_POINTS as f64;
        pts.push(to_world(c + r * phi.sin(), -r * phi.cos()));
    }
    let back = c - UTURN_EXIT_STRAIGHT;
    for k in 0..=SWERVE_POINTS {
        let t = k as f64 / SWERVE_POINTS as f64;
        pts.push(to_world(c - back * t, r - (r - w) * blend(t)));
    }
    pts.push(to_world(0.0, w));
    pts
}
