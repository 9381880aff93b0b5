//! Per-agent steps and trajectories of a rollout, and their flattening into tensors.
//!
//! Agents spawn and finish at any step, so a rollout is not a `[T, N]` grid but a list of
//! [`Trajectory`] pieces, one per agent life (or per part of it that fell into this
//! rollout). Each piece ends in one of three ways ([`TrajectoryEnd`]): terminated (bootstrap
//! with 0), truncated (bootstrap with V of the final observation) or still alive when the
//! rollout stopped (bootstrap with V of the current observation).

use tch::{Device, Kind, Tensor};

use super::policy::ActionDist;
use super::ActorContext;
use crate::env::api::{AgentId, Observation};

/// A neighbour as an agent sees it at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct NeighbourState {
    pub id: AgentId,
    /// The neighbour's own observation at this step.
    pub obs: Observation,
    /// Position relative to the ego, in the ego's frame (x forward, y left), metres.
    pub relative_position: [f32; 2],
    pub distance: f32,
    /// The action (as sent, clipped) the neighbour took in the step that led here; zeros
    /// for a neighbour that has just spawned.
    pub last_action: [f32; 2],
}

/// What an agent knows at one step: its observation and its live neighbours (nearest
/// first, within the neighbourhood radius).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AgentState {
    pub obs: Observation,
    pub neighbours: Vec<NeighbourState>,
}

/// One agent-step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// The state the agent acted in (s_t).
    pub state: AgentState,
    /// What the actor was conditioned on beyond `state.obs`.
    pub context: ActorContext,
    /// The unbounded Gaussian sample a_t (the env got it clipped to [-1, 1]).
    pub raw_action: [f32; 2],
    /// log pi_old(a_t | ...), of the unclipped sample.
    pub log_prob: f32,
    /// The Gaussian a_t was drawn from (for the KL penalty).
    pub dist: ActionDist,
    /// The agent's own reward r_t.
    pub reward: f32,
    /// The actions (as sent) of `state.neighbours` in this step, aligned with them.
    pub neighbour_actions: Vec<[f32; 2]>,
    /// The rewards of `state.neighbours` in this step, aligned with them.
    pub neighbour_rewards: Vec<f32>,
    /// Mean reward of all agents that acted in this step (CoPO's global reward).
    pub global_reward: f32,
}

/// How a trajectory piece ended.
#[derive(Debug, Clone, PartialEq)]
pub enum TrajectoryEnd {
    /// A terminal state (success, crash, out of road...): the agent's own value after it is
    /// 0. The state is its final view (with the live agents around it): the team critics
    /// bootstrap the domain's value from it, since the neighbours live on.
    Terminated(AgentState),
    /// Cut off without a terminal state (horizon, simulator lost): bootstrap with V of the
    /// final state.
    Truncated(AgentState),
    /// The agent was still alive when the rollout stopped: bootstrap with V of its current
    /// state; its life continues in the next rollout.
    Ongoing(AgentState),
}

impl TrajectoryEnd {
    /// The state to bootstrap from, `None` for a terminal end.
    pub fn bootstrap_state(&self) -> Option<&AgentState> {
        match self {
            TrajectoryEnd::Terminated(_) => None,
            TrajectoryEnd::Truncated(s) | TrajectoryEnd::Ongoing(s) => Some(s),
        }
    }

    /// The state after the last step, however the piece ended.
    pub fn final_state(&self) -> &AgentState {
        match self {
            TrajectoryEnd::Terminated(s)
            | TrajectoryEnd::Truncated(s)
            | TrajectoryEnd::Ongoing(s) => s,
        }
    }
}

/// One agent's consecutive steps within a rollout.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub agent: AgentId,
    /// Index of the episode the steps belong to.
    pub episode: u64,
    pub steps: Vec<StepRecord>,
    pub end: TrajectoryEnd,
}

/// A training iteration's data.
#[derive(Debug, Clone, Default)]
pub struct Rollout {
    pub trajectories: Vec<Trajectory>,
    /// Environment steps taken for this rollout.
    pub env_steps: usize,
}

impl Rollout {
    /// A rollout of one episode (0) in which every agent is still alive at the end: one
    /// `(agent, steps, current state)` trajectory each, bootstrapped from that state.
    pub fn of_ongoing(
        trajectories: impl IntoIterator<Item = (AgentId, Vec<StepRecord>, AgentState)>,
        env_steps: usize,
    ) -> Rollout {
        Rollout {
            trajectories: trajectories
                .into_iter()
                .map(|(agent, steps, state)| Trajectory {
                    agent,
                    episode: 0,
                    steps,
                    end: TrajectoryEnd::Ongoing(state),
                })
                .collect(),
            env_steps,
        }
    }

