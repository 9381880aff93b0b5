//! The environment's public shape, in the spirit of PettingZoo's parallel API.
//!
//! Every map is a `BTreeMap` keyed by [`AgentId`], so iteration order is deterministic.
//! Agent ids are unique within an episode: once an agent has finished (terminated or
//! truncated) its id never comes back.

use std::collections::BTreeMap;

use crate::env::lidar::LidarConfig;

/// An agent's id, unique within an episode (also the SUMO vehicle id, `agent<N>`).
#[derive(
    Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct AgentId(pub String);

impl std::fmt::Display for AgentId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// One agent's observation: every value scaled into [0, 1].
pub type Observation = Vec<f32>;

/// One agent's action: [longitudinal, lateral], each in [-1, 1].
pub type Action = [f32; 2];

/// Why an agent's episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Success,
    Crash,
    OutOfRoad,
    TollViolation,
    /// The episode horizon or the per-agent step limit was reached (a truncation).
    Horizon,
    /// The simulator died and the episode was cut short (a truncation).
    SimulatorLost,
}

impl Outcome {
    /// Truncations end an agent's episode without a terminal state: learners bootstrap them.
    pub fn is_truncation(self) -> bool {
        matches!(self, Outcome::Horizon | Outcome::SimulatorLost)
    }
}

/// Another agent near an ego agent (within the neighbourhood radius, 40 m by default).
#[derive(Debug, Clone, PartialEq)]
pub struct Neighbour {
    pub id: AgentId,
    /// Position relative to the ego, in the ego's frame (x forward, y left), metres.
    pub relative_position: [f32; 2],
    pub distance: f32,
}

/// Per-agent extra information for one step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AgentInfo {
    /// Set on the step the agent finished.
    pub outcome: Option<Outcome>,
    /// The agents within the neighbourhood radius, nearest first (ties broken by id).
    pub neighbours: Vec<Neighbour>,
}

/// What `step` returns, every map keyed by the agents that acted in this step.
#[derive(Debug, Clone, Default)]
pub struct StepResult {
    /// Observations of the agents alive after the step, plus the final observation of each
    /// agent that finished in it.
    pub observations: BTreeMap<AgentId, Observation>,
    pub rewards: BTreeMap<AgentId, f32>,
    pub terminations: BTreeMap<AgentId, bool>,
    pub truncations: BTreeMap<AgentId, bool>,
    /// Infos of the agents that acted, and also of the agents that spawned in this step (so
    /// learners know a new agent's neighbours at its first action; a learner treats a
    /// missing info as "no neighbours").
    pub infos: BTreeMap<AgentId, AgentInfo>,
}

/// What `reset` returns: the first observations and infos, keyed by agent.
/// How a scripted driver reads its own speed and its lidar from an observation, and what a
/// longitudinal action does: the scripted baselines (`eval --baseline cruise:V`, `yield:V`)
/// drive with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverGauge {
    /// Index of the speed value in the observation.
    pub index: usize,
    /// The value there is speed / `max_speed`.
    pub max_speed: f64,
    /// A longitudinal action a >= 0 accelerates by a x `max_acceleration`, a < 0 brakes by
    /// a x `max_deceleration` (m/s²), for one step of `dt` seconds.
    pub max_acceleration: f64,
    pub max_deceleration: f64,
    pub dt: f64,
    /// Index of lidar ray 0 (straight ahead; the rays go counter-clockwise).
    pub lidar_start: usize,
    pub lidar: LidarConfig,
    /// The agents' body, metres (every agent has the same).
    pub vehicle_length: f64,
    pub vehicle_width: f64,
}

impl DriverGauge {
    /// Seconds of headway `yield:V` keeps to what is in its path, on top of its braking
    /// distance.
    pub const YIELD_HEADWAY: f64 = 1.0;
    /// Metres of gap `yield:V` keeps between bodies when stopped.
    pub const YIELD_GAP: f64 = 2.0;

    /// The speed read from `obs`, m/s.
    pub fn speed(&self, obs: &[f32]) -> f64 {
        obs.get(self.index)
            .map_or(0.0, |&x| x as f64 * self.max_speed)
    }

    /// The longitudinal action that brings the speed read from `obs` to `target` m/s in
    /// one step, or as close as the limits allow.
    pub fn action_towards(&self, obs: &[f32], target: f64) -> f32 {
        self.action_from(self.speed(obs), target)
    }

    /// The longitudinal action that takes speed `v` to `target` m/s in one step, clipped.
    pub fn action_from(&self, v: f64, target: f64) -> f32 {
        let dv = (target - v) / self.dt;
        let a = if dv >= 0.0 {
            dv / self.max_acceleration
        } else {
            dv / self.max_deceleration
        };
        a.clamp(-1.0, 1.0) as f32
    }

