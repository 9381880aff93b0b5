//! The trainer: collect a rollout, update, log, checkpoint; and deterministic evaluation.
//!
//! Generic over any [`ParallelEnv`], so the SUMO environment and the synthetic fixture are
//! driven alike. The CLI stays a thin layer: it builds an env and a [`LearnConfig`], calls
//! [`Trainer::train`] with a progress callback (for a bar with steps/s), appends each
//! [`ProgressRow`] to `progress.csv` and calls [`Trainer::save_checkpoint`].

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::buffer::Rollout;
use super::checkpoint::{self, CheckpointMeta, RngState, FORMAT_VERSION};
use super::collector::{
    BatchSize, CollectorCounters, EpisodeObserver, NoObserver, RolloutCollector,
};
use super::metrics::{EpisodeMetrics, MetricsSummary, ProgressRow};
use super::parallel::collect_side_by_side;
use super::{build_learner, ActMode, LearnConfig, LearnError, Learner};
use crate::env::api::{Action, AgentId, AgentInfo, Observation, ParallelEnv, StepResult};

/// Episode seeds of env `k` (of K side by side) start at `seed + k * 2^32`, so the K
/// streams never overlap in practice and env 0 keeps the single-env seeds.
const ENV_SEED_STRIDE: u64 = 1 << 32;

/// Where the trainer's wall-clock time went (for `bench train` and the progress line).
///
/// With overlapped sampling the two run at once, so `sampling + updating` exceeds `wall`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrainTimings {
    /// Collecting rollouts: environment steps plus the policy's forward passes.
    pub sampling: Duration,
    /// Learner updates (advantages and PPO epochs).
    pub updating: Duration,
    /// Wall-clock time of the timed iterations.
    pub wall: Duration,
    /// Iterations timed.
    pub iterations: u64,
    /// Environment steps (summed over the envs) and agent-steps in the timed iterations.
    pub env_steps: u64,
    pub agent_steps: u64,
}

impl TrainTimings {
    /// Total timed (wall-clock) seconds.
    pub fn total_seconds(&self) -> f64 {
        self.wall.as_secs_f64()
    }

    /// Collecting's share of the collecting + updating time (0 with nothing timed).
    pub fn sampling_share(&self) -> f64 {
        let t = (self.sampling + self.updating).as_secs_f64();
        if t > 0.0 {
            self.sampling.as_secs_f64() / t
        } else {
            0.0
        }
    }

    /// Agent-steps per second, learning included.
    pub fn agent_steps_per_second(&self) -> f64 {
        self.agent_steps as f64 / self.total_seconds().max(1e-9)
    }

    /// Environment steps per second, learning included.
    pub fn env_steps_per_second(&self) -> f64 {
        self.env_steps as f64 / self.total_seconds().max(1e-9)
    }

    /// Projected wall-clock seconds for `env_steps` environment steps at this speed.
    pub fn projected_seconds(&self, env_steps: u64) -> f64 {
        env_steps as f64 / self.env_steps_per_second().max(1e-9)
    }
}

/// An env whose agent ids get a prefix (`e<k>/`), so that K envs driven by one learner
/// never share an id (the learners keep per-agent memory keyed by id). With one env the
/// prefix is empty and ids are the env's own.
struct Tagged<E> {
    env: E,
    prefix: String,
}

impl<E> Tagged<E> {
    fn tag(&self, id: &AgentId) -> AgentId {
        if self.prefix.is_empty() {
            id.clone()
        } else {
            AgentId(format!("{}{}", self.prefix, id.0))
        }
    }

    fn untag(&self, id: &AgentId) -> AgentId {
        AgentId(
            id.0.strip_prefix(self.prefix.as_str())
                .unwrap_or(&id.0)
                .to_string(),
        )
    }

    fn tag_map<V>(&self, m: BTreeMap<AgentId, V>) -> BTreeMap<AgentId, V> {
        if self.prefix.is_empty() {
            return m;
        }
        m.into_iter().map(|(k, v)| (self.tag(&k), v)).collect()
    }

    fn tag_infos(&self, m: BTreeMap<AgentId, AgentInfo>) -> BTreeMap<AgentId, AgentInfo> {
        if self.prefix.is_empty() {
            return m;
        }
        m.into_iter()
            .map(|(k, mut info)| {
                for n in &mut info.neighbours {
                    n.id = self.tag(&n.id);
                }
                (self.tag(&k), info)
            })
            .collect()
    }
}