    /// Number of agent-steps.
    pub fn agent_steps(&self) -> usize {
        self.trajectories.iter().map(|t| t.steps.len()).sum()
    }

    /// All steps, trajectory after trajectory (the flat order every tensor uses).
    pub fn steps(&self) -> impl Iterator<Item = &StepRecord> {
        self.trajectories.iter().flat_map(|t| t.steps.iter())
    }

    /// The flat index range of each trajectory.
    pub fn spans(&self) -> Vec<std::ops::Range<usize>> {
        let mut start = 0;
        self.trajectories
            .iter()
            .map(|t| {
                let r = start..start + t.steps.len();
                start = r.end;
                r
            })
            .collect()
    }

    /// The bootstrap states of the trajectories that have one, with the trajectory index.
    pub fn bootstraps(&self) -> Vec<(usize, &AgentState)> {
        self.trajectories
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.end.bootstrap_state().map(|s| (i, s)))
            .collect()
    }

    /// Per trajectory, the next-state value after its last step: the bootstrap value, or
    /// 0 for a terminated one. `values` are aligned with [`Rollout::bootstraps`].
    pub fn bootstrap_values(&self, values: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0; self.trajectories.len()];
        for ((i, _), v) in self.bootstraps().into_iter().zip(values) {
            out[i] = *v;
        }
        out
    }
}

/// Converts a flat list of `f32` into a 1-D tensor.
pub fn vector(values: &[f32]) -> Tensor {
    Tensor::of_slice(values)
}

/// Stacks observations (each extended by `extra` values) into `[N, D + E]`.
pub fn obs_matrix<'a>(
    rows: impl IntoIterator<Item = (&'a [f32], &'a [f32])>,
    width: usize,
) -> Tensor {
    let mut data = Vec::new();
    let mut n = 0i64;
    for (obs, extra) in rows {
        debug_assert_eq!(obs.len() + extra.len(), width);
        data.extend_from_slice(obs);
        data.extend_from_slice(extra);
        n += 1;
    }
    Tensor::of_slice(&data).reshape(&[n, width as i64])
}

/// Actions `[N, 2]`.
pub fn action_matrix<'a>(actions: impl IntoIterator<Item = &'a [f32; 2]>) -> Tensor {
    let data: Vec<f32> = actions
        .into_iter()
        .flat_map(|a| a.iter().copied())
        .collect();
    let n = data.len() as i64 / 2;
    Tensor::of_slice(&data).reshape(&[n, 2])
}

/// A padded, masked batch of neighbourhoods, for attention and set critics.
#[derive(Debug)]
pub struct NeighbourTensors {
    /// `[N, M, D + 2]`: each neighbour's observation and its relative position / radius;
    /// zeros in padding slots.
    pub tokens: Tensor,
    /// `[N, M]`: the neighbours' actions are in `actions`; here 1 for a real neighbour,
    /// 0 for padding.
    pub mask: Tensor,
    /// `[N, M, 2]`: the neighbours' actions (zeros in padding), when given.
    pub actions: Tensor,
}

/// The width of one neighbour token for observations of `obs_size` values.
pub fn token_size(obs_size: usize) -> usize {
    obs_size + 2
}

/// The neighbours an agent's domain holds: within `radius`, the nearest `max_neighbours`
/// (neighbours come nearest first), with their index in `state.neighbours`.
pub fn domain_neighbours(
    state: &AgentState,
    radius: f32,
    max_neighbours: usize,
) -> impl Iterator<Item = (usize, &NeighbourState)> {
    state
        .neighbours
        .iter()
        .enumerate()
        .filter(move |(_, nb)| nb.distance <= radius)
        .take(max_neighbours)
}

