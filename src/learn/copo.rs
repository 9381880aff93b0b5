//! CoPO (Peng et al., NeurIPS 2021): each agent mixes its own and its neighbourhood's
//! advantage by a local coordination factor (LCF) phi, and the LCF distribution is learned
//! by a meta-gradient of the global objective.
//!
//! - phi_i ~ N(mu, sigma) drawn once per agent at its first step (start mu 0, sigma 0.1),
//!   clipped to [-1, 1]; theta_i = phi_i x 90 degrees; phi_i is appended to o_i for the actor
//!   and the critics. Deterministic evaluation uses phi = mu.
//! - Rewards: individual r_i; neighbourhood r_N = mean reward over agent i and the agents
//!   within 40 m (i included, so an agent alone has r_N = r_i); global r_G = mean reward of
//!   all agents acting in that step.
//! - Three critics V_I, V_N, V_G on [o_i, phi_i]; GAE for each, the global one with
//!   `copo.global_gamma` (1 in the reference).
//! - Advantage: A = cos(theta) A_I + sin(theta) A_N, standardised ([`mix_advantages`]).
//! - Meta-gradient (after the PPO update, `copo.meta_iterations` Adam steps on (mu,
//!   log sigma) at `copo.meta_learning_rate`): with theta' = theta + lr grad_theta J(theta, phi)
//!   the PPO step, d J_G(theta') / d phi ~= grad_theta' J_G(theta') . d/dphi grad_theta J(theta, phi)
//!   (up to the positive factor lr). grad_theta' J_G is the gradient of the clipped
//!   global-advantage surrogate of the *updated* actor; grad_theta J is the policy gradient of
//!   the *pre-update* actor (a copy kept for this) with the phi-mixed advantage, built with
//!   `create_graph` so its dot product with the first can be differentiated w.r.t. mu and
//!   sigma through the reparameterised phi_i = mu + sigma eps_i. This is CoPO's
//!   one-step chain rule; the other path of phi (as an actor input) is not differentiated,
//!   as in CoPO's code.

use std::collections::HashMap;

use rand_chacha::ChaCha8Rng;
use tch::nn::{self, Module};
use tch::{Device, Kind, Tensor};

use super::buffer::{obs_matrix, to_vec, vector, CommonBatch, Rollout};
use super::config::LearnConfig;
use super::gae::gae_batch;
use super::ippo::mean;
use super::nets::Mlp;
use super::optim::Adam;
use super::policy::{decide, standard_normal, GaussianPolicy};
use super::ppo::{
    actor_terms, clipped_surrogate, correlation, explained_variance, normalise, permutation,
    run_epochs, value_loss, MinibatchLoss,
};
use super::{
    ActMode, ActorContext, AgentState, AlgorithmName, Decision, LearnError, Learner, Model,
    UpdateStats,
};
use crate::env::api::AgentId;

/// A = cos(phi pi/2) A_ind + sin(phi pi/2) A_nei (before standardisation).
pub fn mix_advantages(phi: &Tensor, a_ind: &Tensor, a_nei: &Tensor) -> Tensor {
    let theta = phi * std::f64::consts::FRAC_PI_2;
    theta.cos() * a_ind + theta.sin() * a_nei
}

/// CoPO's networks: actor, three critics, and the LCF distribution (mu, log sigma).
pub struct Copo {
    config: LearnConfig,
    obs_size: usize,
    model: Model,
    actor: GaussianPolicy,
    critic: Mlp,
    critic_nei: Mlp,
    critic_global: Mlp,
    lcf_mu: Tensor,
    lcf_log_sigma: Tensor,
    /// The pre-update actor, for the inner gradient of the meta-gradient.
    before: (nn::VarStore, GaussianPolicy),
    /// phi and its standard-normal draw eps, per live agent.
    lcf: HashMap<AgentId, (f32, f32)>,
}