impl<E: ParallelEnv> ParallelEnv for Tagged<E> {
    type Error = E::Error;

    fn observation_size(&self) -> usize {
        self.env.observation_size()
    }

    fn reset(
        &mut self,
        seed: u64,
    ) -> Result<(BTreeMap<AgentId, Observation>, BTreeMap<AgentId, AgentInfo>), Self::Error> {
        let (obs, infos) = self.env.reset(seed)?;
        Ok((self.tag_map(obs), self.tag_infos(infos)))
    }

    fn step(&mut self, actions: &BTreeMap<AgentId, Action>) -> Result<StepResult, Self::Error> {
        let r = if self.prefix.is_empty() {
            self.env.step(actions)?
        } else {
            let actions = actions.iter().map(|(k, a)| (self.untag(k), *a)).collect();
            self.env.step(&actions)?
        };
        Ok(StepResult {
            observations: self.tag_map(r.observations),
            rewards: self.tag_map(r.rewards),
            terminations: self.tag_map(r.terminations),
            truncations: self.tag_map(r.truncations),
            infos: self.tag_infos(r.infos),
        })
    }

    fn agents(&self) -> Vec<AgentId> {
        self.env.agents().iter().map(|id| self.tag(id)).collect()
    }
}

/// A batch collected while the previous one was being trained on (overlapped sampling).
struct Pending {
    rollout: Rollout,
    episodes: Vec<EpisodeMetrics>,
    /// The per-env counters before it was collected: what the updates so far have seen.
    counters_before: Vec<CollectorCounters>,
}

/// The update's random stream under overlapped sampling (the collection keeps the run's
/// own stream): a fixed offset of the seed, so an overlapped run is deterministic too.
const UPDATE_SEED_OFFSET: u64 = 0x7570_6461_7465; // "update"

/// A training run in progress, over K >= 1 environments stepped side by side.
///
/// Each iteration collects `ceil(train_batch / K)` steps (environment or agent steps, as
/// `ppo.batch_unit` says) from every env, merges them
/// into one rollout (env 0's trajectories first) and runs one update. With K > 1 the envs
/// step side by side, each on a worker thread ([`collect_side_by_side`]); with K = 1 the
/// env steps on the caller's thread.
///
/// With `learn.overlap` the update of batch n runs on a thread of its own while the envs
/// collect batch n + 1 with a copy of the weights from before that update (`acting`); the
/// copy is refreshed after each update. Counters, rows and checkpoints count only what was
/// trained on: the batch in flight is not saved, a resume collects it anew.
pub struct Trainer<E: ParallelEnv> {
    envs: Vec<Tagged<E>>,
    pub learner: Box<dyn Learner + Send>,
    /// The acting copy of the learner under overlapped sampling.
    acting: Option<Box<dyn Learner + Send>>,
    update_rng: ChaCha8Rng,
    pending: Option<Pending>,
    config: LearnConfig,
    obs_size: usize,
    collectors: Vec<RolloutCollector>,
    rng: ChaCha8Rng,
    iteration: u64,
    timings: TrainTimings,
}

impl<E: ParallelEnv + Send> Trainer<E> {
    /// A fresh run on one env (the config is resolved here).
    pub fn new(env: E, config: LearnConfig) -> Result<Self, LearnError> {
        Self::with_envs(vec![env], config)
    }

    /// A fresh run on K envs stepped side by side (all with the same observation size).
    pub fn with_envs(envs: Vec<E>, config: LearnConfig) -> Result<Self, LearnError> {
        let config = config.resolve()?;
        let obs_size = match envs.first() {
            Some(e) => e.observation_size(),
            None => {
                return Err(LearnError::Config(
                    "at least one environment is needed".into(),
                ))
            }
        };
        if let Some(e) = envs.iter().find(|e| e.observation_size() != obs_size) {
            return Err(LearnError::EnvContract(format!(
                "environments disagree on the observation size ({obs_size} and {})",
                e.observation_size()
            )));
        }
        let learner = build_learner(&config, obs_size)?;
        let acting = if config.overlap {
            Some(build_learner(&config, obs_size)?)
        } else {
            None
        };
        let k = envs.len();
        let radius = config.neighbourhood.radius;
        let collectors = (0..k as u64)
            .map(|i| RolloutCollector::new(config.seed.wrapping_add(i * ENV_SEED_STRIDE), radius))
            .collect();
        let envs = envs
            .into_iter()
            .enumerate()
            .map(|(i, env)| Tagged {
                env,
                prefix: if k == 1 {
                    String::new()
                } else {
                    format!("e{i}/")
                },
            })
            .collect();
        let mut trainer = Self {
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            update_rng: ChaCha8Rng::seed_from_u64(config.seed.wrapping_add(UPDATE_SEED_OFFSET)),
            pending: None,
            acting,
            envs,
            learner,
            collectors,
            config,
            obs_size,
            iteration: 0,
            timings: TrainTimings::default(),
        };
        trainer.sync_acting()?;
        Ok(trainer)
    }

