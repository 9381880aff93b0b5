//! The environment's public shape, in the spirit of PettingZoo's parallel API.
//!
//! Every map is a `BTreeMap` keyed by [`AgentId`], so iteration order is deterministic.
//! Agent ids are unique within an episode: once an agent has finished (terminated or
//! truncated) its id never comes back.

use std::collections::BTreeMap;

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
/// How a scripted driver reads its own speed from an observation, and what a longitudinal
/// action does: the scripted baselines (`eval --baseline cruise:V`) hold a speed with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedGauge {
    /// Index of the speed value in the observation.
    pub index: usize,
    /// The value there is speed / `max_speed`.
    pub max_speed: f64,
    /// A longitudinal action a >= 0 accelerates by a x `max_acceleration`, a < 0 brakes by
    /// a x `max_deceleration` (m/s²), for one step of `dt` seconds.
    pub max_acceleration: f64,
    pub max_deceleration: f64,
    pub dt: f64,
}

impl SpeedGauge {
    /// The longitudinal action that brings the speed read from `obs` to `target` m/s in
    /// one step, or as close as the limits allow.
    pub fn action_towards(&self, obs: &[f32], target: f64) -> f32 {
        let v = obs
            .get(self.index)
            .map_or(0.0, |&x| x as f64 * self.max_speed);
        self.action_from(v, target)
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
