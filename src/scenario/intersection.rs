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
/// Radius of the U-turn: half the distance from the incoming inner lane (1.75 m on one side of
/// the centre line) to the outgoing outer lane (5.25 m on the other).
const UTURN_RADIUS: f64 = 3.5;
/// Points on the U-turn's half circle.
const UTURN_POINTS: usize = 24;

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
        net.connect_shaped(&from, 1, &back, 0, uturn_shape(dx, dy));
    }
    net
}

/// The U-turn of the arm pointing `(dx, dy)` from the centre: a half circle of radius
/// [`UTURN_RADIUS`] at the junction's mouth, from the incoming inner lane to the outgoing
/// outer lane.
///
/// MetaDrive's U-turn (`InterSection._create_u_turn`) is a two-lane road of half circles at
/// the mouth: radius 1.75 m from inner lane to inner lane, 5.25 m from outer to outer. A
/// 4.5 m car cannot follow the 1.75 m one (netconvert's U-turn is the same circle): when its
/// front reaches the outgoing lane its body still lies across the centre line. This one
/// starts where the agents' per-lane destinations put U-turns (the inner lane) and ends in
/// the outer lane, 3.5 m deep into the junction, so it crosses only the mouth's traffic, as
/// MetaDrive's do; it is like theirs in place and shape, not in size or lane count. (Until
/// 2026-12-25 the U-turn was a keyhole that swerved right towards the outer lane's path and
/// looped to the junction's centre, 17 m deep: 0.21-0.33 of the U-turning cars of trained
/// policies arrived, against 0.50-0.95 for the other manoeuvres.) netconvert 1.15 cannot
/// take a custom U-turn shape itself (it cuts a custom shape where it meets the junction's
/// border, and both ends of a U-turn lie on the same border line), so the generator puts it
/// into the network afterwards.
fn uturn_shape(dx: f64, dy: f64) -> Vec<Point> {
    // Arm frame: u runs from the junction's border towards the centre, v across, with the
    // incoming inner lane at v = -1.75 and the outgoing lanes at v = +1.75 (inner) and
    // +5.25 (outer). The circle's centre is on the border at v = +1.75.
    let to_world = |u: f64, v: f64| {
        let (nx, ny) = (dy, -dx);
        Point::new(
            dx * (JUNCTION_BORDER - u) + nx * v,
            dy * (JUNCTION_BORDER - u) + ny * v,
        )
    };
    let (r, w) = (UTURN_RADIUS, INNER_LANE_OFFSET);
    (0..=UTURN_POINTS)
        .map(|k| {
            let phi = std::f64::consts::PI * k as f64 / UTURN_POINTS as f64;
            to_world(r * phi.sin(), w - r * phi.cos())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_u_turn_is_a_half_circle_at_the_mouth_from_the_inner_to_the_outer_lane() {
        // The north arm: the junction's border is the line y = JUNCTION_BORDER, the incoming
        // lanes lie at x < 0 (inner at -1.75) and the outgoing ones at x > 0 (outer at 5.25).
        let shape = uturn_shape(0.0, 1.0);
        let (first, last) = (shape[0], shape[shape.len() - 1]);
        assert!((first.x + 1.75).abs() < 1e-9 && (first.y - JUNCTION_BORDER).abs() < 1e-9);
        assert!((last.x - 5.25).abs() < 1e-9 && (last.y - JUNCTION_BORDER).abs() < 1e-9);
        for p in &shape {
            let from_centre = (p.x - 1.75).hypot(p.y - JUNCTION_BORDER);
            assert!(
                (from_centre - UTURN_RADIUS).abs() < 1e-9,
                "{p:?} is off the circle"
            );
            assert!(
                p.y <= JUNCTION_BORDER + 1e-9,
                "{p:?} lies outside the junction"
            );
        }
        let deepest = shape
            .iter()
            .map(|p| JUNCTION_BORDER - p.y)
            .fold(f64::MIN, f64::max);
        assert!((deepest - UTURN_RADIUS).abs() < 1e-9);
    }

    #[test]
    fn every_arm_has_one_u_turn_from_its_inner_lane_to_its_outer_lane_at_the_mouth() {
        let net = plain();
        for (arm, dx, dy) in ARMS {
            let (from, to) = (format!("{arm}_in"), format!("{arm}_out"));
            let uturns: Vec<_> = net
                .connections
                .iter()
                .filter(|c| c.from == from && c.to == to)
                .collect();
            assert_eq!(uturns.len(), 1, "{arm}: U-turns {uturns:?}");
            let c = uturns[0];
            // SUMO's lane 0 is the rightmost: the incoming inner lane is 1, the outgoing outer 0.
            assert_eq!((c.from_lane, c.to_lane), (1, 0), "{arm}");
            let shape = c.internal_shape.as_ref().expect("a shaped U-turn");
            // Lane centres on the junction's border: the incoming inner lane 1.75 m right of
            // the centre line (facing the centre), the outgoing outer one 5.25 m left of it.
            let on_border = |across: f64| {
                let (lx, ly) = (dy, -dx); // to the left when facing the centre
                (
                    dx * JUNCTION_BORDER + lx * across,
                    dy * JUNCTION_BORDER + ly * across,
                )
            };
            for (p, (x, y)) in [
                (shape[0], on_border(-1.75)),
                (shape[shape.len() - 1], on_border(5.25)),
            ] {
                assert!(
                    (p.x - x).abs() < 1e-9 && (p.y - y).abs() < 1e-9,
                    "{arm}: {p:?} against ({x}, {y})"
                );
            }
        }
    }
}