    /// Copies the learner's weights into the acting copy (overlapped sampling).
    fn sync_acting(&mut self) -> Result<(), LearnError> {
        if let Some(acting) = self.acting.as_mut() {
            acting
                .model_mut()
                .vs
                .copy(&self.learner.model().vs)
                .map_err(LearnError::Torch)?;
            acting.policy_changed();
        }
        Ok(())
    }

    /// Resumes a single-env run from a checkpoint (see [`Trainer::resume_with_envs`]).
    pub fn resume(env: E, path: &Path) -> Result<Self, LearnError> {
        Self::resume_with_envs(vec![env], path)
    }

    /// Resumes a run from a checkpoint: same config, weights, Adam moments, counters and
    /// RNG stream. Every environment starts a new episode (its seed continues the
    /// sequence): the episodes in progress when the checkpoint was written are abandoned,
    /// because a simulator's state cannot be saved. The number of envs must match.
    pub fn resume_with_envs(envs: Vec<E>, path: &Path) -> Result<Self, LearnError> {
        let ckpt = checkpoint::load(path)?;
        let config = ckpt.meta.config()?;
        let fail = |reason: String| LearnError::CheckpointRead {
            path: path.to_path_buf(),
            reason,
        };
        if let Some(env) = envs
            .iter()
            .find(|e| e.observation_size() != ckpt.meta.obs_size)
        {
            return Err(fail(format!(
                "observation size {} in checkpoint, {} in environment",
                ckpt.meta.obs_size,
                env.observation_size()
            )));
        }
        let per_env = ckpt.meta.per_env_counters();
        if per_env.len() != envs.len() {
            return Err(fail(format!(
                "the run used {} environment(s), {} given",
                per_env.len(),
                envs.len()
            )));
        }
        let mut trainer = Self::with_envs(envs, config)?;
        checkpoint::restore_into(trainer.learner.as_mut(), &ckpt, path)?;
        trainer.sync_acting()?;
        for (c, counters) in trainer.collectors.iter_mut().zip(per_env) {
            c.counters = counters;
        }
        trainer.iteration = ckpt.meta.iteration;
        trainer.rng = ckpt.meta.rng.restore().map_err(fail)?;
        if let Some(update_rng) = &ckpt.meta.update_rng {
            trainer.update_rng = update_rng.restore().map_err(fail)?;
        }
        Ok(trainer)
    }

    /// The resolved config.
    pub fn config(&self) -> &LearnConfig {
        &self.config
    }

    /// Training iterations done.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Number of environments stepped side by side.
    pub fn env_count(&self) -> usize {
        self.envs.len()
    }

    /// Per-env counters of what the updates so far trained on (a batch collected but not
    /// yet trained on, under overlapped sampling, is not counted).
    fn trained_counters(&self) -> Vec<CollectorCounters> {
        match &self.pending {
            Some(p) => p.counters_before.clone(),
            None => self.collectors.iter().map(|c| c.counters).collect(),
        }
    }

    /// Counters summed over the envs (see [`Trainer::trained_counters`]).
    pub fn counters(&self) -> CollectorCounters {
        let mut sum = CollectorCounters::default();
        for c in self.trained_counters() {
            sum.episodes_started += c.episodes_started;
            sum.episodes_finished += c.episodes_finished;
            sum.env_steps += c.env_steps;
            sum.agent_steps += c.agent_steps;
        }
        sum
    }

    /// Where the time went since the trainer was built (or resumed).
    pub fn timings(&self) -> TrainTimings {
        self.timings
    }

