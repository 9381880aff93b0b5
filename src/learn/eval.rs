//! Evaluation: a checkpoint's policy, deterministic (its mean) or acting as in training
//! (`eval --stochastic`), or a scripted baseline (random, idle, cruise, yield), over several
//! episodes, summarised as an [`EvalReport`] (mean and standard deviation
//! of success, safety and efficiency; outcome counts).

use std::path::Path;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::checkpoint;
use super::collector::EpisodeObserver;
use super::metrics::EpisodeMetrics;
use super::policy::ActionDist;
use super::trainer::evaluate;
use super::{
    build_learner, ActMode, ActorContext, AgentState, AlgorithmName, Decision, LearnConfig,
    LearnError, Learner, Model, Rollout, UpdateStats,
};
use crate::env::api::{AgentId, DriverGauge, ParallelEnv};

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
    /// `deterministic` (the policy mean of a checkpoint), `stochastic` (a checkpoint acting
    /// as in training: `eval --stochastic`) or the baseline's name (`random`, `idle`,
    /// `cruise:V`, `yield:V`).
    pub policy: String,
    /// The algorithm of the checkpoint (the baseline's name for a baseline).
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

    /// A human table of several reports (one row per report). The counts are totals over
    /// the episodes; `unfinished` are the truncated agents (cut at their own step limit, at the
    /// episode's cap, or by a lost simulator), many of them the sign of a gridlock, which no
    /// other column shows. A stochastic evaluation's row says `(sampled)` after the algorithm.
    pub fn table(reports: &[EvalReport]) -> String {
        let mut out = format!(
            "{:<14} {:>6} {:>8} {:>17} {:>17} {:>17} {:>7} {:>7} {:>7} {:>5} {:>10}\n",
            "policy",
            "agents",
            "episodes",
            "success",
            "safety",
            "efficiency",
            "spawned",
            "crashes",
            "offroad",
            "toll",
            "unfinished"
        );
        let pm = |s: Stat, p: usize| format!("{:.p$} ± {:.p$}", s.mean, s.std);
        for r in reports {
            out.push_str(&format!(
                "{:<14} {:>6} {:>8} {:>17} {:>17} {:>17} {:>7} {:>7} {:>7} {:>5} {:>10}\n",
                if r.policy == policy_name(ActMode::Sample) {
                    format!("{} (sampled)", r.algorithm)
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
                r.out_of_road,
                r.toll_violations,
                r.truncated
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

/// The report's `policy` for a checkpoint evaluated in `mode`.
pub fn policy_name(mode: ActMode) -> &'static str {
    match mode {
        ActMode::Deterministic => "deterministic",
        ActMode::Sample => "stochastic",
    }
}

/// Evaluates a checkpoint's policy on `env`: its mean ([`ActMode::Deterministic`]), or
/// acting as in training ([`ActMode::Sample`]: sampled actions, and each learner's own
/// training-time draws, e.g. TraCo's order dropout and CoPO's sampled LCFs), the kind of
/// policy MetaDrive's training success rates measure.
pub fn evaluate_checkpoint<E: ParallelEnv>(
    env: &mut E,
    path: &Path,
    agents: Option<usize>,
    episodes: usize,
    seed: u64,
    mode: ActMode,
    observer: &mut dyn EpisodeObserver<E>,
) -> Result<EvalReport, LearnError> {
    let ckpt_config = checkpoint::load(path)?.meta.config()?;
    let mut learner = load_policy(path, env.observation_size())?;
    let radius = ckpt_config.neighbourhood.radius;
    let metrics = evaluate(
        env,
        learner.as_mut(),
        episodes,
        seed,
        radius,
        mode,
        observer,
    )?;
    Ok(EvalReport::of(
        policy_name(mode),
        ckpt_config.algorithm.as_str(),
        agents,
        seed,
        metrics,
    ))
}

/// A scripted reference a trained policy must beat (`eval --baseline NAME`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Baseline {
    /// Actions uniform in [-1, 1]^2.
    Random,
    /// Stand still: full brake, no lateral action.
    Idle,
    /// Hold this speed (m/s) with no lateral action: a cruise control that follows its lane.
    Cruise(f64),
    /// `cruise:V` that stops for anything its lidar sees in its path
    /// ([`DriverGauge::yield_action`]): a rule on the learned policies' own observation.
    Yield(f64),
}

impl Baseline {
    /// The names `--baseline` takes.
    pub const NAMES: &'static str = "random, idle, cruise:V, yield:V (V in m/s, e.g. cruise:4)";

    /// Whether the policy needs to read its speed (and lidar) from the observation.
    pub fn needs_gauge(self) -> bool {
        matches!(self, Baseline::Cruise(_) | Baseline::Yield(_))
    }
}

impl std::fmt::Display for Baseline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Baseline::Random => f.write_str("random"),
            Baseline::Idle => f.write_str("idle"),
            Baseline::Cruise(v) => write!(f, "cruise:{v}"),
            Baseline::Yield(v) => write!(f, "yield:{v}"),
        }
    }
}

