//! Why and when an agent's episode ends, decided from plain inputs, and the tollgate's
//! stay-in-the-toll-block rule.
//!
//! When several conditions hold in the same step the reference's order decides (MetaDrive's
//! `done_function` and reward): success, then out of road, then the toll violation (which the
//! reference files under out of road), then crash, then the horizon.

use crate::env::api::Outcome;
use crate::env::geometry::{OrientedRect, Polyline, VehicleBody};

/// Steps an agent must stay inside the toll block (3 s at 0.1 s per step).
pub const TOLL_MIN_STAY_STEPS: u32 = 30;

/// The two toll flags of the tollgate observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TollFlags {
    /// The agent is inside the toll block now.
    pub inside: bool,
    /// It has been inside for at least the required number of steps.
    pub stayed_long_enough: bool,
}

/// What one [`TollTracker::update`] saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TollEvent {
    /// Not in the toll block (before it, or after having passed it).
    Outside,
    /// Entered the toll block in this step.
    Entered,
    /// Still inside.
    Inside,
    /// Left after staying long enough.
    Passed,
    /// Left too early: the agent fails ([`Outcome::TollViolation`]).
    Violation,
}

/// Per-agent state of the toll rule. One toll block per route: once passed (or violated),
/// later updates read [`TollEvent::Outside`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TollTracker {
    min_stay_steps: u32,
    entered_at: Option<u64>,
    exited_at: Option<u64>,
    steps_inside: u32,
    inside: bool,
}

impl Default for TollTracker {
    fn default() -> Self {
        TollTracker::new(TOLL_MIN_STAY_STEPS)
    }
}

impl TollTracker {
    /// A tracker requiring `min_stay_steps` steps inside.
    pub fn new(min_stay_steps: u32) -> Self {
        TollTracker {
            min_stay_steps,
            entered_at: None,
            exited_at: None,
            steps_inside: 0,
            inside: false,
        }
    }

    /// Records whether the agent is inside the toll block at episode step `step`; call once
    /// per step, after the simulation step.
    pub fn update(&mut self, step: u64, inside: bool) -> TollEvent {
        if self.exited_at.is_some() {
            return TollEvent::Outside;
        }
        match (self.inside, inside) {
            (false, false) => TollEvent::Outside,
            (false, true) => {
                self.inside = true;
                self.entered_at = Some(step);
                self.steps_inside = 1;
                TollEvent::Entered
            }
            (true, true) => {
                self.steps_inside = self.steps_inside.saturating_add(1);
                TollEvent::Inside
            }
            (true, false) => {
                self.inside = false;
                self.exited_at = Some(step);
                if self.steps_inside >= self.min_stay_steps {
                    TollEvent::Passed
                } else {
                    TollEvent::Violation
                }
            }
        }
    }

    /// The observation flags now.
    pub fn flags(&self) -> TollFlags {
        TollFlags {
            inside: self.inside,
            stayed_long_enough: self.inside && self.steps_inside >= self.min_stay_steps,
        }
    }

    /// The episode step the agent entered the block.
    pub fn entered_at(&self) -> Option<u64> {
        self.entered_at
    }

    /// The episode step the agent was first seen outside again.
    pub fn exited_at(&self) -> Option<u64> {
        self.exited_at
    }

    /// Steps seen inside so far.
    pub fn steps_inside(&self) -> u32 {
        self.steps_inside
    }
}

/// The outer boundaries of a road in the direction of travel: `left` is the leftmost lane's
/// left border (on a two-way road, the line to the opposite direction), `right` the rightmost
/// lane's right border. Both run in the direction of travel.
#[derive(Debug, Clone, Copy)]
pub struct RoadBounds<'a> {
    pub left: &'a Polyline,
    pub right: &'a Polyline,
}