    /// One iteration: collect `ppo.train_batch` steps, update, return the log row. Under
    /// overlapped sampling: update on the batch collected last time while the next one is
    /// collected (the first call collects one batch first).
    ///
    /// `env_steps` in the row counts steps of every env (K envs stepped once each = K).
    pub fn iterate(&mut self) -> Result<ProgressRow, LearnError> {
        let start = Instant::now();
        let per_env = BatchSize::per_env(&self.config.ppo, self.envs.len());
        let (rollout, episodes, stats, sampling, updating) = match self.acting.as_mut() {
            None => {
                let (rollout, episodes) = collect_batch(
                    &mut self.envs,
                    &mut self.collectors,
                    self.learner.as_mut(),
                    per_env,
                    &mut self.rng,
                )?;
                let sampled = Instant::now();
                let stats = self.learner.update(&rollout, &mut self.rng)?;
                (rollout, episodes, stats, sampled - start, sampled.elapsed())
            }
            Some(acting) => {
                let (pending, first) = match self.pending.take() {
                    Some(p) => (p, Duration::ZERO),
                    None => {
                        let counters_before = self.collectors.iter().map(|c| c.counters).collect();
                        let (rollout, episodes) = collect_batch(
                            &mut self.envs,
                            &mut self.collectors,
                            acting.as_mut(),
                            per_env,
                            &mut self.rng,
                        )?;
                        let p = Pending {
                            rollout,
                            episodes,
                            counters_before,
                        };
                        (p, start.elapsed())
                    }
                };
                let counters_before = self.collectors.iter().map(|c| c.counters).collect();
                let (learner, update_rng, rollout) =
                    (&mut self.learner, &mut self.update_rng, &pending.rollout);
                let (envs, collectors, rng) = (&mut self.envs, &mut self.collectors, &mut self.rng);
                let (updated, next, collecting) = std::thread::scope(|s| {
                    let update = s.spawn(move || {
                        let t = Instant::now();
                        (learner.update(rollout, update_rng), t.elapsed())
                    });
                    let t = Instant::now();
                    let next = collect_batch(envs, collectors, acting.as_mut(), per_env, rng);
                    let collecting = t.elapsed();
                    let updated = update
                        .join()
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
                    (updated, next, collecting)
                });
                let (stats, updating) = (updated.0?, updated.1);
                let (rollout, episodes) = next?;
                self.pending = Some(Pending {
                    rollout,
                    episodes,
                    counters_before,
                });
                self.sync_acting()?;
                (
                    pending.rollout,
                    pending.episodes,
                    stats,
                    first + collecting,
                    updating,
                )
            }
        };
        let wall = start.elapsed();
        self.timings.sampling += sampling;
        self.timings.updating += updating;
        self.timings.wall += wall;
        self.timings.iterations += 1;
        self.timings.env_steps += rollout.env_steps as u64;
        self.timings.agent_steps += rollout.agent_steps() as u64;
        self.iteration += 1;
        let summary = MetricsSummary::of(&episodes);
        let ended = summary.episodes > 0;
        let c = self.counters();
        let agent_steps = rollout.agent_steps().max(1);
        Ok(ProgressRow {
            iteration: self.iteration,
            env_steps: c.env_steps,
            agent_steps: c.agent_steps,
            episodes: c.episodes_finished,
            success_rate: ended.then_some(summary.success_rate),
            safety: ended.then_some(summary.safety),
            efficiency: ended.then_some(summary.efficiency),
            mean_reward: rollout.steps().map(|s| s.reward as f64).sum::<f64>() / agent_steps as f64,
            policy_loss: stats.policy_loss,
            value_loss: stats.value_loss,
            entropy: stats.entropy,
            aux_loss: stats.aux_loss,
            approx_kl: stats.approx_kl,
            kl: stats.kl,
            kl_coeff: stats.kl_coeff,
            explained_variance: stats.explained_variance,
            clip_fraction: stats.clip_fraction,
            steps_per_second: rollout.env_steps as f64 / wall.as_secs_f64().max(1e-9),
            team: stats.team,
        })
    }

    /// Measures training speed: `warmup` untimed iterations (allocations, caches), then
    /// iterations until at least `env_steps` more environment steps are done; returns the
    /// timings of the measured part only.
    pub fn bench(
        &mut self,
        warmup: u64,
        env_steps: u64,
        on_progress: &mut dyn FnMut(&ProgressRow),
    ) -> Result<TrainTimings, LearnError> {
        for _ in 0..warmup {
            let row = self.iterate()?;
            on_progress(&row);
        }
        self.timings = TrainTimings::default();
        while self.timings.env_steps < env_steps {
            let row = self.iterate()?;
            on_progress(&row);
        }
        Ok(self.timings)
    }

    /// Runs `iterations` iterations, calling `on_progress` after each.
    pub fn train(
        &mut self,
        iterations: u64,
        on_progress: &mut dyn FnMut(&ProgressRow),
    ) -> Result<Vec<ProgressRow>, LearnError> {
        let mut rows = Vec::new();
        for _ in 0..iterations {
            let row = self.iterate()?;
            on_progress(&row);
            rows.push(row);
        }
        Ok(rows)
    }