impl Copo {
    pub fn new(config: &LearnConfig, obs_size: usize) -> Result<Self, LearnError> {
        let vs = nn::VarStore::new(Device::Cpu);
        let root = vs.root();
        let d = obs_size as i64 + 1;
        let hidden = &config.network.hidden;
        let actor = GaussianPolicy::new(&(&root / "actor"), d, hidden, config.network.init_log_std);
        let critic = Mlp::new(&(&root / "critic"), d, hidden, 1, 1.0);
        let critic_nei = Mlp::new(&(&root / "critic_nei"), d, hidden, 1, 1.0);
        let critic_global = Mlp::new(&(&root / "critic_global"), d, hidden, 1, 1.0);
        let lcf = &root / "lcf";
        let lcf_mu = lcf.var("mu", &[1], nn::Init::Const(config.copo.lcf_init_mean));
        let lcf_log_sigma = lcf.var(
            "log_sigma",
            &[1],
            nn::Init::Const(config.copo.lcf_init_std.ln()),
        );
        let mut model = Model::new(vs, &config.ppo, &["lcf"]);
        let lcf_params = vec![
            ("mu".to_string(), lcf_mu.shallow_clone()),
            ("log_sigma".to_string(), lcf_log_sigma.shallow_clone()),
        ];
        model.optimisers.push((
            "lcf".into(),
            Adam::new(
                lcf_params,
                config.copo.meta_learning_rate,
                config.ppo.adam_eps,
                0.0,
            ),
        ));
        let before_vs = nn::VarStore::new(Device::Cpu);
        let before_actor = GaussianPolicy::new(
            &(before_vs.root() / "actor"),
            d,
            hidden,
            config.network.init_log_std,
        );
        Ok(Self {
            config: config.clone(),
            obs_size,
            model,
            actor,
            critic,
            critic_nei,
            critic_global,
            lcf_mu,
            lcf_log_sigma,
            before: (before_vs, before_actor),
            lcf: HashMap::new(),
        })
    }

    /// The LCF distribution's (mu, sigma).
    pub fn lcf_distribution(&self) -> (f64, f64) {
        (
            self.lcf_mu.double_value(&[0]),
            self.lcf_log_sigma.exp().double_value(&[0]),
        )
    }

    fn inputs<'a>(&self, rows: impl IntoIterator<Item = (&'a AgentState, f32)>) -> Tensor {
        let rows: Vec<(Vec<f32>, f32)> = rows
            .into_iter()
            .map(|(s, phi)| (s.obs.clone(), phi))
            .collect();
        let phis: Vec<[f32; 1]> = rows.iter().map(|r| [r.1]).collect();
        obs_matrix(
            rows.iter()
                .zip(&phis)
                .map(|(r, p)| (r.0.as_slice(), p.as_slice())),
            self.obs_size + 1,
        )
    }

    fn values(critic: &Mlp, x: &Tensor) -> Vec<f32> {
        if x.size()[0] == 0 {
            return Vec::new();
        }
        to_vec(&tch::no_grad(|| critic.forward(x)))
    }
}

impl Learner for Copo {
    fn name(&self) -> AlgorithmName {
        AlgorithmName::Copo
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
        let (mu, sigma) = self.lcf_distribution();
        for (id, _) in agents {
            if !self.lcf.contains_key(*id) {
                let eps = if mode == ActMode::Sample {
                    standard_normal(rng)
                } else {
                    0.0
                };
                let phi = (mu + sigma * eps as f64).clamp(-1.0, 1.0) as f32;
                self.lcf.insert((*id).clone(), (phi, eps));
            }
        }
        let lcf: Vec<(f32, f32)> = agents.iter().map(|(id, _)| self.lcf[*id]).collect();
        let x = self.inputs(agents.iter().zip(&lcf).map(|((_, s), l)| (*s, l.0)));
        Ok(decide(&self.actor, &x, mode, rng)
            .into_iter()
            .zip(lcf)
            .map(|(d, (phi, eps))| Decision {
                // The actor sees phi; eps is kept for the reparameterised meta-gradient.
                context: ActorContext {
                    extra: vec![phi, eps],
                    source: None,
                },
                ..d
            })
            .collect())
    }

