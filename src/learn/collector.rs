//! The rollout collector: drives any [`ParallelEnv`] with a [`Learner`] and does the
//! per-agent bookkeeping.
//!
//! Agents appear (spawn, respawn) and disappear (terminate, truncate) at any step. The
//! collector keeps one open trajectory per live agent, closes it when the agent finishes
//! (terminated: bootstrap 0; truncated: bootstrap from the final observation) and, when the
//! rollout has enough agent-steps, closes the still-open ones as [`TrajectoryEnd::Ongoing`]
//! (bootstrap from the current observation). Episodes run across rollouts: the next
//! `collect` continues where the last one stopped. Episode n (counted from 0) is reset
//! with seed `seed + n`.
//!
//! Neighbourhoods: an agent's neighbours are the live agents its `AgentInfo` lists within
//! the radius; their observations, and (after the step) their actions and rewards, are
//! stored with the step. An agent missing from `infos` counts as having no neighbours.

use std::collections::{BTreeMap, BTreeSet};

use rand_chacha::ChaCha8Rng;

use super::buffer::{AgentState, NeighbourState, Rollout, StepRecord, Trajectory, TrajectoryEnd};
use super::metrics::EpisodeMetrics;
use super::policy::clip_action;
use super::{ActMode, LearnError, Learner};
use crate::env::api::{Action, AgentId, AgentInfo, Observation, Outcome, ParallelEnv, StepResult};

/// Hooks into [`RolloutCollector::run_episodes_observed`]: what a replay or an export
/// needs to see (decisions with their context, outcomes) and do (per-episode SUMO
/// options, per-step commands) without a second pass over the environment. Every method
/// has a no-op default. An error stops the run; it is returned as [`LearnError::Env`].
pub trait EpisodeObserver<E> {
    /// Before the reset of episode `episode` (counted from 0), which uses `seed`.
    fn before_reset(&mut self, _env: &mut E, _episode: u64, _seed: u64) -> ObserverResult {
        Ok(())
    }
    /// After the reset: the agents of the first step.
    fn episode_started(&mut self, _env: &mut E, _agents: &[AgentId]) -> ObserverResult {
        Ok(())
    }
    /// After the learner decided and before the env steps: `decisions[i]` is for
    /// `acting[i]` (its context carries e.g. TraCo's order z). Commands queued on the env
    /// here travel with this step.
    fn before_step(
        &mut self,
        _env: &mut E,
        _acting: &[AgentId],
        _decisions: &[super::Decision],
    ) -> ObserverResult {
        Ok(())
    }
    /// After the step.
    fn after_step(&mut self, _env: &mut E, _step: &ObservedStep<'_>) -> ObserverResult {
        Ok(())
    }
    /// True when the observer has seen what it needed: the run stops after this step,
    /// before its episodes are complete (e.g. `env inspect` at a given step).
    fn done(&self) -> bool {
        false
    }
}

/// An observer that does nothing (plain training and evaluation).
#[derive(Debug, Default, Clone, Copy)]
pub struct NoObserver;

impl<E> EpisodeObserver<E> for NoObserver {}

/// What an [`EpisodeObserver`] may fail with.
pub type ObserverResult = Result<(), Box<dyn std::error::Error + Send + Sync>>;

/// One step as an [`EpisodeObserver`] sees it.
#[derive(Debug)]
pub struct ObservedStep<'a> {
    /// The episode (counted from 0) and its seed.
    pub episode: u64,
    pub seed: u64,
    /// Steps of this episode including this one (the first step is 1).
    pub episode_step: u64,
    /// The agents that finished in this step, with their outcomes.
    pub finished: &'a [(AgentId, Outcome)],
    /// Agents that appeared in this step (respawns; they act from the next step).
    pub born: &'a [AgentId],
    /// The agents alive after the step.
    pub alive: &'a BTreeSet<AgentId>,
    /// True when this step ended the episode.
    pub episode_done: bool,
}

/// A step decided but not yet taken ([`RolloutCollector::decide`]).
#[derive(Debug)]
pub struct PendingStep {
    /// The agents that act, in the env's order, and their decisions.
    pub acting: Vec<AgentId>,
    pub decisions: Vec<super::Decision>,
    /// The clipped actions to step the env with.
    pub actions: BTreeMap<AgentId, Action>,
}

