//! Helpers shared by the learning tests (`mod learning;`): a constant-action policy and the
//! best constant action on the synthetic track (the bar a trained policy must clear: the
//! track needs the observation), and snapshots of a learner's parameter groups.

#![allow(dead_code)]

use std::collections::BTreeMap;

use rand_chacha::ChaCha8Rng;
use tch::Tensor;
use traco_sumo::env::api::{Action, AgentId};
use traco_sumo::env::synthetic::{SyntheticConfig, SyntheticTrack};
use traco_sumo::learn::collector::NoObserver;
use traco_sumo::learn::metrics::MetricsSummary;
use traco_sumo::learn::policy::ActionDist;
use traco_sumo::learn::trainer::evaluate;
use traco_sumo::learn::Model;
use traco_sumo::learn::{
    ActMode, ActorContext, AgentState, AlgorithmName, Decision, LearnConfig, LearnError, Learner,
    Rollout, UpdateStats,
};

/// Every agent takes the same action, whatever it observes.
pub struct ConstantPolicy {
    action: Action,
    model: Model,
}

impl ConstantPolicy {
    pub fn new(action: Action) -> Self {
        let vs = tch::nn::VarStore::new(tch::Device::Cpu);
        Self {
            action,
            model: Model::new(vs, &LearnConfig::default().ppo, &[]),
        }
    }
}

impl Learner for ConstantPolicy {
    fn name(&self) -> AlgorithmName {
        AlgorithmName::Ippo
    }

    fn act(
        &mut self,
        agents: &[(&AgentId, &AgentState)],
        _mode: ActMode,
        _rng: &mut ChaCha8Rng,
    ) -> Result<Vec<Decision>, LearnError> {
        Ok(agents
            .iter()
            .map(|_| Decision {
                raw_action: self.action,
                log_prob: 0.0,
                dist: ActionDist::default(),
                context: ActorContext::default(),
            })
            .collect())
    }

    fn agent_finished(&mut self, _id: &AgentId) {}

    fn episode_reset(&mut self) {}

    fn update(&mut self, _: &Rollout, _: &mut ChaCha8Rng) -> Result<UpdateStats, LearnError> {
        unreachable!("a constant policy is only evaluated")
    }

    fn model(&self) -> &Model {
        &self.model
    }

    fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }
}

/// The constant action with the highest success rate on the synthetic track (a grid of
/// 3 x 21 actions), evaluated exactly as `Trainer::evaluate(episodes, seed)` evaluates a
/// policy: the same episode seeds and metrics.
pub fn best_constant_action(
    config: &SyntheticConfig,
    episodes: usize,
    seed: u64,
) -> (Action, MetricsSummary) {
    let radius = LearnConfig::default().neighbourhood.radius;
    let mut best: Option<(Action, MetricsSummary)> = None;
    for a0 in [0.0f32, 0.5, 1.0] {
        for k in -10..=10 {
            let action = [a0, k as f32 / 10.0];
            let mut env = SyntheticTrack::new(config.clone());
            let mut policy = ConstantPolicy::new(action);
            let m = evaluate(
                &mut env,
                &mut policy,
                episodes,
                seed,
                radius,
                ActMode::Deterministic,
                &mut NoObserver,
            )
            .unwrap();
            let summary = MetricsSummary::of(&m);
            if best
                .as_ref()
                .is_none_or(|(_, b)| summary.success_rate > b.success_rate)
            {
                best = Some((action, summary));
            }
        }
    }
    best.unwrap()
}

/// A copy of the learner's trainable variables, by name.
pub fn snapshot(learner: &dyn Learner) -> BTreeMap<String, Tensor> {
    learner
        .model()
        .vs
        .variables()
        .into_iter()
        .filter(|(_, t)| t.requires_grad())
        .map(|(name, t)| (name, t.detach().copy()))
        .collect()
}

/// The parameter group of a variable: its network (the first path component: `actor`,
/// `critic`, `coordinator`, ...), except CoPO's LCF distribution, whose `lcf.mu` and
/// `lcf.log_sigma` are groups of their own.
pub fn group_of(name: &str) -> String {
    if name.starts_with("lcf.") {
        name.to_string()
    } else {
        name.split('.').next().unwrap_or(name).to_string()
    }
}

/// Per parameter group, whether any of its variables differs between the snapshots.
pub fn changed_groups(
    before: &BTreeMap<String, Tensor>,
    after: &BTreeMap<String, Tensor>,
) -> BTreeMap<String, bool> {
    let mut out: BTreeMap<String, bool> = BTreeMap::new();
    for (name, old) in before {
        let new = &after[name];
        let changed = !old.equal(new);
        *out.entry(group_of(name)).or_default() |= changed;
    }
    out
}

/// Network initialisation draws from libtorch's process-global RNG (seeded when a learner
/// is built), so learners built on parallel test threads would race: build them under this.
pub static TORCH_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// What a seeded training run on the synthetic track measured.
#[derive(Debug)]
pub struct Improvement {
    pub before: MetricsSummary,
    pub after: MetricsSummary,
    /// The best constant action on the same evaluation episodes, and its metrics.
    pub constant: (Action, MetricsSummary),
    pub rows: Vec<traco_sumo::learn::metrics::ProgressRow>,
}

/// Trains `config` for `iterations` on the default synthetic track and evaluates the
/// deterministic policy before and after on 10 episodes (seeds 1000..1010), next to the
/// best constant action on the same episodes.
pub fn train_on_the_track(config: LearnConfig, iterations: u64) -> Improvement {
    let track = SyntheticConfig::default();
    let mut trainer = {
        let _guard = TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
        traco_sumo::learn::trainer::Trainer::new(SyntheticTrack::new(track.clone()), config)
            .unwrap()
    };
    let before = MetricsSummary::of(&trainer.evaluate(10, 1000).unwrap());
    let mut rows = Vec::new();
    trainer
        .train(iterations, &mut |r| rows.push(r.clone()))
        .unwrap();
    let after = MetricsSummary::of(&trainer.evaluate(10, 1000).unwrap());
    let constant = best_constant_action(&track, 10, 1000);
    let algo = trainer.learner.name();
    for r in &rows {
        eprintln!("{algo}: {}", r.csv_line());
    }
    eprintln!(
        "{algo}: before {before:?}\n{algo}: after  {after:?}\n{algo}: best constant action {:?}: {:?}",
        constant.0, constant.1
    );
    assert!(rows
        .iter()
        .all(|r| r.approx_kl.is_finite() && r.value_loss.is_finite()));
    Improvement {
        before,
        after,
        constant,
        rows,
    }
}