    fn agent_finished(&mut self, id: &AgentId) {
        self.lcf.remove(id);
    }

    fn episode_reset(&mut self) {
        self.lcf.clear();
    }

    fn update(
        &mut self,
        rollout: &Rollout,
        rng: &mut ChaCha8Rng,
    ) -> Result<UpdateStats, LearnError> {
        let cfg = self.config.ppo.clone();
        let (gamma, lambda) = (cfg.gamma as f32, cfg.gae_lambda as f32);
        let batch = CommonBatch::new(rollout);
        let n = batch.len;
        let steps: Vec<_> = rollout.steps().collect();
        let phi: Vec<f32> = steps
            .iter()
            .map(|s| s.context.extra.first().copied().unwrap_or(0.0))
            .collect();
        let eps: Vec<f32> = steps
            .iter()
            .map(|s| s.context.extra.get(1).copied().unwrap_or(0.0))
            .collect();
        let x = self.inputs(steps.iter().zip(&phi).map(|(s, p)| (&s.state, *p)));
        // A trajectory's bootstrap state keeps the agent's phi.
        let boot_x = self.inputs(rollout.bootstraps().into_iter().map(|(k, s)| {
            let last = rollout.trajectories[k]
                .steps
                .last()
                .expect("trajectories are non-empty");
            (s, last.context.extra.first().copied().unwrap_or(0.0))
        }));

        // Advantages: individual, neighbourhood, global (gamma_G).
        let r_nei: Vec<f32> = steps
            .iter()
            .map(|s| {
                (s.reward + s.neighbour_rewards.iter().sum::<f32>())
                    / (1 + s.neighbour_rewards.len()) as f32
            })
            .collect();
        let r_glob: Vec<f32> = steps.iter().map(|s| s.global_reward).collect();
        let gae_of = |critic: &Mlp, rewards: &[f32], g: f32| {
            let v = Self::values(critic, &x);
            let next = rollout.bootstrap_values(&Self::values(critic, &boot_x));
            let (a, r) = gae_batch(&batch.spans, rewards, &v, &next, g, lambda);
            (vector(&a), vector(&r), vector(&v))
        };
        let (a_ind, ret_ind, v_ind) = gae_of(&self.critic, &batch.rewards, gamma);
        let (a_nei, ret_nei, v_nei) = gae_of(&self.critic_nei, &r_nei, gamma);
        let (a_glob, ret_glob, v_glob) = gae_of(
            &self.critic_global,
            &r_glob,
            self.config.copo.global_gamma as f32,
        );
        let phi_t = vector(&phi);
        let adv = normalise(&mix_advantages(&phi_t, &a_ind, &a_nei));

        // Keep the pre-update actor for the meta-gradient.
        self.before.0.copy(&self.model.vs)?;

        // Update: eq. (1) with the LCF-mixed advantage, three critics.
        let (actor, critics) = (
            &self.actor,
            [&self.critic, &self.critic_nei, &self.critic_global],
        );
        let targets = [(&ret_ind, &v_ind), (&ret_nei, &v_nei), (&ret_glob, &v_glob)];
        let mut stats = run_epochs(&cfg, n, rng, self.model.ppo_parts(), |idx| {
            let sel = |t: &Tensor| t.index_select(0, idx);
            let xi = sel(&x);
            let (surrogate, entropy) =
                actor_terms(&cfg, actor, &xi, &batch.behaviour(idx), &sel(&adv));
            let mut vl = Tensor::from(0f32);
            for (critic, (ret, old)) in critics.iter().zip(&targets) {
                let v = critic.forward(&xi).squeeze_dim(-1);
                vl += value_loss(&v, &sel(old), &sel(ret), cfg.value_clip);
            }
            Ok(MinibatchLoss::compose(
                &cfg,
                surrogate,
                vl,
                entropy,
                Tensor::from(0f32),
                0.0,
            ))
        })?;

        // Meta-gradient of the global objective w.r.t. (mu, sigma).
        let mut meta_total = 0.0;
        let eps_t = vector(&eps);
        let a_glob_n = normalise(&a_glob);
        // Both actors' variables in the same (name) order, so gradients pair up.
        let actor_vars = |vs: &nn::VarStore| {
            let mut v: Vec<(String, Tensor)> = vs
                .variables()
                .into_iter()
                .filter(|(k, _)| k.starts_with("actor."))
                .collect();
            v.sort_by(|a, b| a.0.cmp(&b.0));
            v.into_iter().map(|(_, t)| t).collect::<Vec<_>>()
        };
        let new_params = actor_vars(&self.model.vs);
        let old_params = actor_vars(&self.before.0);
        for _ in 0..self.config.copo.meta_iterations {
            let idx = Tensor::of_slice(&permutation(n, rng)[..cfg.minibatch.min(n)]);
            let sel = |t: &Tensor| t.index_select(0, &idx);
            let (xi, ai, lpi) = (sel(&x), sel(&batch.actions), sel(&batch.old_log_prob));
            // grad_theta' J_G(theta'): the updated actor's global surrogate.
            let new_lp = self.actor.log_prob(&self.actor.mean(&xi), &ai);
            let j_glob = -clipped_surrogate(&new_lp, &lpi, &sel(&a_glob_n), cfg.clip).loss;
            let g_new = Tensor::f_run_backward(&[j_glob], &new_params, false, false)?;
            // grad_theta J(theta, phi(mu, sigma)) of the pre-update actor, differentiable in phi.
            let phi_r = (&self.lcf_mu + self.lcf_log_sigma.exp() * sel(&eps_t)).clamp(-1.0, 1.0);
            let mixed = mix_advantages(&phi_r, &sel(&a_ind), &sel(&a_nei));
            let (m, s) = tch::no_grad(|| (mixed.mean(Kind::Float), mixed.std(true) + 1e-8));
            let old = &self.before.1;
            let ratio = (old.log_prob(&old.mean(&xi), &ai) - &lpi).exp();
            let j_old = (ratio * ((mixed - m) / s)).mean(Kind::Float);
            let g_old = Tensor::f_run_backward(&[j_old], &old_params, true, true)?;
            let meta = g_new
                .iter()
                .zip(&g_old)
                .map(|(a, b)| (a.detach() * b).sum(Kind::Float))
                .fold(Tensor::from(0f32), |acc, t| acc + t);
            meta_total += meta.double_value(&[]);
            let lcf_opt = self.model.optimiser("lcf");
            lcf_opt.zero_grad();
            (-meta).backward();
            lcf_opt.step()?;
        }
        for mut p in old_params {
            p.zero_grad();
        }

        // Log.
        let (mu, sigma) = self.lcf_distribution();
        tracing::debug!(mu, sigma, "CoPO LCF distribution");
        stats.aux_loss = -meta_total / self.config.copo.meta_iterations.max(1) as f64;
        stats.advantage_mean = mean(&to_vec(&adv));
        stats.explained_variance = explained_variance(&to_vec(&v_ind), &to_vec(&ret_ind));
        stats.team = super::TeamStats {
            team_explained_variance: (n > 0)
                .then(|| explained_variance(&to_vec(&v_nei), &to_vec(&ret_nei))),
            team_advantage_corr: correlation(&to_vec(&a_nei), &to_vec(&a_ind)),
            ..Default::default()
        };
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

    #[test]
    fn lcf_mixing_selects_individual_and_neighbourhood_advantages() {
        let a_ind = Tensor::of_slice(&[1.0f32, -2.0, 3.0]);
        let a_nei = Tensor::of_slice(&[-5.0f32, 4.0, 0.5]);
        let at = |phi: f32| {
            to_vec(&mix_advantages(
                &Tensor::of_slice(&[phi; 3]),
                &a_ind,
                &a_nei,
            ))
        };
        let close = |a: Vec<f32>, b: &[f32]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5);
        assert!(close(at(0.0), &[1.0, -2.0, 3.0]), "theta 0 -> A_ind");
        assert!(close(at(1.0), &[-5.0, 4.0, 0.5]), "theta 90 deg -> A_nei");
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!(
            close(at(0.5), &[-4.0 * h, 2.0 * h, 3.5 * h]),
            "theta 45 deg"
        );
        assert!(
            close(at(-1.0), &[5.0, -4.0, -0.5]),
            "theta -90 deg -> -A_nei"
        );
    }