/// What [`RolloutCollector::complete`] reports of a step.
#[derive(Debug)]
pub struct CompletedStep {
    /// Agents that acted in the step.
    pub agent_steps: usize,
    /// The episode's seed and its steps including this one.
    pub seed: u64,
    pub episode_step: u64,
    /// Agents that finished, with their outcomes; agents that appeared; agents alive after.
    pub outcomes: Vec<(AgentId, Outcome)>,
    pub born: Vec<AgentId>,
    pub alive: BTreeSet<AgentId>,
}

/// Counters and position of a collector (saved in checkpoints).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CollectorCounters {
    /// Episodes started (the next reset uses `seed + episodes_started`).
    pub episodes_started: u64,
    /// Episodes finished.
    pub episodes_finished: u64,
    pub env_steps: u64,
    pub agent_steps: u64,
}

/// How much one rollout collects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BatchSize {
    /// This many environment steps.
    EnvSteps(usize),
    /// At least this many agent-steps.
    AgentSteps(usize),
}

impl BatchSize {
    /// The batch of one of `envs` environments side by side for the config's
    /// `train_batch` (each collects its share, rounded up).
    pub fn per_env(cfg: &super::config::PpoConfig, envs: usize) -> Self {
        let share = cfg.train_batch.div_ceil(envs.max(1));
        match cfg.batch_unit {
            super::config::BatchUnit::EnvSteps => BatchSize::EnvSteps(share),
            super::config::BatchUnit::AgentSteps => BatchSize::AgentSteps(share),
        }
    }

    /// True when `env_steps` environment steps holding `agent_steps` agent-steps fill it.
    pub fn is_full(self, env_steps: usize, agent_steps: usize) -> bool {
        match self {
            BatchSize::EnvSteps(n) => env_steps >= n,
            BatchSize::AgentSteps(n) => agent_steps >= n,
        }
    }
}

/// Collects rollouts; see the module doc.
#[derive(Debug)]
pub struct RolloutCollector {
    seed: u64,
    radius: f32,
    pub counters: CollectorCounters,
    in_episode: bool,
    live: BTreeMap<AgentId, AgentState>,
    open: BTreeMap<AgentId, Vec<StepRecord>>,
    last_actions: BTreeMap<AgentId, Action>,
    seen: BTreeSet<AgentId>,
    episode: EpisodeMetrics,
}

impl RolloutCollector {
    /// A collector whose episodes are seeded from `seed`, with neighbours within `radius`.
    pub fn new(seed: u64, radius: f32) -> Self {
        Self {
            seed,
            radius,
            counters: CollectorCounters::default(),
            in_episode: false,
            live: BTreeMap::new(),
            open: BTreeMap::new(),
            last_actions: BTreeMap::new(),
            seen: BTreeSet::new(),
            episode: EpisodeMetrics::default(),
        }
    }

    /// Collects `batch` steps, sampling actions: exactly `batch` environment steps, or at
    /// least `batch` agent-steps (whole env steps, so up to one step's agents more).
    /// Returns the rollout and the episodes that finished.
    pub fn collect<E: ParallelEnv>(
        &mut self,
        env: &mut E,
        learner: &mut dyn Learner,
        batch: BatchSize,
        rng: &mut ChaCha8Rng,
    ) -> Result<(Rollout, Vec<EpisodeMetrics>), LearnError> {
        let mut rollout = Rollout::default();
        let mut finished = Vec::new();
        let mut collected = 0;
        while !batch.is_full(rollout.env_steps, collected) {
            collected += self.step(
                env,
                learner,
                ActMode::Sample,
                rng,
                Some(&mut rollout),
                &mut finished,
                None,
            )?;
            rollout.env_steps += 1;
        }
        self.close_open_trajectories(&mut rollout)?;
        Ok((rollout, finished))
    }

    /// Ends a rollout: the trajectories of the agents still alive go into it as
    /// [`TrajectoryEnd::Ongoing`] (bootstrapped from their current state); the agents
    /// continue in the next rollout.
    pub fn close_open_trajectories(&mut self, rollout: &mut Rollout) -> Result<(), LearnError> {
        for (id, steps) in std::mem::take(&mut self.open) {
            if steps.is_empty() {
                continue;
            }
            let state = self.live.get(&id).cloned().ok_or_else(|| {
                LearnError::EnvContract(format!("open trajectory of {id} without a live state"))
            })?;
            rollout.trajectories.push(Trajectory {
                agent: id,
                episode: self.counters.episodes_started.saturating_sub(1),
                steps,
                end: TrajectoryEnd::Ongoing(state),
            });
        }
        Ok(())
    }

