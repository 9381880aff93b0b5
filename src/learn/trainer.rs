//! The trainer: collect a rollout, update, log, checkpoint; and deterministic evaluation.
//!
//! Generic over any [`ParallelEnv`], so the SUMO environment and the synthetic fixture are
//! driven alike. The CLI stays a thin layer: it builds an env and a [`LearnConfig`], calls
//! [`Trainer::train`] with a progress callback (for a bar with steps/s), appends each
//! [`ProgressRow`] to `progress.csv` and calls [`Trainer::save_checkpoint`].

use std::path::Path;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::checkpoint::{self, CheckpointMeta, RngState, FORMAT_VERSION};
use super::collector::RolloutCollector;
use super::metrics::{EpisodeMetrics, MetricsSummary, ProgressRow};
use super::{build_learner, ActMode, LearnConfig, LearnError, Learner};
use crate::env::api::ParallelEnv;

/// A training run in progress.
pub struct Trainer<E: ParallelEnv> {
    pub env: E,
    pub learner: Box<dyn Learner>,
    config: LearnConfig,
    obs_size: usize,
    collector: RolloutCollector,
    rng: ChaCha8Rng,
    iteration: u64,
}

impl<E: ParallelEnv> Trainer<E> {
    /// A fresh run (the config is resolved here).
    pub fn new(env: E, config: LearnConfig) -> Result<Self, LearnError> {
        let config = config.resolve()?;
        let obs_size = env.observation_size();
        let learner = build_learner(&config, obs_size)?;
        Ok(Self {
            collector: RolloutCollector::new(config.seed, config.neighbourhood.radius),
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            env,
            learner,
            config,
            obs_size,
            iteration: 0,
        })
    }

    /// Resumes a run from a checkpoint: same config, weights, Adam moments, counters and
    /// RNG stream. The environment starts a new episode (its seed continues the sequence).
    pub fn resume(env: E, path: &Path) -> Result<Self, LearnError> {
        let ckpt = checkpoint::load(path)?;
        let config = ckpt.meta.config()?;
        if env.observation_size() != ckpt.meta.obs_size {
            return Err(LearnError::CheckpointRead {
                path: path.to_path_buf(),
                reason: format!(
                    "observation size {} in checkpoint, {} in environment",
                    ckpt.meta.obs_size,
                    env.observation_size()
                ),
            });
        }
        let mut trainer = Self::new(env, config)?;
        checkpoint::restore_into(trainer.learner.as_mut(), &ckpt, path)?;
        trainer.collector.counters = ckpt.meta.counters;
        trainer.iteration = ckpt.meta.iteration;
        trainer.rng = ckpt
            .meta
            .rng
            .restore()
            .map_err(|reason| LearnError::CheckpointRead {
                path: path.to_path_buf(),
                reason,
            })?;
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

    /// One iteration: collect `ppo.train_batch` agent-steps, update, return the log row.
    pub fn iterate(&mut self) -> Result<ProgressRow, LearnError> {
        let start = Instant::now();
        let (rollout, episodes) = self.collector.collect(
            &mut self.env,
            self.learner.as_mut(),
            self.config.ppo.train_batch,
            &mut self.rng,
        )?;
        let stats = self.learner.update(&rollout, &mut self.rng)?;
        self.iteration += 1;
        let summary = MetricsSummary::of(&episodes);
        let c = self.collector.counters;
        let agent_steps = rollout.agent_steps().max(1);
        Ok(ProgressRow {
            iteration: self.iteration,
            env_steps: c.env_steps,
            agent_steps: c.agent_steps,
            episodes: c.episodes_finished,
            success_rate: summary.success_rate,
            safety: summary.safety,
            efficiency: summary.efficiency,
            mean_reward: rollout.steps().map(|s| s.reward as f64).sum::<f64>() / agent_steps as f64,
            policy_loss: stats.policy_loss,
            value_loss: stats.value_loss,
            entropy: stats.entropy,
            aux_loss: stats.aux_loss,
            approx_kl: stats.approx_kl,
            clip_fraction: stats.clip_fraction,
            steps_per_second: rollout.env_steps as f64 / start.elapsed().as_secs_f64().max(1e-9),
        })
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
            counters: self.collector.counters,
            rng: RngState::of(&self.rng),
        }
    }

    /// Writes a checkpoint atomically (the previous file survives any failure).
    pub fn save_checkpoint(&self, path: &Path) -> Result<(), LearnError> {
        checkpoint::save(path, self.learner.as_ref(), &self.checkpoint_meta())
    }

    /// Evaluates the current policy deterministically on the trainer's env (see
    /// [`evaluate`]); the training episode in progress is abandoned.
    pub fn evaluate(
        &mut self,
        episodes: usize,
        seed: u64,
    ) -> Result<Vec<EpisodeMetrics>, LearnError> {
        let radius = self.config.neighbourhood.radius;
        let out = evaluate(&mut self.env, self.learner.as_mut(), episodes, seed, radius);
        // The collector's episode was interrupted: start the next one fresh.
        let counters = self.collector.counters;
        self.collector = RolloutCollector::new(self.config.seed, radius);
        self.collector.counters = counters;
        out
    }
}

/// Runs `episodes` episodes (seeds `seed`, `seed + 1`, ...) with the policy mean and
/// returns per-episode metrics (success rate, safety, efficiency: SCENARIOS.md).
pub fn evaluate<E: ParallelEnv>(
    env: &mut E,
    learner: &mut dyn Learner,
    episodes: usize,
    seed: u64,
    radius: f32,
) -> Result<Vec<EpisodeMetrics>, LearnError> {
    let mut collector = RolloutCollector::new(seed, radius);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let out = collector.run_episodes(env, learner, episodes, ActMode::Deterministic, &mut rng);
    learner.episode_reset();
    out
}