    /// A rollout of 20 agents x 30 steps where each agent's neighbourhood reward is the
    /// opposite of its own (its one neighbour gets -3 r_i, so r_N = -r_i), and the global
    /// reward follows either the neighbourhood or the individual one.
    fn opposed_rollout(copo: &mut Copo, global_follows_neighbourhood: bool) -> Rollout {
        use crate::learn::buffer::{NeighbourState, StepRecord};
        use rand::{Rng, SeedableRng};
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let ids: Vec<AgentId> = (0..20).map(|i| AgentId(format!("a{i}"))).collect();
        let mut steps: Vec<Vec<StepRecord>> = vec![Vec::new(); ids.len()];
        let mut last = Vec::new();
        for _ in 0..30 {
            let states: Vec<AgentState> = ids
                .iter()
                .enumerate()
                .map(|(i, _)| AgentState {
                    obs: (0..4).map(|_| rng.gen_range(0.0..1.0)).collect(),
                    neighbours: vec![NeighbourState {
                        id: ids[(i + 1) % ids.len()].clone(),
                        obs: vec![0.5; 4],
                        relative_position: [5.0, 0.0],
                        distance: 5.0,
                        last_action: [0.0, 0.0],
                    }],
                })
                .collect();
            let views: Vec<(&AgentId, &AgentState)> = ids.iter().zip(&states).collect();
            let decisions = copo.act(&views, ActMode::Sample, &mut rng).unwrap();
            for ((k, s), d) in states.iter().enumerate().zip(decisions) {
                let r: f32 = rng.gen_range(-5.0..5.0);
                let r_nei = -r; // (r + (-3 r)) / 2
                steps[k].push(StepRecord {
                    state: s.clone(),
                    context: d.context,
                    raw_action: d.raw_action,
                    log_prob: d.log_prob,
                    dist: d.dist,
                    reward: r,
                    neighbour_actions: vec![[0.0, 0.0]],
                    neighbour_rewards: vec![-3.0 * r],
                    global_reward: if global_follows_neighbourhood {
                        r_nei
                    } else {
                        r
                    },
                });
            }
            last = states;
        }
        let trajectories = ids
            .into_iter()
            .zip(steps)
            .zip(last)
            .map(|((a, t), s)| (a, t, s));
        Rollout::of_ongoing(trajectories, 30)
    }