    /// Runs `episodes` whole episodes in `mode` without recording steps (evaluation).
    /// An episode in progress is abandoned first, so every returned episode is whole.
    pub fn run_episodes<E: ParallelEnv>(
        &mut self,
        env: &mut E,
        learner: &mut dyn Learner,
        episodes: usize,
        mode: ActMode,
        rng: &mut ChaCha8Rng,
    ) -> Result<Vec<EpisodeMetrics>, LearnError> {
        self.in_episode = false;
        self.open.clear();
        let mut finished = Vec::new();
        while finished.len() < episodes {
            self.step(env, learner, mode, rng, None, &mut finished, None)?;
        }
        Ok(finished)
    }

    /// [`run_episodes`](Self::run_episodes) with an [`EpisodeObserver`] called around every
    /// reset and step (replay, FCD export).
    pub fn run_episodes_observed<E: ParallelEnv>(
        &mut self,
        env: &mut E,
        learner: &mut dyn Learner,
        episodes: usize,
        mode: ActMode,
        rng: &mut ChaCha8Rng,
        observer: &mut dyn EpisodeObserver<E>,
    ) -> Result<Vec<EpisodeMetrics>, LearnError> {
        self.in_episode = false;
        self.open.clear();
        let mut finished = Vec::new();
        while finished.len() < episodes && !observer.done() {
            self.step(env, learner, mode, rng, None, &mut finished, Some(observer))?;
        }
        Ok(finished)
    }

    fn start_episode<'o, E: ParallelEnv>(
        &mut self,
        env: &mut E,
        learner: &mut dyn Learner,
        observer: Option<&mut (dyn EpisodeObserver<E> + 'o)>,
    ) -> Result<(), LearnError> {
        let seed = self.next_episode_seed();
        let mut observer = observer;
        if let Some(o) = observer.as_deref_mut() {
            o.before_reset(env, self.counters.episodes_started, seed)
                .map_err(LearnError::Env)?;
        }
        let (obs, infos) = env.reset(seed).map_err(|e| LearnError::Env(Box::new(e)))?;
        self.begin_episode(learner, seed, &obs, &infos)?;
        if let Some(o) = observer {
            let agents: Vec<AgentId> = self.seen.iter().cloned().collect();
            o.episode_started(env, &agents).map_err(LearnError::Env)?;
        }
        Ok(())
    }

    /// True when the next step must reset the env first (no episode in progress).
    pub fn needs_reset(&self) -> bool {
        !self.in_episode
    }

    /// The seed of the next episode's reset.
    pub fn next_episode_seed(&self) -> u64 {
        self.seed.wrapping_add(self.counters.episodes_started)
    }

    /// Starts the episode whose reset (with `seed`) returned `obs` and `infos`.
    pub fn begin_episode(
        &mut self,
        learner: &mut dyn Learner,
        seed: u64,
        obs: &BTreeMap<AgentId, Observation>,
        infos: &BTreeMap<AgentId, AgentInfo>,
    ) -> Result<(), LearnError> {
        if obs.is_empty() {
            return Err(LearnError::EnvContract(format!(
                "reset(seed {seed}) returned no agents"
            )));
        }
        self.counters.episodes_started += 1;
        // Forget only this env's agents (an abandoned episode's): with several envs side by
        // side one learner serves them all, so `episode_reset` would wipe the others' memory.
        for id in self.live.keys() {
            learner.agent_finished(id);
        }
        self.last_actions.clear();
        self.open.clear();
        let alive: BTreeSet<AgentId> = obs.keys().cloned().collect();
        self.live = self.states_of(&alive, &alive, obs, infos)?;
        self.seen = alive;
        self.episode = EpisodeMetrics {
            seed,
            spawned: self.seen.len(),
            ..Default::default()
        };
        self.in_episode = true;
        Ok(())
    }