impl RoadBounds<'_> {
    /// True when `p` lies between the two boundaries (on them counts as inside).
    pub fn contains(&self, p: &nalgebra::Point2<f64>) -> bool {
        self.left.signed_distance(p) <= 0.0 && self.right.signed_distance(p) >= 0.0
    }

    /// Lateral distances from `p` to the left and the right boundary (positive while inside):
    /// the `left_edge_distance` and `right_edge_distance` of the observation's ego state.
    pub fn edge_distances(&self, p: &nalgebra::Point2<f64>) -> (f64, f64) {
        (-self.left.signed_distance(p), self.right.signed_distance(p))
    }

    /// True when any corner of the body lies beyond either boundary: the body has crossed
    /// (or touches across) a road edge. Corners before the edge's start or after its end
    /// do not count: they are in the junction (a car that has just left a turn still has
    /// its rear there, rotated against the new edge, and the boundaries' extensions would
    /// call that out of road; README "Environment").
    pub fn body_crosses(&self, body: &OrientedRect) -> bool {
        body.corners().iter().any(|c| {
            (self.left.signed_distance(c) > 0.0 && !self.left.is_beyond_ends(c))
                || (self.right.signed_distance(c) < 0.0 && !self.right.is_beyond_ends(c))
        })
    }
}

/// Where the agent stands with respect to its destination.
#[derive(Debug, Clone, Copy)]
pub struct DestinationStatus<'a> {
    /// The agent is on the last edge of its route.
    pub on_final_edge: bool,
    /// Metres from the front bumper to the end of the final lane.
    pub remaining_on_final_lane: f64,
    /// The destination road's boundaries, for the lateral test; `None` accepts any lateral
    /// position (SUMO already placed the car on one of the road's lanes).
    pub road: Option<RoadBounds<'a>>,
}

/// Thresholds and limits of the outcome rules.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OutcomeRules {
    /// Success when within this distance of the end of the final lane, metres.
    pub success_distance: f64,
    /// Episode horizon, steps.
    pub horizon: u64,
    /// Per-agent step limit.
    pub max_agent_steps: u64,
    /// Whether the horizon truncates every agent still driving (the rule before 2026-12-22).
    /// Without it (the reference, MetaDrive's multi-agent envs) respawns stop at the horizon
    /// and the agents still driving go on until they finish or reach `max_agent_steps`;
    /// the episode is cut at [`HORIZON_CAP`] x the horizon.
    #[serde(default)]
    pub end_at_horizon: bool,
}

/// The episode's hard cap in horizons when agents drive on past the horizon (MetaDrive's
/// `5 * horizon`).
pub const HORIZON_CAP: u64 = 5;

impl OutcomeRules {
    /// The episode step at which every agent still driving is truncated.
    pub fn episode_cap(&self) -> u64 {
        if self.end_at_horizon {
            self.horizon
        } else {
            self.horizon.saturating_mul(HORIZON_CAP)
        }
    }
}

impl Default for OutcomeRules {
    fn default() -> Self {
        OutcomeRules {
            success_distance: 5.0,
            horizon: 1000,
            max_agent_steps: 1000,
            end_at_horizon: false,
        }
    }
}

/// One agent's situation after a simulation step.
#[derive(Debug, Clone, Copy)]
pub struct OutcomeInputs<'a> {
    pub body: &'a VehicleBody,
    /// The edge the agent drives on; `None` inside a junction, where no edge boundary applies
    /// (SUMO's internal lanes) and only `off_network` can put it out of road.
    pub road: Option<RoadBounds<'a>>,
    /// SUMO has no lane for the vehicle (moveToXY placed it off the network).
    pub off_network: bool,
    pub destination: DestinationStatus<'a>,
    /// SUMO listed the agent in this step's collisions.
    pub collided: bool,
    /// Fixed objects (toll booths) the body must not touch.
    pub obstacles: &'a [OrientedRect],
    /// What the agent's toll tracker reported this step (tollgate only).
    pub toll: Option<TollEvent>,
    /// Episode step after this step (1 after the first step).
    pub episode_step: u64,
    /// Steps this agent has lived, this one included.
    pub agent_steps: u64,
}

/// True when the body has reached its destination.
pub fn is_success(rules: &OutcomeRules, inputs: &OutcomeInputs<'_>) -> bool {
    let d = &inputs.destination;
    d.on_final_edge
        && d.remaining_on_final_lane.is_finite()
        && d.remaining_on_final_lane <= rules.success_distance
        && d.road.is_none_or(|r| r.contains(&inputs.body.center()))
}

/// True when the body left the road.
pub fn is_out_of_road(inputs: &OutcomeInputs<'_>) -> bool {
    inputs.off_network
        || inputs
            .road
            .is_some_and(|r| r.body_crosses(inputs.body.rect()))
}

/// True when the agent hit a vehicle (SUMO's report) or a fixed obstacle.
pub fn is_crash(inputs: &OutcomeInputs<'_>) -> bool {
    inputs.collided
        || inputs
            .obstacles
            .iter()
            .any(|o| inputs.body.rect().overlaps(o))
}