/// Pads the neighbourhoods of `states` to `max_neighbours` (nearest first; neighbours
/// farther than `radius` are dropped). `actions`, aligned with each state's neighbours,
/// fills [`NeighbourTensors::actions`] (zeros when `None`).
pub fn neighbour_tensors(
    states: &[&AgentState],
    actions: Option<&[&[[f32; 2]]]>,
    obs_size: usize,
    max_neighbours: usize,
    radius: f32,
) -> NeighbourTensors {
    let n = states.len();
    let width = token_size(obs_size);
    let mut tokens = vec![0f32; n * max_neighbours * width];
    let mut mask = vec![0f32; n * max_neighbours];
    let mut acts = vec![0f32; n * max_neighbours * 2];
    for (i, s) in states.iter().enumerate() {
        for (slot, (k, nb)) in domain_neighbours(s, radius, max_neighbours).enumerate() {
            let base = (i * max_neighbours + slot) * width;
            tokens[base..base + obs_size].copy_from_slice(&nb.obs);
            tokens[base + obs_size] = nb.relative_position[0] / radius;
            tokens[base + obs_size + 1] = nb.relative_position[1] / radius;
            mask[i * max_neighbours + slot] = 1.0;
            if let Some(a) = actions.and_then(|a| a[i].get(k)) {
                let b = (i * max_neighbours + slot) * 2;
                acts[b..b + 2].copy_from_slice(a);
            }
        }
    }
    let (n, m) = (n as i64, max_neighbours as i64);
    NeighbourTensors {
        tokens: Tensor::of_slice(&tokens).reshape(&[n, m, width as i64]),
        mask: Tensor::of_slice(&mask).reshape(&[n, m]),
        actions: Tensor::of_slice(&acts).reshape(&[n, m, 2]),
    }
}

/// A batch of neighbourhoods as rows of a table of distinct observations, for the
/// coordinator's attention: a neighbour's observation is some agent's own observation at
/// that step, so across a batch the same vectors recur up to `max_neighbours` times. The
/// attention projects each distinct vector once and gathers the projections per slot
/// ([`super::nets::CrossAttention::forward_table`]) instead of projecting `[N, M]` padded
/// tokens; the result equals the dense path's ([`neighbour_tensors`]).
#[derive(Debug)]
pub struct NeighbourTable {
    /// `[U, D]` the distinct neighbour observations; row 0 is zeros (padding points there).
    pub observations: Tensor,
    /// `[N, M]` (int64) the row of `observations` in each slot; 0 in padding.
    pub index: Tensor,
    /// `[N, M, 2]` relative position / radius; zeros in padding.
    pub relative: Tensor,
    /// `[N, M]` 1 for a real neighbour, 0 for padding.
    pub mask: Tensor,
}

impl NeighbourTable {
    /// `n` empty neighbourhoods (no slots): what [`neighbour_table`] builds for agents with
    /// no neighbour within the radius.
    pub fn empty(n: usize, obs_size: usize) -> Self {
        let n = n as i64;
        Self {
            observations: Tensor::zeros(&[1, obs_size as i64], (Kind::Float, Device::Cpu)),
            index: Tensor::zeros(&[n, 0], (Kind::Int64, Device::Cpu)),
            relative: Tensor::zeros(&[n, 0, 2], (Kind::Float, Device::Cpu)),
            mask: Tensor::zeros(&[n, 0], (Kind::Float, Device::Cpu)),
        }
    }

    /// The neighbourhoods at `idx` (a minibatch), with a table of only the observations
    /// their slots use: a minibatch of a large batch references a small part of the batch's
    /// table, and projecting all of it in every minibatch would cost more than the padded
    /// tokens it replaces.
    pub fn rows(&self, idx: &Tensor) -> Self {
        let index = self.index.index_select(0, idx);
        let (used, inverse) = index.reshape(&[-1]).internal_unique(true, true);
        Self {
            observations: self.observations.index_select(0, &used),
            index: inverse.reshape(&index.size()),
            relative: self.relative.index_select(0, idx),
            mask: self.mask.index_select(0, idx),
        }
    }
}

/// A cheap multiply-rotate hash of a vector's bits (FxHash's step; the table is built on
/// every environment step, for the coordinator's forward, and needs no DoS-resistant
/// hash). A bucket's rows are compared bit for bit, so a collision costs a comparison,
/// never a wrong row.
fn bits_hash(values: &[f32]) -> u64 {
    values.iter().fold(values.len() as u64, |h, v| {
        (h.rotate_left(5) ^ u64::from(v.to_bits())).wrapping_mul(0x517c_c1b7_2722_0a95)
    })
}

