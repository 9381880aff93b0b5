//! Evaluation: the deterministic policy of a checkpoint (or a uniform random baseline)
//! over several episodes, summarised as an [`EvalReport`] (mean and standard deviation
//! of success, safety and efficiency; outcome counts).

use std::path::Path;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::checkpoint;
use super::collector::EpisodeObserver;
use super::metrics::EpisodeMetrics;
use super::trainer::evaluate;
use super::{
    build_learner, ActMode, ActorContext, AgentState, AlgorithmName, Decision, LearnConfig,
    LearnError, Learner, Model, Rollout, UpdateStats,
};
use crate::env::api::{AgentId, ParallelEnv};

/// Mean and (population) standard deviation over episodes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Stat {
    pub mean: f64,
    pub std: f64,
}

impl Stat {
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let v: Vec<f64> = values.into_iter().collect();
        if v.is_empty() {
            return Self::default();
        }
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        Self {
            mean,
            std: var.sqrt(),
        }
    }
}

/// The result of one evaluation (one agent count).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalReport {
    /// `deterministic` (the policy mean of a checkpoint) or `random` (uniform actions).
    pub policy: String,
    /// The algorithm of the checkpoint (`random` for the baseline).
    pub algorithm: String,
    /// The number of agents the env was built with (`None`: the scenario's).
    pub agents: Option<usize>,
    pub episodes: usize,
    /// Episode n is reset with `seed + n`.
    pub seed: u64,
    pub success_rate: Stat,
    pub safety: Stat,
    pub efficiency: Stat,
    pub reward_per_agent: Stat,
    /// Totals over all episodes.
    pub spawned: usize,
    pub successes: usize,
    pub crashes: usize,
    pub out_of_road: usize,
    pub toll_violations: usize,
    pub truncated: usize,
    pub per_episode: Vec<EpisodeMetrics>,
}

impl EvalReport {
    pub fn of(
        policy: &str,
        algorithm: &str,
        agents: Option<usize>,
        seed: u64,
        per_episode: Vec<EpisodeMetrics>,
    ) -> Self {
        let sum = |f: fn(&EpisodeMetrics) -> usize| per_episode.iter().map(f).sum();
        Self {
            policy: policy.to_string(),
            algorithm: algorithm.to_string(),
            agents,
            episodes: per_episode.len(),
            seed,
            success_rate: Stat::of(per_episode.iter().map(EpisodeMetrics::success_rate)),
            safety: Stat::of(per_episode.iter().map(EpisodeMetrics::safety)),
            efficiency: Stat::of(per_episode.iter().map(EpisodeMetrics::efficiency)),
            reward_per_agent: Stat::of(per_episode.iter().map(EpisodeMetrics::reward_per_agent)),
            spawned: sum(|m| m.spawned),
            successes: sum(|m| m.successes),
            crashes: sum(|m| m.crashes),
            out_of_road: sum(|m| m.out_of_road),
            toll_violations: sum(|m| m.toll_violations),
            truncated: sum(|m| m.truncated),
            per_episode,
        }
    }

    /// A human table of several reports (one row per report).
    pub fn table(reports: &[EvalReport]) -> String {
        let mut out = format!(
            "{:<14} {:>6} {:>8} {:>17} {:>17} {:>17} {:>7} {:>7} {:>7}\n",
            "policy",
            "agents",
            "episodes",
            "success",
            "safety",
            "efficiency",
            "spawned",
            "crashes",
            "offroad"
        );
        let pm = |s: Stat, p: usize| format!("{:.p$} ± {:.p$}", s.mean, s.std);
        for r in reports {
            out.push_str(&format!(
                "{:<14} {:>6} {:>8} {:>17} {:>17} {:>17} {:>7} {:>7} {:>7}\n",
                if r.policy == "random" {
                    "random".to_string()
                } else {
                    r.algorithm.clone()
                },
                r.agents.map_or("-".to_string(), |a| a.to_string()),
                r.episodes,
                pm(r.success_rate, 3),
                pm(r.safety, 3),
                pm(r.efficiency, 4),
                r.spawned,
                r.crashes,
                r.out_of_road
            ));
        }
        out
    }
}