/// Decides the agent's outcome for this step; `None` means it goes on.
pub fn detect_outcome(rules: &OutcomeRules, inputs: &OutcomeInputs<'_>) -> Option<Outcome> {
    if is_success(rules, inputs) {
        Some(Outcome::Success)
    } else if is_out_of_road(inputs) {
        Some(Outcome::OutOfRoad)
    } else if inputs.toll == Some(TollEvent::Violation) {
        Some(Outcome::TollViolation)
    } else if is_crash(inputs) {
        Some(Outcome::Crash)
    } else if inputs.episode_step >= rules.episode_cap()
        || inputs.agent_steps >= rules.max_agent_steps
    {
        Some(Outcome::Horizon)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    /// A straight road along +x from y = -3.5 (right edge) to y = 3.5 (left edge), 100 m long.
    fn bounds() -> (Polyline, Polyline) {
        (
            Polyline::from_xy(&[(0.0, 3.5), (100.0, 3.5)]).unwrap(),
            Polyline::from_xy(&[(0.0, -3.5), (100.0, -3.5)]).unwrap(),
        )
    }

    fn car(front_x: f64, y: f64) -> VehicleBody {
        VehicleBody::from_sumo(front_x, y, 90.0, 4.515, 1.852).unwrap()
    }

    fn base<'a>(body: &'a VehicleBody, road: RoadBounds<'a>) -> OutcomeInputs<'a> {
        OutcomeInputs {
            body,
            road: Some(road),
            off_network: false,
            destination: DestinationStatus {
                on_final_edge: false,
                remaining_on_final_lane: 80.0,
                road: Some(road),
            },
            collided: false,
            obstacles: &[],
            toll: None,
            episode_step: 10,
            agent_steps: 10,
        }
    }

    #[test]
    fn driving_normally_goes_on() {
        let (l, r) = bounds();
        let road = RoadBounds {
            left: &l,
            right: &r,
        };
        let body = car(50.0, 0.0);
        assert_eq!(
            detect_outcome(&OutcomeRules::default(), &base(&body, road)),
            None
        );
    }

    #[test]
    fn success_needs_final_edge_distance_and_lateral_inside() {
        let (l, r) = bounds();
        let road = RoadBounds {
            left: &l,
            right: &r,
        };
        let rules = OutcomeRules::default();
        let body = car(96.0, 0.0);
        let mut i = base(&body, road);
        i.destination.on_final_edge = true;
        i.destination.remaining_on_final_lane = 4.0;
        assert_eq!(detect_outcome(&rules, &i), Some(Outcome::Success));
        i.destination.remaining_on_final_lane = 5.5;
        assert_eq!(detect_outcome(&rules, &i), None);
        i.destination.remaining_on_final_lane = f64::NAN;
        assert_eq!(detect_outcome(&rules, &i), None);
        // Close to the end but on another edge: not yet.
        i.destination.remaining_on_final_lane = 1.0;
        i.destination.on_final_edge = false;
        assert_eq!(detect_outcome(&rules, &i), None);
        // On the final edge, but the centre is beyond the destination road's left edge.
        let outside = car(96.0, 4.0);
        let mut j = base(&outside, road);
        j.road = None;
        j.destination.on_final_edge = true;
        j.destination.remaining_on_final_lane = 1.0;
        assert_eq!(detect_outcome(&rules, &j), None);
        // Success outranks a crash in the same step, as in the reference.
        i.destination.on_final_edge = true;
        i.collided = true;
        assert_eq!(detect_outcome(&rules, &i), Some(Outcome::Success));
    }

    #[test]
    fn out_of_road_left_right_and_off_network() {
        let (l, r) = bounds();
        let road = RoadBounds {
            left: &l,
            right: &r,
        };
        let rules = OutcomeRules::default();
        // Centre at y = 2.6: the left corners reach 3.526 > 3.5.
        let body = car(50.0, 2.6);
        assert_eq!(
            detect_outcome(&rules, &base(&body, road)),
            Some(Outcome::OutOfRoad)
        );
        let body = car(50.0, 2.5);
        assert_eq!(detect_outcome(&rules, &base(&body, road)), None);
        let body = car(50.0, -2.7);
        assert_eq!(
            detect_outcome(&rules, &base(&body, road)),
            Some(Outcome::OutOfRoad)
        );
        // A car turned 30 degrees near the edge pokes out with its front corner only.
        let body = VehicleBody::from_sumo(50.0, 2.9, 60.0, 4.515, 1.852).unwrap();
        assert!(body.center().y < 3.5);
        assert_eq!(
            detect_outcome(&rules, &base(&body, road)),
            Some(Outcome::OutOfRoad)
        );
        let body = car(50.0, 0.0);
        let mut i = base(&body, road);
        i.off_network = true;
        assert_eq!(detect_outcome(&rules, &i), Some(Outcome::OutOfRoad));
        // Out of road outranks a crash.
        let body = car(50.0, 2.6);
        let mut i = base(&body, road);
        i.collided = true;
        assert_eq!(detect_outcome(&rules, &i), Some(Outcome::OutOfRoad));
    }

    #[test]
    fn crash_by_report_or_by_obstacle_overlap() {
        let (l, r) = bounds();
        let road = RoadBounds {
            left: &l,
            right: &r,
        };
        let rules = OutcomeRules::default();
        let body = car(50.0, 0.0);
        let mut i = base(&body, road);
        i.collided = true;
        assert_eq!(detect_outcome(&rules, &i), Some(Outcome::Crash));
        // A booth 1 m ahead of the front bumper: no contact; 0.5 m into it: contact.
        let booth = [OrientedRect::new(Point2::new(52.0, 0.0), 0.0, 2.0, 1.0).unwrap()];
        let body = car(50.0, 0.0);
        let mut i = base(&body, road);
        i.obstacles = &booth;
        assert_eq!(detect_outcome(&rules, &i), None);
        let body = car(51.5, 0.0);
        let mut i = base(&body, road);
        i.obstacles = &booth;
        assert_eq!(detect_outcome(&rules, &i), Some(Outcome::Crash));
    }

    #[test]
    fn horizon_and_agent_limit_truncate() {
        let (l, r) = bounds();
        let road = RoadBounds {
            left: &l,
            right: &r,
        };
        let mut rules = OutcomeRules::default();
        let body = car(50.0, 0.0);
        let mut i = base(&body, road);
        // The reference: an agent alive at the horizon drives on (up to its own limit),
        // and the episode is cut at 5 horizons.
        i.episode_step = 1000;
        i.agent_steps = 400;
        assert_eq!(detect_outcome(&rules, &i), None);
        i.episode_step = 5000;
        assert_eq!(detect_outcome(&rules, &i), Some(Outcome::Horizon));
        // The earlier rule: the horizon truncates everyone.
        rules.end_at_horizon = true;
        i.episode_step = 1000;
        assert_eq!(detect_outcome(&rules, &i), Some(Outcome::Horizon));
        i.episode_step = 999;
        i.agent_steps = 1000;
        assert_eq!(detect_outcome(&rules, &i), Some(Outcome::Horizon));
        i.agent_steps = 999;
        assert_eq!(detect_outcome(&rules, &i), None);
        i.toll = Some(TollEvent::Violation);
        assert_eq!(detect_outcome(&rules, &i), Some(Outcome::TollViolation));
    }

    #[test]
    fn toll_tracker_counts_the_stay() {
        let mut t = TollTracker::new(30);
        assert_eq!(t.update(0, false), TollEvent::Outside);
        assert_eq!(t.update(1, true), TollEvent::Entered);
        for s in 2..30 {
            assert_eq!(t.update(s, true), TollEvent::Inside);
            assert!(!t.flags().stayed_long_enough);
        }
        assert_eq!(t.steps_inside(), 29);
        // Leaving after 29 steps inside is a violation.
        let mut early = t.clone();
        assert_eq!(early.update(30, false), TollEvent::Violation);
        assert_eq!(early.flags(), TollFlags::default());
        // One more step makes 30: the flag turns on and leaving is fine.
        assert_eq!(t.update(30, true), TollEvent::Inside);
        assert_eq!(
            t.flags(),
            TollFlags {
                inside: true,
                stayed_long_enough: true
            }
        );
        assert_eq!(t.update(31, false), TollEvent::Passed);
        assert_eq!(t.entered_at(), Some(1));
        assert_eq!(t.exited_at(), Some(31));
        // Passed for good: later readings are "outside" even if the block is seen again.
        assert_eq!(t.update(32, true), TollEvent::Outside);
    }
}