    /// States of `who`, with neighbours taken among `alive`.
    fn states_of(
        &self,
        who: &BTreeSet<AgentId>,
        alive: &BTreeSet<AgentId>,
        obs: &BTreeMap<AgentId, Observation>,
        infos: &BTreeMap<AgentId, AgentInfo>,
    ) -> Result<BTreeMap<AgentId, AgentState>, LearnError> {
        let mut out = BTreeMap::new();
        for id in who {
            let own = obs
                .get(id)
                .ok_or_else(|| LearnError::EnvContract(format!("no observation for agent {id}")))?;
            let neighbours = infos
                .get(id)
                .map(|info| {
                    info.neighbours
                        .iter()
                        .filter(|n| {
                            &n.id != id && n.distance <= self.radius && alive.contains(&n.id)
                        })
                        .filter_map(|n| {
                            obs.get(&n.id).map(|o| NeighbourState {
                                id: n.id.clone(),
                                obs: o.clone(),
                                relative_position: n.relative_position,
                                distance: n.distance,
                                last_action: self
                                    .last_actions
                                    .get(&n.id)
                                    .copied()
                                    .unwrap_or([0.0; 2]),
                            })
                        })
                        .collect()
                })
                .unwrap_or_default();
            out.insert(
                id.clone(),
                AgentState {
                    obs: own.clone(),
                    neighbours,
                },
            );
        }
        Ok(out)
    }

    /// One environment step; returns the agent-steps taken.
    #[allow(clippy::too_many_arguments)]
    fn step<'o, E: ParallelEnv>(
        &mut self,
        env: &mut E,
        learner: &mut dyn Learner,
        mode: ActMode,
        rng: &mut ChaCha8Rng,
        record: Option<&mut Rollout>,
        finished_episodes: &mut Vec<EpisodeMetrics>,
        mut observer: Option<&mut (dyn EpisodeObserver<E> + 'o)>,
    ) -> Result<usize, LearnError> {
        if !self.in_episode {
            self.start_episode(env, learner, observer.as_deref_mut())?;
        }
        let pending = self.decide(env.agents(), learner, mode, rng)?;
        if let Some(o) = observer.as_deref_mut() {
            o.before_step(env, &pending.acting, &pending.decisions)
                .map_err(LearnError::Env)?;
        }
        let result = env
            .step(&pending.actions)
            .map_err(|e| LearnError::Env(Box::new(e)))?;
        let alive: BTreeSet<AgentId> = env.agents().into_iter().collect();
        let done = self.complete(pending, result, alive, learner, record, finished_episodes)?;
        if let Some(o) = observer {
            let step = ObservedStep {
                episode: self.counters.episodes_started - 1,
                seed: done.seed,
                episode_step: done.episode_step,
                finished: &done.outcomes,
                born: &done.born,
                alive: &done.alive,
                episode_done: done.alive.is_empty(),
            };
            o.after_step(env, &step).map_err(LearnError::Env)?;
        }
        Ok(done.agent_steps)
    }