/// A learner of the right shape that was restored from a checkpoint.
pub fn load_policy(path: &Path, obs_size: usize) -> Result<Box<dyn Learner>, LearnError> {
    let ckpt = checkpoint::load(path)?;
    if ckpt.meta.obs_size != obs_size {
        return Err(LearnError::CheckpointRead {
            path: path.to_path_buf(),
            reason: format!(
                "observation size {} in checkpoint, {obs_size} in environment",
                ckpt.meta.obs_size
            ),
        });
    }
    let config = ckpt.meta.config()?;
    let mut learner = build_learner(&config, obs_size)?;
    checkpoint::restore_into(learner.as_mut(), &ckpt, path)?;
    Ok(learner)
}

/// Evaluates a checkpoint's deterministic policy on `env`.
pub fn evaluate_checkpoint<E: ParallelEnv>(
    env: &mut E,
    path: &Path,
    agents: Option<usize>,
    episodes: usize,
    seed: u64,
    observer: &mut dyn EpisodeObserver<E>,
) -> Result<EvalReport, LearnError> {
    let ckpt_config = checkpoint::load(path)?.meta.config()?;
    let mut learner = load_policy(path, env.observation_size())?;
    let radius = ckpt_config.neighbourhood.radius;
    let metrics = evaluate(env, learner.as_mut(), episodes, seed, radius, observer)?;
    Ok(EvalReport::of(
        "deterministic",
        ckpt_config.algorithm.as_str(),
        agents,
        seed,
        metrics,
    ))
}

/// Evaluates the uniform random policy on `env` (the baseline).
pub fn evaluate_random<E: ParallelEnv>(
    env: &mut E,
    agents: Option<usize>,
    episodes: usize,
    seed: u64,
    observer: &mut dyn EpisodeObserver<E>,
) -> Result<EvalReport, LearnError> {
    let mut learner = UniformPolicy::new();
    let radius = LearnConfig::default().neighbourhood.radius;
    let metrics = evaluate(env, &mut learner, episodes, seed, radius, observer)?;
    Ok(EvalReport::of("random", "random", agents, seed, metrics))
}

/// Actions uniform in [-1, 1]^2, whatever the mode (a baseline; it does not learn).
pub struct UniformPolicy {
    model: Model,
}

impl UniformPolicy {
    pub fn new() -> Self {
        let vs = tch::nn::VarStore::new(tch::Device::Cpu);
        Self {
            model: Model::new(vs, &LearnConfig::default().ppo, &[]),
        }
    }
}

impl Default for UniformPolicy {
    fn default() -> Self {
        Self::new()
    }
}

impl Learner for UniformPolicy {
    fn name(&self) -> AlgorithmName {
        // Not one of the five; reported as "random" by the evaluation.
        AlgorithmName::Ippo
    }

    fn act(
        &mut self,
        agents: &[(&AgentId, &AgentState)],
        _mode: ActMode,
        rng: &mut ChaCha8Rng,
    ) -> Result<Vec<Decision>, LearnError> {
        Ok(agents
            .iter()
            .map(|_| Decision {
                raw_action: [rng.gen_range(-1.0..=1.0), rng.gen_range(-1.0..=1.0)],
                // Density of the uniform on [-1, 1]^2: 1/4.
                log_prob: -(4.0f32).ln(),
                context: ActorContext::default(),
            })
            .collect())
    }

    fn agent_finished(&mut self, _id: &AgentId) {}

    fn episode_reset(&mut self) {}

    fn update(
        &mut self,
        _rollout: &Rollout,
        _rng: &mut ChaCha8Rng,
    ) -> Result<UpdateStats, LearnError> {
        Err(LearnError::Config(
            "the uniform random policy is a baseline and does not learn".into(),
        ))
    }

    fn model(&self) -> &Model {
        &self.model
    }

    fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }
}