    /// The meta-gradient moves the LCF mean towards the advantage that agrees with the
    /// global objective: up (towards the neighbourhood, theta -> 90 degrees) when the global
    /// reward is the neighbourhood's, down (towards -A_N = A_I) when it is the individual one.
    #[test]
    fn the_meta_gradient_moves_the_lcf_towards_the_global_objective() {
        use rand::SeedableRng;
        let mut mus = Vec::new();
        for global_follows_neighbourhood in [true, false] {
            let mut c = LearnConfig {
                algorithm: AlgorithmName::Copo,
                ..Default::default()
            };
            c.network.hidden = vec![16];
            c.ppo.minibatch = 200;
            c.copo.meta_learning_rate = 1e-2;
            tch::manual_seed(3);
            let mut copo = Copo::new(&c.resolve().unwrap(), 4).unwrap();
            assert_eq!(copo.lcf_distribution().0, 0.0);
            let rollout = opposed_rollout(&mut copo, global_follows_neighbourhood);
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            copo.update(&rollout, &mut rng).unwrap();
            mus.push(copo.lcf_distribution().0);
        }
        assert!(
            mus[0] > 0.0,
            "global = neighbourhood reward: mu {:.4} should rise",
            mus[0]
        );
        assert!(
            mus[1] < 0.0,
            "global = own reward: mu {:.4} should fall",
            mus[1]
        );
    }
}