impl std::str::FromStr for Baseline {
    type Err = LearnError;
    fn from_str(s: &str) -> Result<Self, LearnError> {
        let bad = || {
            LearnError::Config(format!(
                "unknown baseline {s:?}; expected one of {}",
                Baseline::NAMES
            ))
        };
        match s {
            "random" => Ok(Baseline::Random),
            "idle" => Ok(Baseline::Idle),
            _ => {
                let (make, speed): (fn(f64) -> Baseline, &str) =
                    if let Some(v) = s.strip_prefix("cruise:") {
                        (Baseline::Cruise, v)
                    } else if let Some(v) = s.strip_prefix("yield:") {
                        (Baseline::Yield, v)
                    } else {
                        return Err(bad());
                    };
                let v: f64 = speed.parse().map_err(|_| bad())?;
                if v.is_finite() && v >= 0.0 {
                    Ok(make(v))
                } else {
                    Err(LearnError::Config(format!(
                        "baseline {s:?}: the speed must be a number >= 0 (m/s)"
                    )))
                }
            }
        }
    }
}

/// Evaluates a scripted baseline on `env`; `gauge` reads the speed for `cruise`.
pub fn evaluate_baseline<E: ParallelEnv>(
    env: &mut E,
    baseline: Baseline,
    gauge: Option<DriverGauge>,
    agents: Option<usize>,
    episodes: usize,
    seed: u64,
    observer: &mut dyn EpisodeObserver<E>,
) -> Result<EvalReport, LearnError> {
    let mut learner = ScriptedPolicy::new(baseline, gauge)?;
    let radius = LearnConfig::default().neighbourhood.radius;
    // A baseline's actions are its script's; `random` draws them itself.
    let metrics = evaluate(
        env,
        &mut learner,
        episodes,
        seed,
        radius,
        ActMode::Deterministic,
        observer,
    )?;
    let name = baseline.to_string();
    Ok(EvalReport::of(&name, &name, agents, seed, metrics))
}

/// A scripted baseline as a learner that does not learn.
pub struct ScriptedPolicy {
    baseline: Baseline,
    gauge: Option<DriverGauge>,
    model: Model,
}

impl ScriptedPolicy {
    /// The policy of `baseline`; `cruise` needs a `gauge`.
    pub fn new(baseline: Baseline, gauge: Option<DriverGauge>) -> Result<Self, LearnError> {
        if baseline.needs_gauge() && gauge.is_none() {
            return Err(LearnError::Config(format!(
                "the {baseline} baseline reads the speed from the observation, which this \
                 environment does not provide (use a SUMO network)"
            )));
        }
        let vs = tch::nn::VarStore::new(tch::Device::Cpu);
        Ok(Self {
            baseline,
            gauge,
            model: Model::new(vs, &LearnConfig::default().ppo, &[]),
        })
    }
}

impl Learner for ScriptedPolicy {
    fn name(&self) -> AlgorithmName {
        // Not one of the five; reported under the baseline's name by the evaluation.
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
            .map(|(_, state)| {
                let (raw_action, log_prob) = match (self.baseline, self.gauge) {
                    (Baseline::Random, _) => (
                        [rng.gen_range(-1.0..=1.0), rng.gen_range(-1.0..=1.0)],
                        // Density of the uniform on [-1, 1]^2: 1/4.
                        -(4.0f32).ln(),
                    ),
                    (Baseline::Idle, _) => ([-1.0, 0.0], 0.0),
                    (Baseline::Cruise(v), Some(g)) => ([g.action_towards(&state.obs, v), 0.0], 0.0),
                    (Baseline::Yield(v), Some(g)) => ([g.yield_action(&state.obs, v), 0.0], 0.0),
                    (Baseline::Cruise(_) | Baseline::Yield(_), None) => ([0.0, 0.0], 0.0),
                };
                Decision {
                    raw_action,
                    log_prob,
                    dist: ActionDist::default(),
                    context: ActorContext::default(),
                }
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
        Err(LearnError::Config(format!(
            "the {} baseline is scripted and does not learn",
            self.baseline
        )))
    }

    fn model(&self) -> &Model {
        &self.model
    }

    fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_shows_every_outcome_count_under_its_header() {
        let episode =
            |seed, successes, crashes, out_of_road, toll_violations, truncated| EpisodeMetrics {
                seed,
                length: 1000,
                spawned: successes + crashes + out_of_road + toll_violations + truncated,
                successes,
                crashes,
                out_of_road,
                toll_violations,
                truncated,
                total_reward: 0.0,
            };
        let report = EvalReport::of(
            "deterministic",
            "ippo",
            Some(30),
            7,
            vec![episode(7, 10, 3, 1, 0, 9), episode(8, 12, 2, 0, 2, 4)],
        );
        assert_eq!(report.truncated, 13);
        let table = EvalReport::table(&[report]);
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines.len(), 2);
        let header: Vec<&str> = lines[0].split_whitespace().collect();
        assert_eq!(
            &header[header.len() - 5..],
            ["spawned", "crashes", "offroad", "toll", "unfinished"]
        );
        let row: Vec<&str> = lines[1].split_whitespace().collect();
        assert_eq!(&row[row.len() - 5..], ["43", "5", "1", "2", "13"]);
        assert_eq!(row[0], "ippo");
        // A stochastic evaluation says so in its row; a deterministic one does not.
        let sampled = EvalReport::of(policy_name(ActMode::Sample), "ippo", Some(30), 7, vec![]);
        let table = EvalReport::table(&[sampled]);
        let row: Vec<&str> = table.lines().nth(1).unwrap().split_whitespace().collect();
        assert_eq!(row[..2], ["ippo", "(sampled)"]);
        assert!(!lines[1].contains("(sampled)"));
    }
}