    /// The checkpoint metadata of the current state.
    pub fn checkpoint_meta(&self) -> CheckpointMeta {
        CheckpointMeta {
            format_version: FORMAT_VERSION,
            config_toml: self.config.to_toml_string(),
            obs_size: self.obs_size,
            iteration: self.iteration,
            counters: self.counters(),
            env_counters: self.trained_counters(),
            rng: RngState::of(&self.rng),
            update_rng: Some(RngState::of(&self.update_rng)),
        }
    }

    /// Writes a checkpoint atomically (the previous file survives any failure).
    pub fn save_checkpoint(&self, path: &Path) -> Result<(), LearnError> {
        checkpoint::save(path, self.learner.as_ref(), &self.checkpoint_meta())
    }

    /// Evaluates the current policy deterministically on env 0 (see [`evaluate`]); the
    /// training episodes in progress are abandoned (every env starts a new one).
    pub fn evaluate(
        &mut self,
        episodes: usize,
        seed: u64,
    ) -> Result<Vec<EpisodeMetrics>, LearnError> {
        let radius = self.config.neighbourhood.radius;
        let out = evaluate(
            &mut self.envs[0],
            self.learner.as_mut(),
            episodes,
            seed,
            radius,
            ActMode::Deterministic,
            &mut NoObserver,
        );
        self.abandon_episodes();
        out
    }

    /// Abandons the episodes in progress: every env starts a new one at the next
    /// iteration (seeds continue the sequence), and under overlapped sampling the batch in
    /// flight is dropped (its steps were never counted). This is exactly what a resume
    /// does, so a run that calls it at iteration N matches a run checkpointed at N and
    /// resumed, in both modes.
    pub fn abandon_episodes(&mut self) {
        let radius = self.config.neighbourhood.radius;
        let trained = self.trained_counters();
        self.pending = None;
        for ((i, c), counters) in self.collectors.iter_mut().enumerate().zip(trained) {
            *c = RolloutCollector::new(
                self.config.seed.wrapping_add(i as u64 * ENV_SEED_STRIDE),
                radius,
            );
            c.counters = counters;
        }
        self.learner.episode_reset();
        if let Some(acting) = self.acting.as_mut() {
            acting.episode_reset();
        }
    }
}

/// Collects one batch from the envs: on the caller's thread with one env, side by side
/// with several ([`collect_side_by_side`]), merged into one rollout (env 0's first).
fn collect_batch<E: ParallelEnv + Send>(
    envs: &mut [Tagged<E>],
    collectors: &mut [RolloutCollector],
    learner: &mut dyn Learner,
    per_env: BatchSize,
    rng: &mut ChaCha8Rng,
) -> Result<(Rollout, Vec<EpisodeMetrics>), LearnError> {
    if let [env] = envs {
        return collectors[0].collect(env, learner, per_env, rng);
    }
    let (rollouts, episodes) = collect_side_by_side(envs, collectors, learner, per_env, rng)?;
    let mut rollout = Rollout::default();
    for r in rollouts {
        rollout.trajectories.extend(r.trajectories);
        rollout.env_steps += r.env_steps;
    }
    Ok((rollout, episodes))
}

/// Runs `episodes` episodes (seeds `seed`, `seed + 1`, ...) and returns per-episode metrics
/// (success rate, safety, efficiency: SCENARIOS.md). `mode` is [`ActMode::Deterministic`]
/// (the policy mean: every evaluation of the protocol) or [`ActMode::Sample`] (acting as in
/// training, the draws seeded with `seed`, so it is reproducible too).
/// `observer` sees every reset and step (e.g. a progress line; [`NoObserver`] for none).
pub fn evaluate<E: ParallelEnv>(
    env: &mut E,
    learner: &mut dyn Learner,
    episodes: usize,
    seed: u64,
    radius: f32,
    mode: ActMode,
    observer: &mut dyn EpisodeObserver<E>,
) -> Result<Vec<EpisodeMetrics>, LearnError> {
    let mut collector = RolloutCollector::new(seed, radius);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Per-agent memory left from training (held orders, LCFs) must not leak into an
    // evaluation episode that reuses agent ids.
    learner.episode_reset();
    let out = collector.run_episodes_observed(env, learner, episodes, mode, &mut rng, observer);
    learner.episode_reset();
    out
}