    /// The `yield:V` driver's longitudinal action: hold `target` m/s, but stop for anything
    /// the lidar sees in the ego's path: a corridor one body wide (plus the other's half
    /// width) straight ahead, as long as the braking distance at full deceleration plus
    /// [`Self::YIELD_HEADWAY`] seconds and [`Self::YIELD_GAP`] metres. It reads only what a
    /// learned policy reads (speed and lidar), so it says what a rule on the same
    /// observation reaches. Rays start at the body centre; a hit is the other body's edge.
    pub fn yield_action(&self, obs: &[f32], target: f64) -> f32 {
        let v = self.speed(obs);
        let reach = self.vehicle_length / 2.0
            + Self::YIELD_GAP
            + v * Self::YIELD_HEADWAY
            + v * v / (2.0 * self.max_deceleration);
        let half_corridor = self.vehicle_width;
        let n = self.lidar.num_rays;
        let blocked = (0..n).any(|i| {
            let Some(&reading) = obs.get(self.lidar_start + i) else {
                return false;
            };
            if reading >= 1.0 {
                return false;
            }
            let angle = i as f64 * std::f64::consts::TAU / n as f64;
            let d = reading as f64 * self.lidar.range;
            let (ahead, side) = (d * angle.cos(), d * angle.sin());
            ahead > 0.0 && ahead <= reach && side.abs() <= half_corridor
        });
        self.action_from(v, if blocked { 0.0 } else { target })
    }
}

pub type ResetOutput = (BTreeMap<AgentId, Observation>, BTreeMap<AgentId, AgentInfo>);

/// The parallel multi-agent environment interface that learners drive.
pub trait ParallelEnv {
    type Error: std::error::Error + Send + Sync + 'static;

    /// Size of one agent's observation vector.
    fn observation_size(&self) -> usize;

    /// Starts a new episode and returns the first observations (and infos with neighbours).
    fn reset(&mut self, seed: u64) -> Result<ResetOutput, Self::Error>;

    /// Applies one action per live agent and advances the simulation by one step.
    fn step(&mut self, actions: &BTreeMap<AgentId, Action>) -> Result<StepResult, Self::Error>;

    /// The ids of the agents currently alive (they must all be given an action).
    fn agents(&self) -> Vec<AgentId>;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gauge over an observation of [speed, 8 lidar rays of 40 m].
    fn gauge() -> DriverGauge {
        DriverGauge {
            index: 0,
            max_speed: 20.0,
            max_acceleration: 2.6,
            max_deceleration: 4.5,
            dt: 0.1,
            lidar_start: 1,
            lidar: LidarConfig::new(8, 40.0),
            vehicle_length: 4.5,
            vehicle_width: 1.85,
        }
    }

    /// An observation at `speed` m/s whose ray `ray` sees something `metres` away.
    fn obs(speed: f64, ray: Option<(usize, f64)>) -> Vec<f32> {
        let mut o = vec![(speed / 20.0) as f32];
        o.extend((0..8).map(|i| match ray {
            Some((r, d)) if r == i => (d / 40.0) as f32,
            _ => 1.0,
        }));
        o
    }

    fn assert_near(action: f32, expected: f32) {
        assert!((action - expected).abs() < 1e-5, "{action} != {expected}");
    }

    #[test]
    fn yield_holds_its_speed_on_a_free_road() {
        let g = gauge();
        assert_near(g.yield_action(&obs(8.0, None), 8.0), 0.0);
        assert!(g.yield_action(&obs(4.0, None), 8.0) > 0.0);
        // Something close beside (ray 2 points left) or behind (ray 4) is not in the path.
        assert_near(g.yield_action(&obs(8.0, Some((2, 3.0))), 8.0), 0.0);
        assert_near(g.yield_action(&obs(8.0, Some((4, 5.0))), 8.0), 0.0);
    }

    #[test]
    fn yield_stops_for_what_is_in_its_path_within_its_reach() {
        let g = gauge();
        // At 8 m/s the reach is 2.25 + 2 + 8 + 64 / 9 = 19.4 m.
        assert_near(g.yield_action(&obs(8.0, Some((0, 15.0))), 8.0), -1.0);
        assert_near(g.yield_action(&obs(8.0, Some((0, 25.0))), 8.0), 0.0);
        // Standing with a car ahead: stay (no creeping into it).
        assert_near(g.yield_action(&obs(0.0, Some((0, 4.0))), 8.0), 0.0);
        // Ray 1 points 45 degrees left: 2 m ahead and 2 m aside is outside a 1.85 m corridor.
        assert_near(
            g.yield_action(&obs(8.0, Some((1, 2.0 * 2f64.sqrt()))), 8.0),
            0.0,
        );
        // ... 1.2 m aside is inside it.
        assert_near(
            g.yield_action(&obs(8.0, Some((1, 1.2 * 2f64.sqrt()))), 8.0),
            -1.0,
        );
    }
}
