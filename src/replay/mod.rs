//! Rolling a trained policy out in SUMO for people and for SUMO's tools: live in
//! `sumo-gui` with coloured cars and screenshots ([`live`]), or as an FCD trace written by
//! SUMO itself plus a per-vehicle outcome file ([`export`]).
//!
//! Both drive the run's environment with the checkpoint's deterministic policy (the policy
//! mean, as `eval` does) through [`RolloutCollector::run_episodes_observed`]; what they add
//! happens in an [`crate::learn::collector::EpisodeObserver`]: per-step
//! commands queued on the env travel in the step's own TraCI message (no second round trip),
//! per-episode SUMO options go in before each reset.

pub mod colors;
pub mod export;
pub mod live;
pub mod outcomes;

use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::env::factory::{sumo_config, FactoryError};
use crate::env::sumo::{SumoEnv, SumoEnvConfig};
use crate::env::EnvError;
use crate::learn::checkpoint;
use crate::learn::collector::{EpisodeObserver, RolloutCollector};
use crate::learn::eval::load_policy;
use crate::learn::metrics::EpisodeMetrics;
use crate::learn::run::{RunConfig, RunDir, RunError};
use crate::learn::{ActMode, AlgorithmName, LearnError, Learner};

pub use outcomes::{OutcomeLog, VehicleOutcome};

/// Errors of replay and export.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Learn(#[from] LearnError),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Factory(#[from] FactoryError),
    /// A file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// An output file cannot be written (checked before the work starts).
    #[error("cannot write {path}: {reason}; nothing was exported")]
    Destination { path: PathBuf, reason: String },
    /// An FCD file SUMO wrote is not what the merge expects.
    #[error("{path}, line {line}: {reason}")]
    Trace {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    /// An option value that cannot work.
    #[error("{0}")]
    Invalid(String),
}

impl ReplayError {
    pub(crate) fn io(path: &Path, error: std::io::Error) -> Self {
        ReplayError::Io {
            path: path.to_path_buf(),
            error,
        }
    }
}

/// What to roll out: a run, one of its checkpoints, the episodes.
#[derive(Debug, Clone)]
pub struct RolloutSpec {
    /// The run folder.
    pub run: PathBuf,
    /// A checkpoint file; `None` = `RUN/checkpoints/last.ckpt`.
    pub checkpoint: Option<PathBuf>,
    /// Episode n is reset with `seed + n`.
    pub seed: u64,
    /// Agent count; `None` = the run's.
    pub agents: Option<usize>,
    pub episodes: usize,
}

/// A run's policy, ready to drive a SUMO env.
pub struct LoadedPolicy {
    pub learner: Box<dyn Learner>,
    pub algorithm: AlgorithmName,
    pub checkpoint: PathBuf,
    /// Neighbourhood radius the policy was trained with.
    pub radius: f32,
    /// The SUMO env config of the run (agents overridden), to be completed by the caller.
    pub env_config: SumoEnvConfig,
    pub run_config: RunConfig,
}

impl std::fmt::Debug for LoadedPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoadedPolicy")
            .field("algorithm", &self.algorithm)
            .field("checkpoint", &self.checkpoint)
            .finish_non_exhaustive()
    }
}

impl RolloutSpec {
    /// Checks the numbers, reads the run's config and resolves the checkpoint.
    pub fn resolve(&self) -> Result<(RunDir, RunConfig, PathBuf, SumoEnvConfig), ReplayError> {
        if self.episodes == 0 {
            return Err(ReplayError::Invalid("--episodes must be >= 1".into()));
        }
        if self.agents == Some(0) {
            return Err(ReplayError::Invalid("--agents must be >= 1".into()));
        }
        let dir = RunDir::open(&self.run)?;
        let run_config = dir.read_config()?;
        let checkpoint = match &self.checkpoint {
            Some(c) if c.is_file() => c.clone(),
            Some(c) => {
                return Err(ReplayError::Invalid(format!(
                    "checkpoint {} does not exist",
                    c.display()
                )))
            }
            None => dir.require_last_checkpoint()?,
        };
        let mut spec = run_config.evaluation_env_spec();
        if self.agents.is_some() {
            spec.agents = self.agents;
        }
        let env_config = sumo_config(&spec)?;
        Ok((dir, run_config, checkpoint, env_config))
    }
}

/// Builds the env from `env_config`, loads the checkpoint's policy for it.
pub fn load(
    checkpoint_path: &Path,
    env_config: SumoEnvConfig,
    run_config: RunConfig,
) -> Result<(SumoEnv, LoadedPolicy), ReplayError> {
    let env = SumoEnv::new(env_config.clone())?;
    let learner = load_policy(checkpoint_path, env.core().observation_size())?;
    let ckpt_config = checkpoint::load(checkpoint_path)?.meta.config()?;
    Ok((
        env,
        LoadedPolicy {
            algorithm: ckpt_config.algorithm,
            radius: ckpt_config.neighbourhood.radius,
            learner,
            checkpoint: checkpoint_path.to_path_buf(),
            env_config,
            run_config,
        },
    ))
}

/// Runs `episodes` episodes (seeds `seed + n`) with the policy mean, calling `observer`.
pub fn roll_out(
    env: &mut SumoEnv,
    policy: &mut LoadedPolicy,
    episodes: usize,
    seed: u64,
    observer: &mut dyn EpisodeObserver<SumoEnv>,
) -> Result<Vec<EpisodeMetrics>, ReplayError> {
    let mut collector = RolloutCollector::new(seed, policy.radius);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    policy.learner.episode_reset();
    let out = collector.run_episodes_observed(
        env,
        policy.learner.as_mut(),
        episodes,
        ActMode::Deterministic,
        &mut rng,
        observer,
    )?;
    policy.learner.episode_reset();
    Ok(out)
}

/// A once-a-second progress line on stderr: steps, steps/s, the current episode.
#[derive(Debug)]
pub(crate) struct Progress {
    start: std::time::Instant,
    last: std::time::Instant,
    pub steps: u64,
    label: &'static str,
}

impl Progress {
    pub fn new(label: &'static str) -> Self {
        let now = std::time::Instant::now();
        Self {
            start: now,
            last: now,
            steps: 0,
            label,
        }
    }

    pub fn step(&mut self, episode: u64, episode_step: u64, alive: usize) {
        self.steps += 1;
        if self.last.elapsed().as_secs_f64() >= 1.0 {
            self.last = std::time::Instant::now();
            eprintln!(
                "{}: episode {episode} step {episode_step}, {alive} agents alive, {} steps, {:.1} steps/s",
                self.label,
                self.steps,
                self.steps_per_second()
            );
        }
    }

    pub fn steps_per_second(&self) -> f64 {
        self.steps as f64 / self.start.elapsed().as_secs_f64().max(1e-9)
    }
}