/// Builds the [`NeighbourTable`] of `states`: same neighbours in the same slots as
/// [`neighbour_tensors`] (nearest first, within `radius`, at most `max_neighbours`), but
/// only as many slots as the fullest neighbourhood needs (padding has zero weight, so
/// fewer padding slots change nothing but the cost); observations equal bit for bit share
/// a row.
pub fn neighbour_table(
    states: &[&AgentState],
    obs_size: usize,
    max_neighbours: usize,
    radius: f32,
) -> NeighbourTable {
    use std::collections::hash_map::Entry;
    use std::collections::HashMap;
    let n = states.len();
    let slots = states
        .iter()
        .map(|s| domain_neighbours(s, radius, max_neighbours).count())
        .max()
        .unwrap_or(0);
    let mut rows: Vec<&[f32]> = Vec::new();
    // Hash of the bits -> rows with that hash (compared bit for bit: no false sharing).
    let mut by_hash: HashMap<u64, Vec<i64>> = HashMap::new();
    let mut index = vec![0i64; n * slots];
    let mut relative = vec![0f32; n * slots * 2];
    let mut mask = vec![0f32; n * slots];
    let same = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
    for (i, s) in states.iter().enumerate() {
        for (slot, (_, nb)) in domain_neighbours(s, radius, max_neighbours).enumerate() {
            let candidates = match by_hash.entry(bits_hash(&nb.obs)) {
                Entry::Occupied(e) => e.into_mut(),
                Entry::Vacant(e) => e.insert(Vec::new()),
            };
            let row = match candidates
                .iter()
                .find(|&&r| same(rows[r as usize - 1], &nb.obs))
            {
                Some(&r) => r,
                None => {
                    rows.push(&nb.obs);
                    let r = rows.len() as i64; // row 0 is the padding row
                    candidates.push(r);
                    r
                }
            };
            let at = i * slots + slot;
            index[at] = row;
            relative[at * 2] = nb.relative_position[0] / radius;
            relative[at * 2 + 1] = nb.relative_position[1] / radius;
            mask[at] = 1.0;
        }
    }
    let mut table = vec![0f32; (rows.len() + 1) * obs_size];
    for (r, obs) in rows.iter().enumerate() {
        table[(r + 1) * obs_size..(r + 2) * obs_size].copy_from_slice(obs);
    }
    let (n, m) = (n as i64, slots as i64);
    NeighbourTable {
        observations: Tensor::of_slice(&table).reshape(&[rows.len() as i64 + 1, obs_size as i64]),
        index: Tensor::of_slice(&index).reshape(&[n, m]),
        relative: Tensor::of_slice(&relative).reshape(&[n, m, 2]),
        mask: Tensor::of_slice(&mask).reshape(&[n, m]),
    }
}

/// Rows of `t` at `idx` (a minibatch).
pub fn rows(t: &Tensor, idx: &Tensor) -> Tensor {
    t.index_select(0, idx)
}

/// A `[N]` float tensor into a `Vec<f32>`.
pub fn to_vec(t: &Tensor) -> Vec<f32> {
    Vec::<f32>::from(&t.to_kind(Kind::Float).reshape(&[-1]))
}

/// The tensors every algorithm needs from a rollout, in the flat step order.
#[derive(Debug)]
pub struct CommonBatch {
    /// `[N, 2]` raw (unclipped) actions.
    pub actions: Tensor,
    /// `[N]` log pi_old(a_t).
    pub old_log_prob: Tensor,
    /// `[N, 2]` mean and log standard deviation of pi_old at each step.
    pub old_mean: Tensor,
    pub old_log_std: Tensor,
    /// Own rewards r_t.
    pub rewards: Vec<f32>,
    /// Trajectory spans into the flat order.
    pub spans: Vec<std::ops::Range<usize>>,
    pub len: usize,
}

impl CommonBatch {
    pub fn new(rollout: &Rollout) -> Self {
        let steps: Vec<&StepRecord> = rollout.steps().collect();
        Self {
            actions: action_matrix(steps.iter().map(|s| &s.raw_action)),
            old_log_prob: Tensor::of_slice(&steps.iter().map(|s| s.log_prob).collect::<Vec<_>>()),
            old_mean: action_matrix(steps.iter().map(|s| &s.dist.mean)),
            old_log_std: action_matrix(steps.iter().map(|s| &s.dist.log_std)),
            rewards: steps.iter().map(|s| s.reward).collect(),
            spans: rollout.spans(),
            len: steps.len(),
        }
    }

    /// The behaviour policy's rows at `idx` (a minibatch).
    pub fn behaviour(&self, idx: &Tensor) -> super::ppo::Behaviour {
        super::ppo::Behaviour {
            actions: rows(&self.actions, idx),
            log_prob: rows(&self.old_log_prob, idx),
            mean: rows(&self.old_mean, idx),
            log_std: rows(&self.old_log_std, idx),
        }
    }
}
