//! Mean-field PPO (MFPO): IPPO whose critic also sees the mean field of the neighbourhood,
//! V(o_i, mean_j o_j, mean_j a_j) over the neighbours within `mfpo.mean_field_radius`
//! (10 m; they are found within the 40 m neighbourhood). Zeros when there is none.
//!
//! The neighbours' actions are those of the same step t for the recorded steps; for a
//! bootstrap state (whose step has not been taken) they are the neighbours' last actions.
//! The actor is IPPO's, pi(a | o_i).
//!
//! Reads top to bottom: networks -> acting -> advantage -> update -> log.

use rand_chacha::ChaCha8Rng;
use tch::nn::{self, Module};
use tch::{Device, Tensor};

use super::buffer::{obs_matrix, to_vec, vector, CommonBatch, Rollout};
use super::config::LearnConfig;
use super::gae::gae_batch;
use super::ippo::mean;
use super::nets::Mlp;
use super::policy::{decide, GaussianPolicy};
use super::ppo::{actor_terms, explained_variance, run_epochs, value_loss, MinibatchLoss};
use super::{
    ActMode, AgentState, AlgorithmName, Decision, LearnError, Learner, Model, UpdateStats,
};
use crate::env::api::AgentId;

/// [o_i, mean o_j, mean a_j] over the neighbours within `radius`; `actions` (aligned with
/// `state.neighbours`) default to the neighbours' last actions.
pub fn mean_field_input(state: &AgentState, actions: Option<&[[f32; 2]]>, radius: f32) -> Vec<f32> {
    let d = state.obs.len();
    let mut out = state.obs.clone();
    out.resize(2 * d + 2, 0.0);
    let mut count = 0usize;
    for (k, n) in state.neighbours.iter().enumerate() {
        if n.distance > radius {
            continue;
        }
        count += 1;
        for (o, v) in out[d..2 * d].iter_mut().zip(&n.obs) {
            *o += v;
        }
        let a = actions
            .and_then(|a| a.get(k))
            .copied()
            .unwrap_or(n.last_action);
        out[2 * d] += a[0];
        out[2 * d + 1] += a[1];
    }
    if count > 0 {
        for v in &mut out[d..] {
            *v /= count as f32;
        }
    }
    out
}

/// MFPO's networks: `actor` pi(a | o_i) and `critic` V(o_i, mean o_j, mean a_j).
pub struct Mfpo {
    config: LearnConfig,
    obs_size: usize,
    model: Model,
    actor: GaussianPolicy,
    critic: Mlp,
}

impl Mfpo {
    pub fn new(config: &LearnConfig, obs_size: usize) -> Result<Self, LearnError> {
        let vs = nn::VarStore::new(Device::Cpu);
        let root = vs.root();
        let d = obs_size as i64;
        let hidden = &config.network.hidden;
        let actor = GaussianPolicy::new(&(&root / "actor"), d, hidden, config.network.init_log_std);
        let critic = Mlp::new(&(&root / "critic"), 2 * d + 2, hidden, 1, 1.0);
        Ok(Self {
            model: Model::new(vs, &config.ppo, &[]),
            config: config.clone(),
            obs_size,
            actor,
            critic,
        })
    }

    fn critic_inputs(&self, rows: &[Vec<f32>]) -> Tensor {
        obs_matrix(
            rows.iter().map(|r| (r.as_slice(), &[][..])),
            2 * self.obs_size + 2,
        )
    }

    fn values(&self, rows: &[Vec<f32>]) -> Vec<f32> {
        if rows.is_empty() {
            return Vec::new();
        }
        to_vec(&tch::no_grad(|| {
            self.critic.forward(&self.critic_inputs(rows))
        }))
    }
}

impl Learner for Mfpo {
    fn name(&self) -> AlgorithmName {
        AlgorithmName::Mfpo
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
        let obs = obs_matrix(
            agents.iter().map(|(_, s)| (s.obs.as_slice(), &[][..])),
            self.obs_size,
        );
        Ok(decide(&self.actor, &obs, mode, rng))
    }

    fn agent_finished(&mut self, _id: &AgentId) {}

    fn episode_reset(&mut self) {}

    fn update(
        &mut self,
        rollout: &Rollout,
        rng: &mut ChaCha8Rng,
    ) -> Result<UpdateStats, LearnError> {
        let cfg = self.config.ppo.clone();
        let radius = self.config.mfpo.mean_field_radius;
        let batch = CommonBatch::new(rollout);
        let obs = obs_matrix(
            rollout.steps().map(|s| (s.state.obs.as_slice(), &[][..])),
            self.obs_size,
        );

        // Advantage: own reward, mean-field critic.
        let rows: Vec<Vec<f32>> = rollout
            .steps()
            .map(|s| mean_field_input(&s.state, Some(&s.neighbour_actions), radius))
            .collect();
        let critic_in = self.critic_inputs(&rows);
        let values = self.values(&rows);
        let boot_rows: Vec<Vec<f32>> = rollout
            .bootstraps()
            .into_iter()
            .map(|(_, s)| mean_field_input(s, None, radius))
            .collect();
        let next_values = rollout.bootstrap_values(&self.values(&boot_rows));
        let (adv, ret) = gae_batch(
            &batch.spans,
            &batch.rewards,
            &values,
            &next_values,
            cfg.gamma as f32,
            cfg.gae_lambda as f32,
        );
        let (adv_t, ret_t, old_v) = (vector(&adv), vector(&ret), vector(&values));

        // Update: eq. (1) + value loss.
        let (actor, critic) = (&self.actor, &self.critic);
        let mut stats = run_epochs(&cfg, batch.len, rng, self.model.ppo_parts(), |idx| {
            let (surrogate, entropy) = actor_terms(
                &cfg,
                actor,
                &obs.index_select(0, idx),
                &batch.behaviour(idx),
                &adv_t.index_select(0, idx),
            );
            let v = critic
                .forward(&critic_in.index_select(0, idx))
                .squeeze_dim(-1);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::buffer::NeighbourState;

    fn nb(id: &str, obs: Vec<f32>, distance: f32, last: [f32; 2]) -> NeighbourState {
        NeighbourState {
            id: AgentId(id.into()),
            obs,
            relative_position: [distance, 0.0],
            distance,
            last_action: last,
        }
    }

    #[test]
    fn mean_field_averages_near_neighbours_only() {
        let s = AgentState {
            obs: vec![1.0, 2.0],
            neighbours: vec![
                nb("a", vec![0.0, 4.0], 3.0, [1.0, 0.0]),
                nb("b", vec![2.0, 0.0], 8.0, [0.0, 1.0]),
                nb("far", vec![9.0, 9.0], 30.0, [1.0, 1.0]),
            ],
        };
        assert_eq!(
            mean_field_input(&s, None, 10.0),
            vec![1.0, 2.0, 1.0, 2.0, 0.5, 0.5]
        );
        let acts = [[-1.0, -1.0], [1.0, 0.0], [0.0, 0.0]];
        assert_eq!(
            mean_field_input(&s, Some(&acts), 10.0),
            vec![1.0, 2.0, 1.0, 2.0, 0.0, -0.5]
        );
        let alone = AgentState {
            obs: vec![1.0, 2.0],
            neighbours: vec![],
        };
        assert_eq!(
            mean_field_input(&alone, None, 10.0),
            vec![1.0, 2.0, 0.0, 0.0, 0.0, 0.0]
        );
    }
}