    /// The first half of a step: the learner decides for `acting` (the env's live agents,
    /// in the env's order). The env is then stepped with [`PendingStep::actions`] (here or
    /// on another thread) and the step finished with [`RolloutCollector::complete`].
    pub fn decide(
        &mut self,
        acting: Vec<AgentId>,
        learner: &mut dyn Learner,
        mode: ActMode,
        rng: &mut ChaCha8Rng,
    ) -> Result<PendingStep, LearnError> {
        let views = acting
            .iter()
            .map(|id| {
                self.live.get(id).map(|s| (id, s)).ok_or_else(|| {
                    LearnError::EnvContract(format!("agent {id} is alive but has no observation"))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let decisions = learner.act(&views, mode, rng)?;
        if decisions.len() != acting.len() {
            return Err(LearnError::EnvContract(format!(
                "learner returned {} decisions for {} agents",
                decisions.len(),
                acting.len()
            )));
        }
        let actions: BTreeMap<AgentId, Action> = acting
            .iter()
            .zip(&decisions)
            .map(|(id, d)| (id.clone(), clip_action(d.raw_action)))
            .collect();
        Ok(PendingStep {
            acting,
            decisions,
            actions,
        })
    }

    /// The second half of a step: records the step's `result` (with `alive`, the env's
    /// agents after it), closes the trajectories of the agents that finished and the
    /// episode when nobody is left.
    pub fn complete(
        &mut self,
        pending: PendingStep,
        result: StepResult,
        alive: BTreeSet<AgentId>,
        learner: &mut dyn Learner,
        mut record: Option<&mut Rollout>,
        finished_episodes: &mut Vec<EpisodeMetrics>,
    ) -> Result<CompletedStep, LearnError> {
        let PendingStep {
            acting,
            decisions,
            actions,
        } = pending;
        let mut rewards = Vec::with_capacity(acting.len());
        for id in &acting {
            let r = *result.rewards.get(id).ok_or_else(|| {
                LearnError::EnvContract(format!("no reward for agent {id}, which acted"))
            })?;
            if !r.is_finite() {
                return Err(LearnError::EnvContract(format!("reward of {id} is {r}")));
            }
            rewards.push(r);
        }
        let global_reward = rewards.iter().sum::<f32>() / rewards.len().max(1) as f32;
        self.episode.total_reward += rewards.iter().map(|&r| r as f64).sum::<f64>();

        // Record s_t, a_t, r_t with the neighbours' actions and rewards of this step.
        for ((id, d), &reward) in acting.iter().zip(decisions).zip(&rewards) {
            let state = self.live.remove(id).expect("checked in decide");
            if let Some(_rollout) = record.as_deref_mut() {
                let neighbour_actions = state
                    .neighbours
                    .iter()
                    .map(|n| actions.get(&n.id).copied().unwrap_or([0.0; 2]))
                    .collect();
                let neighbour_rewards = state
                    .neighbours
                    .iter()
                    .map(|n| result.rewards.get(&n.id).copied().unwrap_or(0.0))
                    .collect();
                self.open.entry(id.clone()).or_default().push(StepRecord {
                    state,
                    context: d.context,
                    raw_action: d.raw_action,
                    log_prob: d.log_prob,
                    dist: d.dist,
                    reward,
                    neighbour_actions,
                    neighbour_rewards,
                    global_reward,
                });
            }
            self.last_actions.insert(id.clone(), actions[id]);
        }

        let flag = |m: &BTreeMap<AgentId, bool>, id: &AgentId| m.get(id).copied().unwrap_or(false);
        let done: Vec<&AgentId> = acting
            .iter()
            .filter(|id| flag(&result.terminations, id) || flag(&result.truncations, id))
            .collect();
        for id in &acting {
            let is_done = done.contains(&id);
            if is_done && alive.contains(id) {
                return Err(LearnError::EnvContract(format!(
                    "agent {id} finished but is still listed as alive"
                )));
            }
            if !is_done && !alive.contains(id) {
                return Err(LearnError::EnvContract(format!(
                    "agent {id} vanished without terminating or truncating"
                )));
            }
        }
        let truncated_only: BTreeSet<AgentId> = done
            .iter()
            .filter(|id| !flag(&result.terminations, id))
            .map(|id| (*id).clone())
            .collect();
        let done_set: BTreeSet<AgentId> = done.iter().map(|id| (*id).clone()).collect();
        let mut final_states =
            self.states_of(&done_set, &alive, &result.observations, &result.infos)?;
        let mut outcomes = Vec::with_capacity(done.len());
        for id in done {
            let outcome = result
                .infos
                .get(id)
                .and_then(|i| i.outcome)
                .or_else(|| truncated_only.contains(id).then_some(Outcome::Horizon))
                .ok_or_else(|| {
                    LearnError::EnvContract(format!("agent {id} terminated without an outcome"))
                })?;
            self.episode.record_outcome(outcome);
            outcomes.push((id.clone(), outcome));
            let last = final_states.remove(id).ok_or_else(|| {
                LearnError::EnvContract(format!("no final observation for agent {id}"))
            })?;
            let end = if truncated_only.contains(id) {
                TrajectoryEnd::Truncated(last)
            } else {
                TrajectoryEnd::Terminated(last)
            };
            if let (Some(rollout), Some(steps)) = (record.as_deref_mut(), self.open.remove(id)) {
                rollout.trajectories.push(Trajectory {
                    agent: id.clone(),
                    episode: self.counters.episodes_started - 1,
                    steps,
                    end,
                });
            }
            learner.agent_finished(id);
            self.last_actions.remove(id);
        }
        let mut born = Vec::new();
        for id in &alive {
            if self.seen.insert(id.clone()) {
                self.episode.spawned += 1;
                born.push(id.clone());
            }
        }
        self.live = self.states_of(&alive, &alive, &result.observations, &result.infos)?;
        self.episode.length += 1;
        self.counters.env_steps += 1;
        self.counters.agent_steps += acting.len() as u64;
        let completed = CompletedStep {
            agent_steps: acting.len(),
            seed: self.episode.seed,
            episode_step: self.episode.length as u64,
            outcomes,
            born,
            alive,
        };
        if completed.alive.is_empty() {
            self.in_episode = false;
            self.counters.episodes_finished += 1;
            finished_episodes.push(std::mem::take(&mut self.episode));
        }
        Ok(completed)
    }
}
