//! IPPO: independent PPO with one policy shared by all agents; each agent learns from its
//! own reward with a critic on its own observation (de Witt et al. 2020).
//!
//! Reads top to bottom: networks -> acting -> advantage -> update -> log.

use rand_chacha::ChaCha8Rng;
use tch::nn::{self, Module};
use tch::{Device, Tensor};

use super::buffer::{obs_matrix, to_vec, vector, CommonBatch, Rollout};
use super::config::LearnConfig;
use super::gae::gae_batch;
use super::nets::Mlp;
use super::policy::{decide, GaussianPolicy};
use super::ppo::{actor_terms, explained_variance, run_epochs, value_loss, MinibatchLoss};
use super::{
    ActMode, AgentState, AlgorithmName, Decision, LearnError, Learner, Model, UpdateStats,
};
use crate::env::api::AgentId;

/// IPPO's networks: `actor` pi(a | o_i) and `critic` V(o_i).
pub struct Ippo {
    config: LearnConfig,
    obs_size: usize,
    model: Model,
    actor: GaussianPolicy,
    critic: Mlp,
}

impl Ippo {
    pub fn new(config: &LearnConfig, obs_size: usize) -> Result<Self, LearnError> {
        let vs = nn::VarStore::new(Device::Cpu);
        let root = vs.root();
        let d = obs_size as i64;
        let hidden = &config.network.hidden;
        let actor = GaussianPolicy::new(&(&root / "actor"), d, hidden, config.network.init_log_std);
        let critic = Mlp::new(&(&root / "critic"), d, hidden, 1, 1.0);
        Ok(Self {
            model: Model::new(vs, &config.ppo, &[]),
            config: config.clone(),
            obs_size,
            actor,
            critic,
        })
    }

    fn obs(&self, states: &[&AgentState]) -> Tensor {
        obs_matrix(
            states.iter().map(|s| (s.obs.as_slice(), &[][..])),
            self.obs_size,
        )
    }

    fn values(&self, states: &[&AgentState]) -> Vec<f32> {
        if states.is_empty() {
            return Vec::new();
        }
        to_vec(&tch::no_grad(|| self.critic.forward(&self.obs(states))))
    }
}

impl Learner for Ippo {
    fn name(&self) -> AlgorithmName {
        AlgorithmName::Ippo
    }

    fn act(
        &mut self,
        agents: &[(&AgentId, &AgentState)],
        mode: ActMode,
        rng: &mut ChaCha8Rng,
    ) -> Result<Vec<Decision>, LearnError> {
        if agents.is_empty() {
            return Ok(Vec::new());
        }
        let states: Vec<&AgentState> = agents.iter().map(|(_, s)| *s).collect();
        Ok(decide(&self.actor, &self.obs(&states), mode, rng))
    }

    fn agent_finished(&mut self, _id: &AgentId) {}

    fn episode_reset(&mut self) {}

    fn update(
        &mut self,
        rollout: &Rollout,
        rng: &mut ChaCha8Rng,
    ) -> Result<UpdateStats, LearnError> {
        let cfg = self.config.ppo.clone();
        let batch = CommonBatch::new(rollout);
        let states: Vec<&AgentState> = rollout.steps().map(|s| &s.state).collect();
        let obs = self.obs(&states);

        // Advantage: A^s from the own reward and V(o_i) (eq. 7), bootstrapped per trajectory.
        let values = self.values(&states);
        let boot: Vec<&AgentState> = rollout.bootstraps().into_iter().map(|(_, s)| s).collect();
        let next_values = rollout.bootstrap_values(&self.values(&boot));
        let (adv, ret) = gae_batch(
            &batch.spans,
            &batch.rewards,
            &values,
            &next_values,
            cfg.gamma as f32,
            cfg.gae_lambda as f32,
        );
        let (adv_t, ret_t, old_v) = (vector(&adv), vector(&ret), vector(&values));

        // Update: eq. (1) + KL penalty + value loss, minibatch epochs.
        let (actor, critic) = (&self.actor, &self.critic);
        let mut stats = run_epochs(&cfg, batch.len, rng, self.model.ppo_parts(), |idx| {
            let o = obs.index_select(0, idx);
            let (surrogate, entropy) = actor_terms(
                &cfg,
                actor,
                &o,
                &batch.behaviour(idx),
                &adv_t.index_select(0, idx),
            );
            let v = critic.forward(&o).squeeze_dim(-1);
            let vl = value_loss(
                &v,
                &old_v.index_select(0, idx),
                &ret_t.index_select(0, idx),
                cfg.value_clip,
            );
            Ok(MinibatchLoss::compose(
                &cfg,
                surrogate,
                vl,
                entropy,
                Tensor::from(0f32),
                0.0,
            ))
        })?;

        // Log.
        stats.advantage_mean = mean(&adv);
        stats.explained_variance = explained_variance(&values, &ret);
        Ok(stats)
    }

    fn model(&self) -> &Model {
        &self.model
    }

    fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }
}

/// Mean of a slice (0 if empty).
pub(crate) fn mean(v: &[f32]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64
    }
}
