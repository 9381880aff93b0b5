//! How an action `[longitudinal, lateral]` in [-1, 1] becomes SUMO commands.
//!
//! - Longitudinal: `a = a0 x max_acceleration` (a0 >= 0) or `a0 x max_deceleration` (a0 < 0),
//!   sent as `setSpeed(v + a dt)` (clamped to [0, max speed]). With speed mode 32 SUMO applies
//!   a set speed exactly in that step, while `setAcceleration` is spread over `d + dt`
//!   (TRACI.md §6: a = 2 gave 1.818 m/s²), so setSpeed is the exact choice.
//! - Lateral: `changeSublane(a1 x min(max_lateral_speed, v) x dt)` metres (+ = left), `v`
//!   the speed held in the step: a car moves sideways only while it moves forwards, at
//!   most as fast as it moves forwards (a 45 degree track). Without that bound a standing
//!   car slid sideways into its neighbour, which no steered car (MetaDrive's) can do.
//!   Lane change
//!   mode 0 so SUMO never steers on its own. SUMO's sub-lane model keeps a car inside its
//!   edge (it stops the manoeuvre where the body touches the outer lane border), so a move
//!   that would take the body across the road's outer boundary is instead executed exactly
//!   with `moveToXY` (keepRoute 3: route kept, exact position, may leave the road): the car
//!   really leaves the road and the out-of-road rule sees it.

use crate::env::api::Action;
use crate::env::geometry::{OrientedRect, Point2, Vector2};
use crate::env::outcome::RoadBounds;

/// The action scaling of one environment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Control {
    pub max_acceleration: f64,
    pub max_deceleration: f64,
    pub max_lateral_speed: f64,
    pub max_speed: f64,
    /// Step length, s.
    pub dt: f64,
}

/// What to send for one agent this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The speed held during the step, m/s.
    pub speed: f64,
    /// Lateral displacement requested this step, m (+ = left).
    pub lateral: f64,
    /// Set when the move leaves the road: the exact front-bumper target for moveToXY.
    pub exit_to: Option<Point2<f64>>,
}

/// Clips an action into [-1, 1]; NaN becomes 0 (the caller validates beforehand).
pub fn clip(a: Action) -> Action {
    a.map(|v| if v.is_nan() { 0.0 } else { v.clamp(-1.0, 1.0) })
}

impl Control {
    /// The command for an agent at `speed` with `body` (front bumper `front`, heading
    /// `heading`) on a road with `bounds` (`None` inside junctions, where no edge applies).
    pub fn command(
        &self,
        action: Action,
        speed: f64,
        body: &OrientedRect,
        front: Point2<f64>,
        bounds: Option<RoadBounds<'_>>,
    ) -> Command {
        let [lon, lat] = clip(action);
        let (lon, lat) = (lon as f64, lat as f64);
        let accel = if lon >= 0.0 {
            lon * self.max_acceleration
        } else {
            lon * self.max_deceleration
        };
        let v0 = if speed.is_finite() {
            speed.max(0.0)
        } else {
            0.0
        };
        let speed = (v0 + accel * self.dt).clamp(0.0, self.max_speed);
        let lateral = lat * self.max_lateral_speed.min(speed) * self.dt;
        let mut exit_to = None;
        if let Some(b) = bounds {
            if lateral != 0.0 {
                let shift: Vector2<f64> =
                    body.forward() * (speed * self.dt) + body.left() * lateral;
                let moved = OrientedRect::new(
                    body.center() + shift,
                    body.heading(),
                    2.0 * body.half_length(),
                    2.0 * body.half_width(),
                );
                if moved.is_ok_and(|m| b.body_crosses(&m)) && !b.body_crosses(body) {
                    exit_to = Some(front + shift);
                }
            }
        }
        Command {
            speed,
            lateral,
            exit_to,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::geometry::Polyline;

    fn control() -> Control {
        Control {
            max_acceleration: 2.6,
            max_deceleration: 4.5,
            max_lateral_speed: 1.0,
            max_speed: 22.2,
            dt: 0.1,
        }
    }

    #[test]
    fn longitudinal_scales_by_accel_and_decel_and_clamps() {
        let body = OrientedRect::new(Point2::new(0.0, 0.0), 0.0, 4.5, 1.8).unwrap();
        let c = control();
        let f = Point2::new(2.25, 0.0);
        assert!((c.command([1.0, 0.0], 10.0, &body, f, None).speed - 10.26).abs() < 1e-9);
        assert!((c.command([-1.0, 0.0], 10.0, &body, f, None).speed - 9.55).abs() < 1e-9);
        assert_eq!(c.command([-1.0, 0.0], 0.1, &body, f, None).speed, 0.0);
        assert_eq!(c.command([1.0, 0.0], 22.2, &body, f, None).speed, 22.2);
        assert!((c.command([0.0, -0.5], 10.0, &body, f, None).lateral + 0.05).abs() < 1e-12);
        // Sideways only while moving forwards, at most as fast.
        assert_eq!(c.command([-1.0, 1.0], 0.0, &body, f, None).lateral, 0.0);
        assert!((c.command([0.0, 1.0], 0.5, &body, f, None).lateral - 0.05).abs() < 1e-12);
    }

    #[test]
    fn a_move_across_the_edge_is_an_exit() {
        let left = Polyline::from_xy(&[(-50.0, 1.75), (50.0, 1.75)]).unwrap();
        let right = Polyline::from_xy(&[(-50.0, -1.75), (50.0, -1.75)]).unwrap();
        let b = RoadBounds {
            left: &left,
            right: &right,
        };
        let c = control();
        // Body edge at y = -0.8 - 0.9 = -1.7: 5 cm from the right boundary.
        let body = OrientedRect::new(Point2::new(0.0, -0.8), 0.0, 4.5, 1.8).unwrap();
        let f = Point2::new(2.25, -0.8);
        assert!(c
            .command([0.0, -1.0], 5.0, &body, f, Some(b))
            .exit_to
            .is_some());
        assert!(c
            .command([0.0, 1.0], 5.0, &body, f, Some(b))
            .exit_to
            .is_none());
        assert!(c
            .command([0.0, -0.2], 5.0, &body, f, Some(b))
            .exit_to
            .is_none());
    }
}
