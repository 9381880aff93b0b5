//! TraCo: a virtual traffic coordinator issues each agent an order z_i; agents act on
//! (o_i, z_i); a counterfactual advantage credits each agent with its contribution to the
//! team in its domain (paper sections 3.1, 3.2, appendix 8.1).
//!
//! Networks (all under one `VarStore`, named sub-paths):
//! - `coordinator`: z_i = tanh(MLP([o_i, CrossAttention(q = o_i, k/v = s_i)])) in
//!   (-1, 1)^{d_z} (sec. 3.1). s_i are the observations of the agents within 40 m (each
//!   token [o_j, relative position / radius]), the nearest `neighbourhood.max_neighbours`
//!   (16: more than 99% of domains on the intersection), padded and masked; a learned
//!   empty slot makes zero neighbours well defined ([`CrossAttention`]).
//! - `actor`: pi(a | o_i, z_i), the shared Gaussian policy (eq. 1).
//! - `critic`: V_i(o_i) for the individual advantage A^s (eq. 7).
//! - `v_tot`: V_tot(s_i), centralised over the domain (eq. 8), trained on the domain reward
//!   r_tot = r_i + sum of the rewards of the agents within 40 m (sec. 3.2) with GAE
//!   returns.
//! - `q_tot`: Q_tot(s_i, a_i, a_-i) (eq. 9), trained by MSE towards
//!   r_tot + gamma V_tot(s_{t+1}) (eq. 10-11).
//!
//! The domain s_i enters V_tot and Q_tot as a permutation-invariant mean pool: [o_i, mean of
//! the neighbour tokens, mean of the neighbours' actions (Q_tot only), neighbour count /
//! max_neighbours]. The other agents' actions a_-i are the ones they took at that step, so
//! they stay fixed when a_i is varied.
//!
//! The team critics are values of the domain, which goes on when the ego ends: V_tot's
//! lambda-returns and Q_tot's one-step target bootstrap from V_tot of each trajectory's
//! final state (the ego's last view with the live agents around it), a terminated one
//! included. The ego's own critic V_i bootstraps 0 there, as usual.
//!
//! Counterfactual advantage (eq. 5): A^D = Q_tot(s_i, a_i, a_-i) - Q_tot(s_i, a_i^-, a_-i)
//! where a_i is the action actually taken under the order z_i and a_i^- = clip(mu(o_i, z^-))
//! is the policy mean under the **null order z^-** (by default 0; `traco.null_order`). The
//! paper writes a(z_i) for the
//! first term; we take the sampled action because an advantage that does not depend on
//! the action sampled in a state adds nothing to the expected policy gradient (it acts as
//! a baseline), so A^D would only add noise (COMA uses the taken action too). The zero
//! null order is in the actor's training distribution: a share `traco.null_order_prob` of
//! the orders issued in training is z = 0 (order dropout), so a_i^- is what the trained
//! policy does on its own observation, not an extrapolation to an input it never saw.
//! With `traco.null_order = "empty-domain"` z^- is instead the coordinator's order for the
//! agent's observation with no neighbours, f(o_i, empty): an order the coordinator does
//! issue (to lone agents), so no dropout is needed for the actor to have seen such orders;
//! the pair [o_i, empty] is still rare for a crowded o_i (0.6% of vehicle-steps on the
//! intersection are lone), so the extrapolation moves into the coordinator rather than
//! vanishing. The paper's null order is "no traffic coordinator order" at all; this one
//! is the coordinator's order without the domain, and it shares the coordinator's
//! parameters (eq. 12 still ascends Q_tot of the order's action only).
//! With `traco.caf_outcome = "domain-return"` the first term is the domain's realised
//! lambda-return G_tot instead of Q_tot(s_i, a_i, a_-i): the outcome as it happened, so that
//! A^D's dependence on the sampled action does not rest on Q_tot's reading of a_i (Q_tot of
//! the null order, which does not depend on it, stays as the baseline).
//! With `traco.caf_baseline = "v-tot"` the second term is V_tot(s_i) instead (no
//! counterfactual; an ablation measuring what the null order's baseline adds).
//! A_i = A^s + alpha A^D / (1 + n_i) (eq. 6 with A^D in one agent's units, n_i the
//! domain's size: [`combine_advantages`]), then standardised per minibatch by the PPO core.
//!
//! Coordinator training: through the PPO loss (z is recomputed with gradient from the state
//! the order was issued in), plus the ascent of eq. (12): the coordinator follows
//! dQ_tot(s_i, clip(mu(o_i, z_i)), a_-i)/dz_i. That gradient is taken w.r.t. z_i only and
//! applied to the coordinator's parameters through z_i (DDPG-style), so the actor and Q_tot
//! are not moved by it; it acts only on samples whose PPO ratio is inside the clip range,
//! so it cannot move the policy past PPO's trust region (the KL penalty, whose gradient
//! reaches z too, bounds it further).
//!
//! Orders are re-issued every k = `traco.order_interval` steps and held in between
//! (Table 1). An update invalidates held orders (they were issued by the old coordinator),
//! so every agent gets a fresh order at the next step.
//!
//! `traco-nocaf` (the paper's ablation) is the same network with alpha = 0: no A^D, no
//! eq.-12 term, Q_tot not trained.
//!
//! Options the paper is silent on (all off or equal to `network.hidden` by default):
//! `traco.coordinator_hidden` and `traco.team_hidden` size the order MLP and the team
//! trunk apart from the actor; `traco.q_dueling` makes Q_tot = stop_grad(V_tot) + the head;
//! `traco.team_value_norm` standardises V_tot's and Q_tot's targets by running statistics
//! ([`ValueNorm`]); A^D is then taken in reward units, and eq. 12 ascends the standardised
//! Q_tot (its gradient does not grow with the reward's scale), or, with
//! `traco.order_ascent_in_reward_units`, Q_tot in reward units as without normalisation.

use std::collections::HashMap;
use std::sync::Arc;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tch::nn::{self, Module};
use tch::{Device, Kind, Tensor};

use super::buffer::{
    domain_neighbours, neighbour_table, obs_matrix, to_vec, token_size, vector, CommonBatch,
    NeighbourTable, NeighbourTensors, Rollout,
};
use super::config::{CafBaseline, CafOutcome, LearnConfig, NullOrder};
use super::gae::gae_batch;
use super::ippo::mean;
use super::nets::{CrossAttention, Mlp};
use super::policy::{decide, GaussianPolicy};
use super::ppo::{
    correlation, explained_variance, policy_terms, run_epochs, std_dev, value_loss, MinibatchLoss,
};
use super::value_norm::ValueNorm;
use super::{
    ActMode, ActorContext, AgentState, AlgorithmName, Decision, LearnError, Learner, Model,
    TeamStats, UpdateStats,
};
use crate::env::api::AgentId;

/// Eq. (5): A^D = outcome - Q(a_null), with `q` evaluating the team value for the agent's
/// own action while everything else (state, others' actions) is held fixed. `outcome` is
/// the domain's outcome with the order, per step: Q at the taken action (evaluated once by
/// the caller, which also logs how well it fits) or the domain's realised return
/// (`traco.caf_outcome`).
pub fn counterfactual_advantage(
    q: impl Fn(&Tensor) -> Tensor,
    outcome: &Tensor,
    null_order_action: &Tensor,
) -> Tensor {
    outcome - q(null_order_action)
}

/// Eq. (6) with A^D in one agent's units: A = A^s + alpha A^D / (1 + n_i), n_i the number
/// of neighbours in agent i's domain. Q_tot is a value of r_tot, the summed reward of the
/// 1 + n_i agents in the domain, so the raw A^D is about 1 + n_i times larger than an
/// agent's own advantage and alpha on it would let it dominate. Dividing keeps A^D's own
/// scale otherwise: while Q_tot has learned little, A^D is small and adds little; a
/// separate standardisation of A^D (tried) blew that early noise up to the size of A^s and
/// stopped TraCo learning on the synthetic track (success 0.02 -> 0.09 in 12 iterations,
/// against 0.92 without A^D).
pub fn combine_advantages(
    adv_s: &[f32],
    adv_d: &[f32],
    domain_sizes: &[f32],
    alpha: f32,
) -> Vec<f32> {
    adv_s
        .iter()
        .zip(adv_d)
        .zip(domain_sizes)
        .map(|((s, d), n)| s + alpha * d / (1.0 + n))
        .collect()
}

/// The mean A^D over the last steps of trajectories that ended with a penalty, minus A^D's
/// batch mean, in units of A^D's std over the batch; `None` without such a step or when
/// A^D does not vary. Centred because the advantage is standardised per minibatch: an
/// offset common to all of A^D moves no action. A penalised end is a terminated trajectory
/// whose last reward is negative: the terminal outcome replaces the driving term, so under
/// the reference's reward that is a crash, out of road or a toll violation (-10), and never
/// a success (+10); a penalty overridden to 0 would not count.
pub fn failure_advantage(rollout: &Rollout, batch: &CommonBatch, adv_d: &[f32]) -> Option<f64> {
    let last_steps: Vec<f32> = rollout
        .trajectories
        .iter()
        .zip(&batch.spans)
        .filter(|(t, span)| {
            matches!(t.end, super::buffer::TrajectoryEnd::Terminated(_))
                && span.end > span.start
                && batch.rewards[span.end - 1] < 0.0
        })
        .map(|(_, span)| adv_d[span.end - 1])
        .collect();
    let spread = std_dev(adv_d);
    (!last_steps.is_empty() && spread > 1e-12).then(|| (mean(&last_steps) - mean(adv_d)) / spread)
}

/// The team critics' targets along each trajectory (`spans`): the GAE lambda-return of
/// V_tot on the domain reward (eq. 8) and the one-step Q_tot target r_tot + gamma
/// V_tot(s_{t+1}) (eq. 10). `next_v_tot[k]` is V_tot of trajectory k's final state, the
/// domain's value after its last step, which is not 0 when the ego terminated (its
/// neighbours live on).
pub fn team_targets(
    spans: &[std::ops::Range<usize>],
    r_tot: &[f32],
    v_tot: &[f32],
    next_v_tot: &[f32],
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let (_, ret_tot) = gae_batch(spans, r_tot, v_tot, next_v_tot, gamma, lambda);
    let mut q_target = vec![0f32; r_tot.len()];
    for (span, &after) in spans.iter().zip(next_v_tot) {
        for t in span.clone() {
            let next = if t + 1 < span.end {
                v_tot[t + 1]
            } else {
                after
            };
            q_target[t] = r_tot[t] + gamma * next;
        }
    }
    (ret_tot, q_target)
}

/// The coordinator f_phi(o_i, s_i) (sec. 3.1).
#[derive(Debug)]
pub struct Coordinator {
    attention: CrossAttention,
    order: Mlp,
}

impl Coordinator {
    pub fn new(p: &nn::Path, obs_size: i64, config: &LearnConfig) -> Self {
        let t = &config.traco;
        let attention = CrossAttention::new(
            &(p / "attention"),
            obs_size,
            token_size(obs_size as usize) as i64,
            t.attention_dim,
            t.heads as i64,
        );
        let order = Mlp::new(
            &(p / "order"),
            obs_size + t.attention_dim,
            config.coordinator_hidden(),
            t.order_dim as i64,
            1.0,
        );
        Self { attention, order }
    }

    /// z = tanh(MLP([o, attention(o, s)])), `[N, d_z]`.
    pub fn orders(&self, obs: &Tensor, nb: &NeighbourTable) -> Tensor {
        let context = self.attention.forward_table(obs, nb);
        self.order
            .forward(&Tensor::cat(&[obs.shallow_clone(), context], 1))
            .tanh()
    }
}

/// The domain s_i as V_tot and Q_tot see it: a mean pool of the neighbourhood.
///
/// It has no parameters, so an update pools the whole batch once and its minibatches take
/// rows ([`DomainPool::rows`]) instead of re-pooling in every pass.
#[derive(Debug)]
pub struct DomainPool {
    /// Mean neighbour token `[N, T]` (zeros without neighbours).
    pub tokens: Tensor,
    /// Mean neighbour action `[N, 2]` (zeros without neighbours).
    pub actions: Tensor,
    /// Neighbour count / M, `[N, 1]`.
    pub count: Tensor,
}

impl DomainPool {
    /// Pools padded neighbourhoods (the masked mean over the slots).
    pub fn of(nb: &NeighbourTensors) -> Self {
        let m = nb.mask.size()[1].max(1) as f64;
        let mask = nb.mask.unsqueeze(-1);
        let count = mask.sum_dim_intlist(&[1i64][..], false, Kind::Float);
        let denom = count.clamp_min(1.0);
        let tokens = (&nb.tokens * &mask).sum_dim_intlist(&[1i64][..], false, Kind::Float) / &denom;
        let actions =
            (&nb.actions * &mask).sum_dim_intlist(&[1i64][..], false, Kind::Float) / &denom;
        Self {
            tokens,
            actions,
            count: count / m,
        }
    }

    /// The same pool straight from the states (the same neighbours as
    /// [`neighbour_tensors`]: within `radius`, the nearest `max_neighbours`), summed in
    /// place: an update's batch never builds the `[N, M, T]` padded tokens (for a 500-step
    /// tollgate batch about 100 MB) only to average them.
    pub fn of_states(
        states: &[&AgentState],
        actions: Option<&[&[[f32; 2]]]>,
        obs_size: usize,
        max_neighbours: usize,
        radius: f32,
    ) -> Self {
        let n = states.len();
        let width = token_size(obs_size);
        let mut tokens = vec![0f32; n * width];
        let mut acts = vec![0f32; n * 2];
        let mut count = vec![0f32; n];
        for (i, s) in states.iter().enumerate() {
            let row = &mut tokens[i * width..(i + 1) * width];
            let mut k = 0usize;
            for (j, nb) in domain_neighbours(s, radius, max_neighbours) {
                for (t, v) in row.iter_mut().zip(&nb.obs) {
                    *t += v;
                }
                row[obs_size] += nb.relative_position[0] / radius;
                row[obs_size + 1] += nb.relative_position[1] / radius;
                if let Some(a) = actions.and_then(|a| a[i].get(j)) {
                    acts[i * 2] += a[0];
                    acts[i * 2 + 1] += a[1];
                }
                k += 1;
            }
            if k > 0 {
                let inv = 1.0 / k as f32;
                row.iter_mut().for_each(|t| *t *= inv);
                acts[i * 2] *= inv;
                acts[i * 2 + 1] *= inv;
            }
            count[i] = k as f32 / max_neighbours.max(1) as f32;
        }
        let n = n as i64;
        Self {
            tokens: Tensor::of_slice(&tokens).reshape(&[n, width as i64]),
            actions: Tensor::of_slice(&acts).reshape(&[n, 2]),
            count: Tensor::of_slice(&count).reshape(&[n, 1]),
        }
    }

    /// The rows at `idx` (a minibatch).
    pub fn rows(&self, idx: &Tensor) -> Self {
        Self {
            tokens: self.tokens.index_select(0, idx),
            actions: self.actions.index_select(0, idx),
            count: self.count.index_select(0, idx),
        }
    }
}

#[derive(Debug, Clone)]
struct HeldOrder {
    z: Vec<f32>,
    /// The state the order was issued from; `None` for a zero null order (order dropout).
    source: Option<Arc<AgentState>>,
    age: usize,
}

/// V_tot and Q_tot as one team critic: a shared trunk over the domain, h = tanh(MLP([o_i,
/// pooled tokens, count])), then V_tot = w . h + b and Q_tot = MLP_q([h, a_i, pooled a_-i]).
/// Both are values of the same domain reward, so they share what they learn about the
/// domain; the trunk costs one pass per minibatch, and A^D (two actions per sample) and
/// the eq.-12 gradient dQ/dz run only through the small Q head.
#[derive(Debug)]
pub struct TeamCritic {
    trunk: Mlp,
    v_head: nn::Linear,
    q_head: Mlp,
    /// Q_tot = stop_grad(V_tot) + the head (`traco.q_dueling`).
    dueling: bool,
    /// Running statistics of V_tot's returns (`traco.team_value_norm`): V_tot and Q_tot
    /// then output standardised values ([`TeamCritic::to_reward_units`]).
    norm: Option<ValueNorm>,
}

/// The variable path of the team critic's target statistics (no weights: not optimised).
const TEAM_NORM_PATH: &str = "team_norm";

/// MAPPO's ValueNorm weight per update: close to the average of all batches so far.
const TEAM_NORM_BETA: f64 = 0.99999;

impl TeamCritic {
    /// Variables under `v_tot` (trunk and V head) and `q_tot` (Q head).
    pub fn new(root: &nn::Path, obs_size: i64, config: &LearnConfig) -> Self {
        let (last, inner) = config
            .team_hidden()
            .split_last()
            .expect("resolved config: team widths non-empty");
        let t = token_size(obs_size as usize) as i64;
        let v = root / "v_tot";
        Self {
            trunk: Mlp::new(&(&v / "trunk"), obs_size + t + 1, inner, *last, 2f64.sqrt()),
            v_head: super::nets::linear(&v / "out", *last, 1, 1.0),
            q_head: Mlp::new(
                &(root / "q_tot"),
                *last + 2 + 2,
                &config.traco.q_head_hidden,
                1,
                1.0,
            ),
            dueling: config.traco.q_dueling,
            norm: config
                .traco
                .team_value_norm
                .then(|| ValueNorm::new(&(root / TEAM_NORM_PATH), TEAM_NORM_BETA)),
        }
    }

    /// The shared domain features h `[N, H]` from [o_i, pooled tokens, count].
    pub fn features(&self, obs: &Tensor, domain: &DomainPool) -> Tensor {
        self.trunk
            .forward(&Tensor::cat(
                &[
                    obs.shallow_clone(),
                    domain.tokens.shallow_clone(),
                    domain.count.shallow_clone(),
                ],
                1,
            ))
            .tanh()
    }

    /// A V_tot or Q_tot output in reward units (standardised outputs mapped back; the
    /// identity without `traco.team_value_norm`).
    pub fn to_reward_units(&self, output: &Tensor) -> Tensor {
        match &self.norm {
            Some(norm) => norm.denormalise(output),
            None => output.shallow_clone(),
        }
    }

    /// The scale of one output unit in reward units (the targets' std, or 1).
    pub fn output_scale(&self) -> f64 {
        self.norm.as_ref().map_or(1.0, |n| n.mean_std().1)
    }

    /// Targets in reward units as the outputs learn them.
    fn to_output_units(&self, targets: &[f32]) -> Vec<f32> {
        match &self.norm {
            Some(norm) => norm.normalise(targets),
            None => targets.to_vec(),
        }
    }

    /// V_tot(s_i) `[N]` from the features (in output units: standardised with
    /// `traco.team_value_norm`).
    pub fn v_tot(&self, features: &Tensor) -> Tensor {
        self.v_head.forward(features).squeeze_dim(-1)
    }

    /// Q_tot(s_i, a_i, a_-i) `[N]` from the features, the agent's own action and the
    /// neighbours' mean action. In the dueling form V_tot is added without gradient, so
    /// Q_tot's loss trains the head (and the trunk through it) on the target's part that
    /// V_tot does not already predict.
    pub fn q_tot(&self, features: &Tensor, own_action: &Tensor, domain: &DomainPool) -> Tensor {
        let head = self
            .q_head
            .forward(&Tensor::cat(
                &[
                    features.shallow_clone(),
                    own_action.shallow_clone(),
                    domain.actions.shallow_clone(),
                ],
                1,
            ))
            .squeeze_dim(-1);
        if self.dueling {
            self.v_tot(features).detach() + head
        } else {
            head
        }
    }
}

/// TraCo's networks.
#[derive(Debug)]
pub struct TracoNets {
    pub coordinator: Coordinator,
    pub actor: GaussianPolicy,
    pub critic: Mlp,
    pub team: TeamCritic,
}

impl TracoNets {
    /// V_tot(s_i) in reward units.
    pub fn v_tot_of(&self, obs: &Tensor, domain: &DomainPool) -> Tensor {
        self.team
            .to_reward_units(&self.team.v_tot(&self.team.features(obs, domain)))
    }
}

/// TraCo's networks and per-agent order memory.
pub struct Traco {
    config: LearnConfig,
    algorithm: AlgorithmName,
    obs_size: usize,
    model: Model,
    nets: TracoNets,
    held: HashMap<AgentId, HeldOrder>,
}

impl Traco {
    pub fn new(config: &LearnConfig, obs_size: usize) -> Result<Self, LearnError> {
        let vs = nn::VarStore::new(Device::Cpu);
        let root = vs.root();
        let d = obs_size as i64;
        let dz = config.traco.order_dim as i64;
        let hidden = &config.network.hidden;
        let coordinator = Coordinator::new(&(&root / "coordinator"), d, config);
        let actor = GaussianPolicy::new(
            &(&root / "actor"),
            d + dz,
            hidden,
            config.network.init_log_std,
        );
        let critic = Mlp::new(&(&root / "critic"), d, hidden, 1, 1.0);
        let team = TeamCritic::new(&root, d, config);
        Ok(Self {
            model: Model::new(vs, &config.ppo, &[TEAM_NORM_PATH]),
            config: config.clone(),
            algorithm: config.algorithm,
            obs_size,
            nets: TracoNets {
                coordinator,
                actor,
                critic,
                team,
            },
            held: HashMap::new(),
        })
    }

    fn caf_enabled(&self) -> bool {
        self.config.traco.alpha > 0.0
    }

    /// Eq. 12's weight on dQ_out/dz, Q_out being the team critic's output: the coefficient,
    /// times the returns' std when the ascent is asked in reward units of a standardised
    /// Q_tot (Q_tot = mean + std Q_out, so dQ_tot/dz = std dQ_out/dz).
    fn order_ascent_weight(&self) -> f64 {
        let t = &self.config.traco;
        let units = if t.order_ascent_in_reward_units {
            self.nets.team.output_scale()
        } else {
            1.0
        };
        t.order_ascent_coef * units
    }

    fn obs(&self, states: &[&AgentState]) -> Tensor {
        obs_matrix(
            states.iter().map(|s| (s.obs.as_slice(), &[][..])),
            self.obs_size,
        )
    }

    fn domain_pool(&self, states: &[&AgentState], actions: Option<&[&[[f32; 2]]]>) -> DomainPool {
        let nb = &self.config.neighbourhood;
        DomainPool::of_states(states, actions, self.obs_size, nb.max_neighbours, nb.radius)
    }

    /// The padded neighbourhoods (the tests compare the pools against them).
    #[cfg(test)]
    fn neighbourhoods(
        &self,
        states: &[&AgentState],
        actions: Option<&[&[[f32; 2]]]>,
    ) -> NeighbourTensors {
        let nb = &self.config.neighbourhood;
        super::buffer::neighbour_tensors(
            states,
            actions,
            self.obs_size,
            nb.max_neighbours,
            nb.radius,
        )
    }

    /// The coordinator's view of the domains (each distinct observation once).
    fn neighbour_table(&self, states: &[&AgentState]) -> NeighbourTable {
        let nb = &self.config.neighbourhood;
        neighbour_table(states, self.obs_size, nb.max_neighbours, nb.radius)
    }

    /// The null orders z^- for observations `obs` `[N, D]` (`traco.null_order`), without
    /// gradient: zeros, or the coordinator's orders for the same observations with empty
    /// domains.
    fn null_orders(&self, obs: &Tensor) -> Tensor {
        let n = obs.size()[0];
        match self.config.traco.null_order {
            NullOrder::Zero => Tensor::zeros(
                &[n, self.config.traco.order_dim as i64],
                (Kind::Float, Device::Cpu),
            ),
            NullOrder::EmptyDomain => tch::no_grad(|| {
                self.nets
                    .coordinator
                    .orders(obs, &NeighbourTable::empty(n as usize, self.obs_size))
            }),
        }
    }

    /// A^D per step (eq. 5) and Q_tot of the taken actions, in reward units, without
    /// gradient; `ret_tot` is the domain's lambda-return per step (reward units), the
    /// outcome under `traco.caf_outcome = "domain-return"`, and `v_tot` V_tot per step
    /// (reward units), the baseline under `traco.caf_baseline = "v-tot"`.
    fn counterfactual(
        &self,
        features: &Tensor,
        domain: &DomainPool,
        obs: &Tensor,
        taken: &Tensor,
        ret_tot: &[f32],
        v_tot: &[f32],
    ) -> (Tensor, Tensor) {
        let team = &self.nets.team;
        tch::no_grad(|| {
            let q = |a: &Tensor| team.to_reward_units(&team.q_tot(features, a, domain));
            let q_taken = q(taken);
            let outcome = match self.config.traco.caf_outcome {
                CafOutcome::QTot => q_taken.shallow_clone(),
                CafOutcome::DomainReturn => vector(ret_tot),
            };
            let adv_d = match self.config.traco.caf_baseline {
                CafBaseline::NullOrder => {
                    let null_action = self
                        .nets
                        .actor
                        .mean(&Tensor::cat(
                            &[obs.shallow_clone(), self.null_orders(obs)],
                            1,
                        ))
                        .clamp(-1.0, 1.0);
                    counterfactual_advantage(q, &outcome, &null_action)
                }
                CafBaseline::VTot => &outcome - vector(v_tot),
            };
            (adv_d, q_taken)
        })
    }

    fn batch_values(&self, f: impl Fn() -> Tensor, n: usize) -> Vec<f32> {
        if n == 0 {
            Vec::new()
        } else {
            to_vec(&tch::no_grad(f))
        }
    }
}

impl Learner for Traco {
    fn name(&self) -> AlgorithmName {
        self.algorithm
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
        // Sec. 3.1 / Table 1: issue orders to agents without a valid one, hold the rest.
        let k = self.config.traco.order_interval;
        let due: Vec<usize> = (0..agents.len())
            .filter(|&i| !matches!(self.held.get(agents[i].0), Some(h) if h.age < k))
            .collect();
        if !due.is_empty() {
            let states: Vec<&AgentState> = due.iter().map(|&i| agents[i].1).collect();
            let obs = self.obs(&states);
            let z = tch::no_grad(|| {
                self.nets
                    .coordinator
                    .orders(&obs, &self.neighbour_table(&states))
            });
            let z = to_vec(&z);
            let dz = self.config.traco.order_dim;
            // Order dropout: in training a share of the orders is the null order, so the
            // actor learns what "acting on its own observation" means and a(z^-) in eq. (5)
            // is an action of the trained policy, not an extrapolation.
            let dropped: Vec<usize> = (0..due.len())
                .filter(|_| {
                    mode == ActMode::Sample
                        && self.config.traco.null_order_prob > 0.0
                        && rng.gen::<f64>() < self.config.traco.null_order_prob
                })
                .collect();
            // The dropped rows' null orders, in the order of `dropped`.
            let null_z = if dropped.is_empty() {
                Vec::new()
            } else {
                let rows: Vec<i64> = dropped.iter().map(|&r| r as i64).collect();
                to_vec(&self.null_orders(&obs.index_select(0, &Tensor::of_slice(&rows))))
            };
            for (row, &i) in due.iter().enumerate() {
                let held = if let Ok(k) = dropped.binary_search(&row) {
                    let z = null_z[k * dz..(k + 1) * dz].to_vec();
                    // The update recomputes an empty-domain order from the agent's state
                    // without its neighbours, with gradient (so PPO's loss trains the
                    // coordinator's empty-domain output through these rows too, as through
                    // a lone agent's); a zero order stays 0 (no source).
                    let source = match self.config.traco.null_order {
                        NullOrder::Zero => None,
                        NullOrder::EmptyDomain => Some(Arc::new(AgentState {
                            obs: agents[i].1.obs.clone(),
                            neighbours: Vec::new(),
                        })),
                    };
                    HeldOrder { z, source, age: 0 }
                } else {
                    HeldOrder {
                        z: z[row * dz..(row + 1) * dz].to_vec(),
                        source: Some(Arc::new(agents[i].1.clone())),
                        age: 0,
                    }
                };
                self.held.insert(agents[i].0.clone(), held);
            }
        }
        let orders: Vec<HeldOrder> = agents
            .iter()
            .map(|(id, _)| self.held[*id].clone())
            .collect();
        let inputs = obs_matrix(
            agents
                .iter()
                .zip(&orders)
                .map(|((_, s), h)| (s.obs.as_slice(), h.z.as_slice())),
            self.obs_size + self.config.traco.order_dim,
        );
        let decisions = decide(&self.nets.actor, &inputs, mode, rng)
            .into_iter()
            .zip(orders)
            .map(|(d, h)| Decision {
                context: ActorContext {
                    extra: h.z,
                    source: h.source,
                },
                ..d
            })
            .collect();
        for (id, _) in agents {
            if let Some(h) = self.held.get_mut(*id) {
                h.age += 1;
            }
        }
        Ok(decisions)
    }

    fn agent_finished(&mut self, id: &AgentId) {
        self.held.remove(id);
    }

    fn episode_reset(&mut self) {
        self.held.clear();
    }

    fn policy_changed(&mut self) {
        // Held orders came from the old coordinator: re-issue at the next step.
        self.held.clear();
    }

    fn update(
        &mut self,
        rollout: &Rollout,
        rng: &mut ChaCha8Rng,
    ) -> Result<UpdateStats, LearnError> {
        let cfg = self.config.ppo.clone();
        let (gamma, lambda) = (cfg.gamma as f32, cfg.gae_lambda as f32);
        let alpha = self.config.traco.alpha;
        let caf = self.caf_enabled();
        let batch = CommonBatch::new(rollout);
        let n = batch.len;
        let steps: Vec<_> = rollout.steps().collect();
        let states: Vec<&AgentState> = steps.iter().map(|s| &s.state).collect();
        // The order each step acted on: recomputed with gradient from the state it was
        // issued in (an empty-domain null order: the state without its neighbours), or the
        // zero null order (order dropout), which stays 0.
        let sources: Vec<&AgentState> = steps
            .iter()
            .map(|s| s.context.source.as_deref().unwrap_or(&s.state))
            .collect();
        let issued: Vec<f32> = steps
            .iter()
            .map(|s| f32::from(u8::from(s.context.source.is_some())))
            .collect();
        let issued = vector(&issued).unsqueeze(-1);
        let nb_actions: Vec<&[[f32; 2]]> = steps
            .iter()
            .map(|s| s.neighbour_actions.as_slice())
            .collect();
        let obs = self.obs(&states);
        let domain = self.domain_pool(&states, Some(&nb_actions));
        let src_obs = self.obs(&sources);
        let src_nb = self.neighbour_table(&sources);
        let taken =
            super::buffer::action_matrix(steps.iter().map(|s| &s.raw_action)).clamp(-1.0, 1.0);
        let boot: Vec<&AgentState> = rollout.bootstraps().into_iter().map(|(_, s)| s).collect();
        let boot_obs = self.obs(&boot);

        // A^s: own reward, V_i(o_i) (eq. 7); the ego's own value is 0 after its end.
        let values = self.batch_values(|| self.nets.critic.forward(&obs).squeeze_dim(-1), n);
        let next_v = rollout.bootstrap_values(&self.batch_values(
            || self.nets.critic.forward(&boot_obs).squeeze_dim(-1),
            boot.len(),
        ));
        let (adv_s, ret) = gae_batch(
            &batch.spans,
            &batch.rewards,
            &values,
            &next_v,
            gamma,
            lambda,
        );

        // V_tot on the domain reward r_tot (eq. 8) and the Q_tot target r_tot + gamma
        // V_tot(s') (eq. 10). These are values of the domain, which goes on when the ego
        // ends: every trajectory bootstraps V_tot from its final state (the ego's last view
        // with the live agents around it), a terminated one too.
        let r_tot: Vec<f32> = steps
            .iter()
            .map(|s| s.reward + s.neighbour_rewards.iter().sum::<f32>())
            .collect();
        let finals: Vec<&AgentState> = rollout
            .trajectories
            .iter()
            .map(|t| t.end.final_state())
            .collect();
        let team = &self.nets.team;
        let features = tch::no_grad(|| team.features(&obs, &domain));
        // V_tot's outputs as the network gives them (the value clip's centre) and in
        // reward units (for the returns).
        let v_tot_output = self.batch_values(|| team.v_tot(&features), n);
        let v_tot = self.batch_values(|| team.to_reward_units(&vector(&v_tot_output)), n);
        let final_domain = self.domain_pool(&finals, None);
        let next_v_tot = self.batch_values(
            || self.nets.v_tot_of(&self.obs(&finals), &final_domain),
            finals.len(),
        );
        let (ret_tot, q_target) =
            team_targets(&batch.spans, &r_tot, &v_tot, &next_v_tot, gamma, lambda);

        // A^D (eq. 5): the domain's outcome with the order (Q_tot of the taken action, or
        // the realised domain return) against Q_tot of a(z^-), the policy mean under the
        // null order; A = A^s + alpha A^D / (1 + n_i) (eq. 6, A^D in one agent's units),
        // then standardised per minibatch by the PPO core.
        let (adv_d, q_taken) = if caf && n > 0 {
            let (adv_d, q_taken) =
                self.counterfactual(&features, &domain, &obs, &taken, &ret_tot, &v_tot);
            (to_vec(&adv_d), Some(to_vec(&q_taken)))
        } else {
            (vec![0.0; n], None)
        };
        // With value normalisation the statistics take this batch's returns now (after
        // every use of the old ones: the returns, A^D) and the targets are standardised
        // with them; the value clip stays centred on the network's own old outputs
        // (MAPPO's order).
        if let Some(norm) = self.nets.team.norm.as_mut() {
            norm.update(&ret_tot);
        }
        let ascent = self.order_ascent_weight();
        let team = &self.nets.team;
        let nb = &self.config.neighbourhood;
        let domain_sizes: Vec<f32> = states
            .iter()
            .map(|s| domain_neighbours(s, nb.radius, nb.max_neighbours).count() as f32)
            .collect();
        let adv = combine_advantages(
            &adv_s,
            &adv_d,
            &domain_sizes,
            if caf { alpha as f32 } else { 0.0 },
        );
        let (adv_t, ret_t, old_v) = (vector(&adv), vector(&ret), vector(&values));
        let (ret_tot_t, old_v_tot, q_target_t) = (
            vector(&team.to_output_units(&ret_tot)),
            vector(&v_tot_output),
            vector(&team.to_output_units(&q_target)),
        );
        // CoPO's value clip is in reward units; the team's outputs may be standardised.
        let team_value_clip = cfg.value_clip / team.output_scale();

        // Update: eq. (1) through the recomputed orders, the critics, eq. (11) and eq. (12).
        let nets = &self.nets;
        let clip = cfg.clip;
        let mut stats = run_epochs(&cfg, n, rng, self.model.ppo_parts(), |idx| {
            let sel = |t: &Tensor| t.index_select(0, idx);
            let (o, mb_domain, mb_src_nb) = (sel(&obs), domain.rows(idx), src_nb.rows(idx));
            let z = nets.coordinator.orders(&sel(&src_obs), &mb_src_nb) * sel(&issued);
            let mu = nets
                .actor
                .mean(&Tensor::cat(&[o.shallow_clone(), z.shallow_clone()], 1));
            let behaviour = batch.behaviour(idx);
            let (surrogate, entropy) =
                policy_terms(&cfg, &nets.actor, &mu, &behaviour, &sel(&adv_t));
            let v = nets.critic.forward(&o).squeeze_dim(-1);
            let h = nets.team.features(&o, &mb_domain);
            let vt = nets.team.v_tot(&h);
            let critics = value_loss(&v, &sel(&old_v), &sel(&ret_t), cfg.value_clip)
                + value_loss(&vt, &sel(&old_v_tot), &sel(&ret_tot_t), team_value_clip);
            let (aux, aux_log) = if caf {
                // Eq. (11): MSE of Q_tot towards r_tot + gamma V_tot(s_{t+1}).
                let q = nets.team.q_tot(&h, &sel(&taken), &mb_domain);
                let q_loss = (q - sel(&q_target_t)).square().mean(Kind::Float);
                // Eq. (12): ascend Q_tot along dQ/dz, applied to the coordinator only, and
                // only where the PPO ratio is still inside [1 - clip, 1 + clip]: outside,
                // the surrogate stops moving the policy and so does this term (the KL
                // penalty, whose gradient also reaches z, bounds the rest). dQ/dz is
                // taken through mu(o, z) (graph kept for the loss's backward).
                let q_of_z = nets
                    .team
                    .q_tot(&h, &mu.clamp(-1.0, 1.0), &mb_domain)
                    .sum(Kind::Float);
                let dq_dz = Tensor::f_run_backward(&[q_of_z], &[&z], true, false)?.remove(0);
                let inside = tch::no_grad(|| {
                    let ratio =
                        (nets.actor.log_prob(&mu, &behaviour.actions) - &behaviour.log_prob).exp();
                    (ratio - 1.0).abs().le(clip).to_kind(Kind::Float)
                });
                let order_ascent =
                    -((&z * dq_dz.detach()).sum_dim_intlist(&[1i64][..], false, Kind::Float)
                        * inside)
                        .mean(Kind::Float);
                let log = q_loss.double_value(&[]);
                (q_loss * cfg.value_coef + order_ascent * ascent, log)
            } else {
                (Tensor::from(0f32), 0.0)
            };
            Ok(MinibatchLoss::compose(
                &cfg, surrogate, critics, entropy, aux, aux_log,
            ))
        })?;

        self.policy_changed();

        // Log. The domain's realised advantage, against which A^D and Q_tot are read.
        let realised: Vec<f32> = ret_tot.iter().zip(&v_tot).map(|(r, v)| r - v).collect();
        stats.advantage_mean = mean(&adv);
        stats.explained_variance = explained_variance(&values, &ret);
        stats.team = TeamStats {
            team_explained_variance: (n > 0).then(|| explained_variance(&v_tot, &ret_tot)),
            q_explained_variance: q_taken.as_ref().map(|q| explained_variance(q, &q_target)),
            team_advantage_scale: (caf && n > 0).then(|| {
                let term: Vec<f32> = adv.iter().zip(&adv_s).map(|(a, s)| a - s).collect();
                std_dev(&term) / std_dev(&adv_s).max(1e-12)
            }),
            team_advantage_corr: caf.then(|| correlation(&adv_d, &adv_s)).flatten(),
            team_advantage_agreement: caf.then(|| correlation(&adv_d, &realised)).flatten(),
            team_advantage_at_failures: caf
                .then(|| failure_advantage(rollout, &batch, &adv_d))
                .flatten(),
            team_q_agreement: q_taken.as_ref().and_then(|q| {
                let read: Vec<f32> = q.iter().zip(&v_tot).map(|(q, v)| q - v).collect();
                correlation(&read, &realised)
            }),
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
    use crate::learn::buffer::NeighbourState;
    use rand::SeedableRng;

    /// A hand-made team value: the agent's own action a should be (0.5, -0.5); the others'
    /// fixed actions add a constant. A^D = Q(taken) - Q(null) must cancel the constant.
    #[test]
    fn counterfactual_advantage_against_a_hand_made_q() {
        let others = Tensor::of_slice(&[3.0f32, -1.0]); // fixed contribution per sample
        let target = Tensor::of_slice(&[0.5f32, -0.5]).reshape(&[1, 2]);
        let q = |a: &Tensor| {
            -(a - &target)
                .square()
                .sum_dim_intlist(&[1i64][..], false, Kind::Float)
                + &others
        };
        let taken = Tensor::of_slice(&[0.5f32, -0.5, 1.0, 1.0]).reshape(&[2, 2]);
        let null = Tensor::of_slice(&[0.0f32, 0.0, 0.0, 0.0]).reshape(&[2, 2]);
        let ad = to_vec(&counterfactual_advantage(q, &q(&taken), &null));
        // sample 0: Q(taken) = 0 + 3, Q(null) = -0.5 + 3 -> 0.5
        // sample 1: Q(taken) = -(0.25 + 2.25) - 1 = -3.5, Q(null) = -0.5 - 1 -> -2.0
        assert!(
            (ad[0] - 0.5).abs() < 1e-6 && (ad[1] + 2.0).abs() < 1e-6,
            "{ad:?}"
        );
    }

    fn state(obs: Vec<f32>, neighbours: usize) -> AgentState {
        AgentState {
            neighbours: (0..neighbours)
                .map(|k| NeighbourState {
                    id: AgentId(format!("n{k}")),
                    obs: vec![0.1 * k as f32; obs.len()],
                    relative_position: [k as f32 + 1.0, 0.0],
                    distance: k as f32 + 1.0,
                    last_action: [0.0, 0.0],
                })
                .collect(),
            obs,
        }
    }

    /// `n` agents with distinct observations and two neighbours each.
    fn crowd(n: usize) -> (Vec<AgentId>, Vec<AgentState>) {
        let ids = (0..n).map(|k| AgentId(format!("a{k}"))).collect();
        let states = (0..n)
            .map(|k| state(vec![0.1 * k as f32, 0.5, 0.9], 2))
            .collect();
        (ids, states)
    }

    fn small(k: usize) -> Traco {
        small_with(11, |c| c.traco.order_interval = k)
    }

    /// A TraCo learner with [16] networks on 3-value observations, its config changed by
    /// `change`, built after `tch::manual_seed(seed)`.
    fn small_with(seed: i64, change: impl FnOnce(&mut LearnConfig)) -> Traco {
        let mut c = LearnConfig {
            algorithm: AlgorithmName::Traco,
            ..Default::default()
        };
        c.network.hidden = vec![16];
        change(&mut c);
        tch::manual_seed(seed);
        Traco::new(&c.resolve().unwrap(), 3).unwrap()
    }

    #[test]
    fn orders_are_held_for_k_steps_and_finite_with_zero_neighbours() {
        let mut t = small(3);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let id = AgentId("a".into());
        let mut zs = Vec::new();
        for step in 0..7 {
            // The state changes every step; the order may only change at steps 0, 3, 6.
            let s = state(vec![0.1 * step as f32, 0.5, 0.9], step % 3);
            let d = t
                .act(&[(&id, &s)], ActMode::Deterministic, &mut rng)
                .unwrap();
            assert!(d[0]
                .context
                .extra
                .iter()
                .all(|v| v.is_finite() && v.abs() < 1.0));
            assert!(d[0].raw_action.iter().all(|v| v.is_finite()));
            zs.push(d[0].context.extra.clone());
        }
        assert_eq!(zs[0], zs[1]);
        assert_eq!(zs[1], zs[2]);
        assert_ne!(zs[2], zs[3], "order re-issued at step 3");
        assert_eq!(zs[3], zs[5]);
        assert_ne!(zs[5], zs[6]);
        t.agent_finished(&id);
        assert!(t.held.is_empty());
    }

    /// The team targets when the ego's trajectory ends while its neighbours live on: the
    /// last step's Q_tot target is r_tot + gamma V_tot(final state), not r_tot, and the
    /// lambda-return bootstraps the same value, whether the ego succeeded, crashed or was
    /// truncated (the domain's value does not end with the ego).
    #[test]
    fn team_targets_bootstrap_the_domain_when_the_ego_ends() {
        let spans = vec![0..2, 2..3];
        let r_tot = [1.0f32, 10.0, -10.0]; // ego 1: arrives (+10); ego 2: crashes (-10)
        let v_tot = [2.0f32, 3.0, 1.0];
        let after = [4.0f32, 5.0]; // V_tot of each final domain
        let (ret, q) = team_targets(&spans, &r_tot, &v_tot, &after, 0.9, 1.0);
        assert!((q[0] - (1.0 + 0.9 * 3.0)).abs() < 1e-6, "{q:?}");
        assert!((q[1] - (10.0 + 0.9 * 4.0)).abs() < 1e-6, "{q:?}");
        assert!((q[2] - (-10.0 + 0.9 * 5.0)).abs() < 1e-6, "{q:?}");
        // lambda = 1: the discounted sum of r_tot plus the bootstrap.
        assert!((ret[1] - (10.0 + 0.9 * 4.0)).abs() < 1e-5, "{ret:?}");
        assert!(
            (ret[0] - (1.0 + 0.9 * 10.0 + 0.81 * 4.0)).abs() < 1e-5,
            "{ret:?}"
        );
    }

    /// The update bootstraps V_tot from a terminated trajectory's final state: the value it
    /// trains towards at the last step is r_tot + gamma V_tot(final), which differs from r_tot.
    #[test]
    fn a_terminated_ego_keeps_its_domains_value() {
        use crate::learn::buffer::{Trajectory, TrajectoryEnd};
        let t = small(1);
        let last = state(vec![0.3, 0.2, 0.1], 3);
        let finals = [&last];
        let domain = DomainPool::of(&t.neighbourhoods(&finals, None));
        let v_final = tch::no_grad(|| t.nets.v_tot_of(&t.obs(&finals), &domain)).double_value(&[0]);
        assert!(
            v_final.abs() > 1e-4,
            "an untrained V_tot of a busy domain is not exactly 0"
        );
        let step = still_step(state(vec![0.1, 0.2, 0.3], 3), 10.0, 0.5);
        let rollout = Rollout {
            trajectories: vec![Trajectory {
                agent: AgentId("a".into()),
                episode: 0,
                steps: vec![step],
                end: TrajectoryEnd::Terminated(last.clone()),
            }],
            env_steps: 1,
        };
        let f = rollout.trajectories[0].end.final_state();
        assert_eq!(f, &last);
        // The same computation the update makes.
        let (_, q) = team_targets(
            &rollout.spans(),
            &[11.5],
            &[0.0],
            &[v_final as f32],
            0.99,
            0.95,
        );
        assert!((q[0] as f64 - (11.5 + 0.99 * v_final)).abs() < 1e-5);
    }

    /// The failure column: the mean A^D at the last steps of trajectories that terminated
    /// with a penalty (not a success, not a truncation or an ongoing life), less A^D's
    /// mean, over A^D's std.
    #[test]
    fn the_counterfactual_at_failures_reads_the_penalised_terminal_steps() {
        use crate::learn::buffer::{Trajectory, TrajectoryEnd};
        let traj = |rewards: &[f32], end: fn(AgentState) -> TrajectoryEnd| Trajectory {
            agent: AgentId("a".into()),
            episode: 0,
            steps: rewards
                .iter()
                .map(|&r| still_step(state(vec![0.1, 0.2, 0.3], 1), r, 0.0))
                .collect(),
            end: end(state(vec![0.1, 0.2, 0.3], 1)),
        };
        let rollout = Rollout {
            trajectories: vec![
                traj(&[0.5, -10.0], TrajectoryEnd::Terminated), // crash: step 1
                traj(&[0.5, 10.0], TrajectoryEnd::Terminated),  // success: step 3
                traj(&[-10.0], TrajectoryEnd::Truncated),       // not terminal: step 4
                traj(&[0.2, -10.0], TrajectoryEnd::Terminated), // out of road: step 6
                traj(&[0.3], TrajectoryEnd::Ongoing),
            ],
            env_steps: 2,
        };
        let batch = CommonBatch::new(&rollout);
        let adv_d = [0.0f32, 2.0, 0.0, -3.0, 5.0, 0.0, 1.0, 0.0];
        let got = failure_advantage(&rollout, &batch, &adv_d).unwrap();
        let want = ((2.0 + 1.0) / 2.0 - 5.0 / 8.0) / std_dev(&adv_d);
        assert!((got - want).abs() < 1e-9, "{got} against {want}");
        assert_eq!(failure_advantage(&rollout, &batch, &[0.0; 8]), None);
        let calm = Rollout {
            trajectories: vec![traj(&[0.5, 10.0], TrajectoryEnd::Terminated)],
            env_steps: 2,
        };
        assert_eq!(
            failure_advantage(&calm, &CommonBatch::new(&calm), &[1.0, -1.0]),
            None
        );
    }

    /// A step under the null order with action 0 everywhere: `reward` for the agent and
    /// `neighbour_reward` for each of its neighbours.
    fn still_step(
        state: AgentState,
        reward: f32,
        neighbour_reward: f32,
    ) -> crate::learn::buffer::StepRecord {
        let k = state.neighbours.len();
        crate::learn::buffer::StepRecord {
            state,
            context: ActorContext::default(),
            raw_action: [0.0, 0.0],
            log_prob: 0.0,
            dist: Default::default(),
            reward,
            neighbour_actions: vec![[0.0; 2]; k],
            neighbour_rewards: vec![neighbour_reward; k],
            global_reward: 0.0,
        }
    }

    /// A TraCo learner for the value-normalisation tests ([16] networks, lambda = 1, a
    /// high learning rate so that a few updates show the scale, `epochs` per update) and a 40-step
    /// trajectory whose domain return (agent and 3 neighbours at 20 each per step) is
    /// 80 (1 - 0.99^(40 - k)) / 0.01 + 0.99^(40 - k) V_tot(final) at step k: 80 ... 2,640.
    fn value_norm_case(norm: bool, epochs: usize) -> (Traco, Rollout, AgentState) {
        use crate::learn::buffer::{StepRecord, Trajectory, TrajectoryEnd};
        let mut c = LearnConfig {
            algorithm: AlgorithmName::Traco,
            ..Default::default()
        };
        c.network.hidden = vec![16];
        c.traco.team_value_norm = norm;
        c.ppo.gae_lambda = 1.0;
        c.ppo.learning_rate = 1e-2;
        c.ppo.epochs = epochs;
        tch::manual_seed(3);
        let t = Traco::new(&c.resolve().unwrap(), 3).unwrap();
        let steps: Vec<StepRecord> = (0..40)
            .map(|k| still_step(state(vec![0.02 * k as f32, 0.5, 0.3], 3), 20.0, 20.0))
            .collect();
        let last = state(vec![0.8, 0.5, 0.3], 3);
        let rollout = Rollout {
            trajectories: vec![Trajectory {
                agent: AgentId("a".into()),
                episode: 0,
                steps,
                end: TrajectoryEnd::Terminated(last.clone()),
            }],
            env_steps: 40,
        };
        (t, rollout, last)
    }

    /// V_tot in reward units over the rollout's steps, and the mean |V_tot - target| (the
    /// target with V_tot's own value of the final state).
    fn v_tot_error(t: &Traco, rollout: &Rollout, last: &AgentState) -> (Vec<f32>, f64) {
        let states: Vec<&AgentState> = rollout.steps().map(|s| &s.state).collect();
        let domain = t.domain_pool(&states, None);
        let v = to_vec(&tch::no_grad(|| t.nets.v_tot_of(&t.obs(&states), &domain)));
        let finals = [last];
        let final_domain = t.domain_pool(&finals, None);
        let v_final =
            tch::no_grad(|| t.nets.v_tot_of(&t.obs(&finals), &final_domain)).double_value(&[0]);
        let error = v
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let left = 0.99f64.powi(40 - k as i32);
                (80.0 * (1.0 - left) / 0.01 + left * v_final - v as f64).abs()
            })
            .sum::<f64>()
            / v.len() as f64;
        (v, error)
    }

    /// With `traco.team_value_norm` V_tot learns domain returns of 80-2,640 in 30 updates,
    /// where the raw network is still near its initial scale; the statistics are a variable
    /// of the model (checkpoints carry them) that no optimiser holds.
    #[test]
    fn value_normalisation_lets_v_tot_reach_the_scale_of_domain_returns() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut errors = Vec::new();
        for norm in [false, true] {
            let (mut t, rollout, last) = value_norm_case(norm, 5);
            for _ in 0..30 {
                t.update(&rollout, &mut rng).unwrap();
            }
            errors.push(v_tot_error(&t, &rollout, &last).1);
            let stats = t
                .model
                .vs
                .variables()
                .get("team_norm.stats")
                .map(|s| s.requires_grad());
            assert_eq!(
                stats,
                norm.then_some(false),
                "a variable of the model, not a weight"
            );
            let optimised: Vec<String> = t.model.optimisers[0]
                .1
                .state_tensors("opt.main")
                .into_iter()
                .map(|(name, _)| name)
                .collect();
            assert!(
                optimised.iter().any(|n| n.contains("v_tot.out")),
                "{optimised:?}"
            );
            assert!(
                !optimised.iter().any(|n| n.contains("team_norm")),
                "{optimised:?}"
            );
            if norm {
                // A checkpoint carries the statistics: a fresh learner restored from it has
                // the same mean and std (a resumed run goes on with them).
                use crate::learn::checkpoint;
                let dir = tempfile::tempdir().unwrap();
                let path = dir.path().join("last.ckpt");
                let meta = checkpoint::CheckpointMeta {
                    format_version: checkpoint::FORMAT_VERSION,
                    config_toml: t.config.to_toml_string(),
                    obs_size: 3,
                    iteration: 30,
                    counters: Default::default(),
                    env_counters: Vec::new(),
                    rng: checkpoint::RngState::of(&rng),
                    update_rng: None,
                };
                checkpoint::save(&path, &t, &meta).unwrap();
                let (mut fresh, _, _) = value_norm_case(true, 5);
                let loaded = checkpoint::load(&path).unwrap();
                checkpoint::restore_into(&mut fresh, &loaded, &path).unwrap();
                let stats = |t: &Traco| t.nets.team.norm.as_ref().unwrap().mean_std();
                assert!(stats(&t).0 > 100.0, "{:?}", stats(&t));
                assert_eq!(stats(&fresh), stats(&t));
            }
        }
        let (raw, normalised) = (errors[0], errors[1]);
        assert!(
            normalised < 0.1 * raw,
            "mean |V_tot - target|: {normalised} normalised against {raw} raw"
        );
    }

    /// The first update, where the statistics jump from (0, 1) to the batch's (mean about
    /// 1,300, far beyond the value clip of 100): V_tot's value clip is centred on the
    /// network's own outputs, so the update (30 epochs) moves them towards the standardised
    /// targets: loss 0.88 -> 0.51. Centred on the old outputs re-expressed in the new units,
    /// the clipped terms pinned the loss to a band away from the network: 0.88 -> 2.12.
    #[test]
    fn the_first_normalised_update_moves_v_tot_towards_the_targets() {
        let (mut t, rollout, last) = value_norm_case(true, 30);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let states: Vec<&AgentState> = rollout.steps().map(|s| &s.state).collect();
        let domain = t.domain_pool(&states, None);
        let outputs = |t: &Traco| {
            let team = &t.nets.team;
            to_vec(&tch::no_grad(|| {
                team.v_tot(&team.features(&t.obs(&states), &domain))
            }))
        };
        let before = outputs(&t);
        t.update(&rollout, &mut rng).unwrap();
        let after = outputs(&t);
        // The targets in the new output units (V_tot(final)'s share is small: 0.99^40 of it
        // at most, and it is of the targets' own scale).
        let (v, _) = v_tot_error(&t, &rollout, &last);
        let targets: Vec<f32> = (0..v.len())
            .map(|k| 80.0 * (1.0 - 0.99f32.powi(40 - k as i32)) / 0.01)
            .collect();
        let targets = t.nets.team.to_output_units(&targets);
        let mse = |out: &[f32]| {
            out.iter()
                .zip(&targets)
                .map(|(o, z)| (o - z).powi(2))
                .sum::<f32>()
                / out.len() as f32
        };
        assert!(
            mse(&after) < 0.9 * mse(&before),
            "standardised V_tot loss {} -> {}",
            mse(&before),
            mse(&after)
        );
    }

    /// `traco.order_ascent_in_reward_units`: with value normalisation eq. 12's weight is the
    /// coefficient times the returns' std, and the coordinator comes out of the update
    /// different; without normalisation the option changes nothing, bit for bit.
    #[test]
    fn the_ascent_in_reward_units_weights_eq_12_by_the_returns_std() {
        // Every learner starts from these weights: tch's generator is global, so another
        // test drawing from it between a case's `manual_seed` and its initialisation
        // would give the learners different weights (seen: a returns' std off by 3e-5).
        let (template, _, _) = value_norm_case(true, 2);
        let after_update = |norm: bool, reward_units: bool| {
            let (mut t, mut rollout, _) = value_norm_case(norm, 2);
            t.model.vs.copy(&template.model.vs).unwrap();
            t.config.traco.order_ascent_in_reward_units = reward_units;
            // Orders issued from each step's state (the case's steps act on the null order,
            // through which no gradient reaches the coordinator), and a clip range wide
            // enough that every sample's ratio (its recorded log-prob is a placeholder 0) is
            // inside it, where eq. 12 acts.
            t.config.ppo.clip = 1e6;
            for step in rollout.trajectories[0].steps.iter_mut() {
                step.context.source = Some(Arc::new(step.state.clone()));
            }
            t.update(&rollout, &mut ChaCha8Rng::seed_from_u64(0))
                .unwrap();
            let mut coordinator: Vec<(String, Tensor)> = t
                .model
                .vs
                .variables()
                .into_iter()
                .filter(|(name, _)| name.starts_with("coordinator"))
                .collect();
            coordinator.sort_by(|a, b| a.0.cmp(&b.0));
            let weights: Vec<f32> = coordinator
                .iter()
                .flat_map(|(_, v)| to_vec(&v.flatten(0, -1)))
                .collect();
            (t.order_ascent_weight(), t.nets.team.output_scale(), weights)
        };
        let coef = crate::learn::config::TracoConfig::default().order_ascent_coef;
        let (standardised, std, flag_off) = after_update(true, false);
        let (in_rewards, std_again, flag_on) = after_update(true, true);
        assert_eq!(std, std_again);
        assert!(std > 100.0, "returns' std {std}");
        assert_eq!(standardised, coef);
        assert!(
            (in_rewards - coef * std).abs() < 1e-9 * in_rewards,
            "{in_rewards}"
        );
        let moved = flag_off
            .iter()
            .zip(&flag_on)
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            moved > 0,
            "the coordinator's weights ignore the ascent's scale"
        );
        let (raw, one, raw_flag_off) = after_update(false, false);
        let (raw_again, _, raw_flag_on) = after_update(false, true);
        assert_eq!((raw, raw_again, one), (coef, coef, 1.0));
        assert_eq!(raw_flag_off, raw_flag_on);
    }

    /// A^D's sign where following the order helps the team: Q_tot rewards actions near the
    /// coordinated one; the taken action followed the order, the null order's action did
    /// not, so A^D > 0; an action that ignored the order scores below the null order.
    #[test]
    fn following_a_helpful_order_has_a_positive_counterfactual_advantage() {
        let coordinated = Tensor::of_slice(&[0.8f32, 0.0]).reshape(&[1, 2]);
        let q = |a: &Tensor| {
            -(a - &coordinated)
                .square()
                .sum_dim_intlist(&[1i64][..], false, Kind::Float)
        };
        let null = Tensor::of_slice(&[0.2f32, 0.0, 0.2, 0.0]).reshape(&[2, 2]);
        let taken = Tensor::of_slice(&[0.75f32, 0.0, -0.6, 0.0]).reshape(&[2, 2]);
        let ad = to_vec(&counterfactual_advantage(q, &q(&taken), &null));
        assert!(ad[0] > 0.0 && ad[1] < 0.0, "{ad:?}");
    }

    /// With `traco.caf_outcome = "domain-return"` A^D credits the outcome as it happened:
    /// it rises one for one with the domain's realised return and does not move when the
    /// taken action changes (Q_tot's action input is read only at the null order's action);
    /// with the paper's form it reads Q_tot at the taken action, so it moves with it.
    #[test]
    fn the_domain_return_counterfactual_credits_the_realised_outcome() {
        // Standardised team targets with statistics far from (0, 1), so that reward units
        // and the network's outputs differ.
        let mut t = small_with(11, |c| c.traco.team_value_norm = true);
        t.nets
            .team
            .norm
            .as_mut()
            .unwrap()
            .update(&[50.0, 400.0, -120.0, 900.0]);
        assert!(t.nets.team.output_scale() > 10.0);
        let states: Vec<AgentState> = (0..3)
            .map(|k| state(vec![0.2 * k as f32, 0.5, 0.3], 2))
            .collect();
        let refs: Vec<&AgentState> = states.iter().collect();
        let obs = t.obs(&refs);
        let domain = t.domain_pool(&refs, None);
        let features = tch::no_grad(|| t.nets.team.features(&obs, &domain));
        let taken = Tensor::of_slice(&[0.5f32, -0.2, -0.7, 0.9, 0.1, 0.1]).reshape(&[3, 2]);
        let swerved = -&taken;
        let ret = [3.0, -1.0, 10.0];
        let v_tot = [1.0f32, 2.0, -4.0];
        let ad = |t: &Traco, a: &Tensor, ret: &[f32]| {
            to_vec(&t.counterfactual(&features, &domain, &obs, a, ret, &v_tot).0)
        };

        t.config.traco.caf_outcome = CafOutcome::DomainReturn;
        let base = ad(&t, &taken, &ret);
        // A^D = G_tot - Q_tot(s, clip(mu(o, z^-))), both in reward units.
        let q_of_null = |t: &Traco| {
            let null_action = t
                .nets
                .actor
                .mean(&Tensor::cat(&[obs.shallow_clone(), t.null_orders(&obs)], 1))
                .clamp(-1.0, 1.0);
            to_vec(&tch::no_grad(|| {
                t.nets
                    .team
                    .to_reward_units(&t.nets.team.q_tot(&features, &null_action, &domain))
            }))
        };
        let q_null = q_of_null(&t);
        for (k, (a, (g, q))) in base.iter().zip(ret.iter().zip(&q_null)).enumerate() {
            assert!(
                (a - (g - q)).abs() < 1e-4,
                "step {k}: {a} against {g} - {q}"
            );
        }
        // The empty-domain null order: the baseline is Q_tot of the action under the
        // coordinator's order for the agent alone, another baseline than the zero order's.
        t.config.traco.null_order = NullOrder::EmptyDomain;
        let empty = ad(&t, &taken, &ret);
        for (k, (a, (g, q))) in empty.iter().zip(ret.iter().zip(&q_of_null(&t))).enumerate() {
            assert!(
                (a - (g - q)).abs() < 1e-4,
                "step {k}, empty domain: {a} against {g} - {q}"
            );
        }
        assert_ne!(empty, base);
        t.config.traco.null_order = NullOrder::Zero;
        assert_eq!(base, ad(&t, &swerved, &ret));
        let raised = ad(&t, &taken, &[3.0, 1.5, 10.0]);
        assert!(
            (raised[1] - base[1] - 2.5).abs() < 1e-5,
            "{base:?} -> {raised:?}"
        );
        assert_eq!((raised[0], raised[2]), (base[0], base[2]));

        // The ablation without the counterfactual: A^D = G_tot - V_tot exactly.
        t.config.traco.caf_baseline = CafBaseline::VTot;
        let plain = ad(&t, &taken, &ret);
        assert_eq!(plain, vec![2.0, -3.0, 14.0]);
        assert_eq!(plain, ad(&t, &swerved, &ret));
        t.config.traco.caf_baseline = CafBaseline::NullOrder;

        t.config.traco.caf_outcome = CafOutcome::QTot;
        let paper = ad(&t, &taken, &ret);
        assert_eq!(paper, ad(&t, &taken, &[0.0; 3]));
        assert_ne!(paper, ad(&t, &swerved, &ret));
    }

    /// Order dropout: with `null_order_prob` 1 every order issued in training is the null
    /// order (z = 0, no source), so a(z^-) is an action the actor trains on; in
    /// deterministic acting, and with the probability 0, no order is null.
    #[test]
    fn order_dropout_issues_null_orders_in_training_only() {
        let (ids, states) = crowd(5);
        let views: Vec<(&AgentId, &AgentState)> = ids.iter().zip(&states).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for (p, mode, expect_null) in [
            (0.999, ActMode::Sample, true),
            (0.999, ActMode::Deterministic, false),
            (0.0, ActMode::Sample, false),
        ] {
            let mut t = small(1);
            t.config.traco.null_order_prob = p;
            let d = t.act(&views, mode, &mut rng).unwrap();
            for x in &d {
                let null = x.context.source.is_none();
                assert_eq!(null, expect_null, "p {p}, {mode:?}");
                if null {
                    assert!(x.context.extra.iter().all(|&v| v == 0.0));
                }
            }
        }
    }

    /// The empty-domain null order is the order the coordinator issues to a lone agent with
    /// the same observation: what the actor acts on whenever no agent is within the radius,
    /// so a(z^-) is on its training distribution without dropout. It is not zero.
    #[test]
    fn the_empty_domain_null_order_is_a_lone_agents_order() {
        let t = small_with(11, |c| c.traco.null_order = NullOrder::EmptyDomain);
        let crowded: Vec<AgentState> = (0..3)
            .map(|k| state(vec![0.2 * k as f32, 0.4, -0.3], k + 1))
            .collect();
        let lone: Vec<AgentState> = crowded
            .iter()
            .map(|s| AgentState {
                obs: s.obs.clone(),
                neighbours: Vec::new(),
            })
            .collect();
        let crowded_refs: Vec<&AgentState> = crowded.iter().collect();
        let lone_refs: Vec<&AgentState> = lone.iter().collect();
        let obs = t.obs(&crowded_refs);
        let null = t.null_orders(&obs);
        let issued_alone = tch::no_grad(|| {
            t.nets
                .coordinator
                .orders(&t.obs(&lone_refs), &t.neighbour_table(&lone_refs))
        });
        let issued_crowded = tch::no_grad(|| {
            t.nets
                .coordinator
                .orders(&obs, &t.neighbour_table(&crowded_refs))
        });
        assert!(f64::from((&null - &issued_alone).abs().max()) < 1e-6);
        assert!(f64::from(null.abs().max()) > 1e-3, "not the zero order");
        assert!(
            f64::from((&null - &issued_crowded).abs().max()) > 1e-4,
            "the neighbours change the order, the null order does not see them"
        );
        let zero = small_with(11, |_| {}).null_orders(&obs);
        assert_eq!(f64::from(zero.abs().max()), 0.0);
    }

    /// With the empty-domain null order a dropped order is that order, and its source is the
    /// agent's state without neighbours, so the update recomputes the same order (with
    /// gradient) instead of treating it as 0; the orders not dropped are the coordinator's
    /// orders for the full domains. Half the orders are dropped, so both kinds are checked
    /// row by row.
    #[test]
    fn dropout_with_the_empty_domain_null_order_recomputes_it_from_a_lone_state() {
        let (ids, states) = crowd(8);
        let views: Vec<(&AgentId, &AgentState)> = ids.iter().zip(&states).collect();
        let mut t = small_with(11, |c| {
            c.traco.null_order = NullOrder::EmptyDomain;
            c.traco.null_order_prob = 0.5;
        });
        let refs: Vec<&AgentState> = states.iter().collect();
        let obs = t.obs(&refs);
        let null = to_vec(&t.null_orders(&obs));
        let full = to_vec(&tch::no_grad(|| {
            t.nets.coordinator.orders(&obs, &t.neighbour_table(&refs))
        }));
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let d = t.act(&views, ActMode::Sample, &mut rng).unwrap();
        let dz = t.config.traco.order_dim;
        let close = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6);
        let mut kinds = [0, 0];
        for (k, x) in d.iter().enumerate() {
            let source = x.context.source.as_deref().expect("a source state");
            assert_eq!(source.obs, states[k].obs);
            let row = k * dz..(k + 1) * dz;
            if source.neighbours.is_empty() {
                kinds[0] += 1;
                assert!(
                    close(&x.context.extra, &null[row]),
                    "agent {k}: not its null order"
                );
            } else {
                kinds[1] += 1;
                assert!(
                    close(&x.context.extra, &full[row]),
                    "agent {k}: not its order"
                );
            }
            let recomputed = tch::no_grad(|| {
                t.nets
                    .coordinator
                    .orders(&t.obs(&[source]), &t.neighbour_table(&[source]))
            });
            assert!(
                close(&x.context.extra, &to_vec(&recomputed)),
                "agent {k}: the update would recompute another order"
            );
        }
        assert!(kinds[0] > 0 && kinds[1] > 0, "dropped and kept: {kinds:?}");
    }

    /// A lone agent in a batch whose table has slots (its own all masked) gets the
    /// empty-domain null order: padding has exactly zero weight, so "no neighbours" means
    /// the same inside a crowded batch as in an empty table.
    #[test]
    fn a_lone_agent_among_crowded_ones_gets_the_empty_domain_order() {
        let t = small_with(11, |c| c.traco.null_order = NullOrder::EmptyDomain);
        let states = [
            state(vec![0.3, 0.2, 0.1], 3),
            state(vec![0.5, -0.4, 0.7], 0),
            state(vec![0.1, 0.4, 0.2], 2),
        ];
        let refs: Vec<&AgentState> = states.iter().collect();
        let table = t.neighbour_table(&refs);
        assert_eq!(table.index.size()[1], 3, "the table has slots");
        let obs = t.obs(&refs);
        let issued = to_vec(&tch::no_grad(|| t.nets.coordinator.orders(&obs, &table)));
        let null = to_vec(&t.null_orders(&obs));
        let dz = t.config.traco.order_dim;
        for (a, b) in issued[dz..2 * dz].iter().zip(&null[dz..2 * dz]) {
            assert!((a - b).abs() < 1e-6, "{a} against {b}");
        }
    }

    /// The pool summed from the states equals the masked mean of the padded tokens.
    #[test]
    fn the_domain_pool_from_states_equals_the_padded_one() {
        let t = small(1);
        let a = state(vec![0.3, 0.2, 0.1], 3);
        let mut b = state(vec![0.1, 0.4, 0.2], 2);
        b.neighbours[1].distance = 50.0; // outside the radius: not pooled
        let none = state(vec![0.5, 0.5, 0.5], 0);
        let states = [&a, &b, &none];
        let acts: Vec<Vec<[f32; 2]>> = vec![
            vec![[0.1, 0.2], [0.3, -0.4], [0.5, 0.6]],
            vec![[0.7, 0.8], [0.9, 1.0]],
            vec![],
        ];
        let act_refs: Vec<&[[f32; 2]]> = acts.iter().map(|v| v.as_slice()).collect();
        let dense = DomainPool::of(&t.neighbourhoods(&states, Some(&act_refs)));
        let direct = t.domain_pool(&states, Some(&act_refs));
        for (x, y) in [
            (&dense.tokens, &direct.tokens),
            (&dense.actions, &direct.actions),
            (&dense.count, &direct.count),
        ] {
            assert!(
                (x - y).abs().max().double_value(&[]) < 1e-6,
                "{x:?} vs {y:?}"
            );
        }
        assert!(
            (direct.count.double_value(&[1, 0]) * 16.0 - 1.0).abs() < 1e-6,
            "one neighbour kept"
        );
    }

    /// `traco.coordinator_hidden` and `traco.team_hidden` size the order MLP and the team
    /// trunk (and so the Q head's input), and leave the actor and the critic at
    /// `network.hidden`; unset, all four use `network.hidden`.
    #[test]
    fn the_coordinator_and_the_team_critic_take_their_own_widths() {
        let shapes = |coordinator: Option<Vec<i64>>, team: Option<Vec<i64>>| {
            let mut c = LearnConfig {
                algorithm: AlgorithmName::Traco,
                ..Default::default()
            };
            c.network.hidden = vec![24, 20];
            c.traco.coordinator_hidden = coordinator;
            c.traco.team_hidden = team;
            let t = Traco::new(&c.resolve().unwrap(), 3).unwrap();
            let vars = t.model.vs.variables();
            let shape = |name: &str| match vars.get(name) {
                Some(v) => v.size(),
                None => panic!("no {name} in {:?}", vars.keys().collect::<Vec<_>>()),
            };
            [
                "coordinator.order.layer0.weight",
                "coordinator.order.out.weight",
                "v_tot.trunk.layer0.weight",
                "v_tot.out.weight",
                "q_tot.layer0.weight",
                "actor.mean.layer0.weight",
                "critic.layer1.weight",
            ]
            .map(shape)
        };
        let d = 3 + 64; // observation + attention context
        let token = token_size(3) as i64;
        assert_eq!(
            shapes(None, None),
            [
                vec![24, d],
                vec![8, 20],
                vec![24, 3 + token + 1],
                vec![1, 20],
                vec![64, 20 + 4],
                vec![24, 3 + 8],
                vec![20, 24],
            ]
        );
        assert_eq!(
            shapes(Some(vec![6]), Some(vec![5, 4])),
            [
                vec![6, d],
                vec![8, 6],
                vec![5, 3 + token + 1],
                vec![1, 4],
                vec![64, 4 + 4],
                vec![24, 3 + 8],
                vec![20, 24],
            ]
        );
        let mut bad = LearnConfig::default();
        bad.traco.team_hidden = Some(vec![]);
        let err = bad.resolve().unwrap_err().to_string();
        assert!(err.contains("traco.team_hidden"), "{err}");
    }

    /// The dueling Q_tot is V_tot (without gradient) plus the same head: Q_tot's loss does
    /// not move V_tot's output layer, and A^D = Q_tot(taken) - Q_tot(null) is the head's
    /// difference, so V_tot cancels from it.
    #[test]
    fn the_dueling_q_tot_is_v_tot_plus_the_head_and_its_loss_leaves_v_tot_alone() {
        let mut t = small_with(5, |c| c.traco.q_dueling = true);
        let states = [state(vec![0.2, 0.4, 0.6], 2), state(vec![0.9, 0.1, 0.3], 0)];
        let refs: Vec<&AgentState> = states.iter().collect();
        let obs = t.obs(&refs);
        let domain = t.domain_pool(&refs, None);
        let taken = Tensor::of_slice(&[0.5f32, -0.2, -0.7, 0.9]).reshape(&[2, 2]);
        let null = Tensor::zeros(&[2, 2], (Kind::Float, Device::Cpu));
        let team = &mut t.nets.team;
        let h = team.features(&obs, &domain);
        let v = to_vec(&team.v_tot(&h));
        let dueling = to_vec(&team.q_tot(&h, &taken, &domain));
        let ad_dueling = to_vec(&counterfactual_advantage(
            |a: &Tensor| team.q_tot(&h, a, &domain),
            &team.q_tot(&h, &taken, &domain),
            &null,
        ));
        team.dueling = false;
        let plain = to_vec(&team.q_tot(&h, &taken, &domain));
        let ad_plain = to_vec(&counterfactual_advantage(
            |a: &Tensor| team.q_tot(&h, a, &domain),
            &team.q_tot(&h, &taken, &domain),
            &null,
        ));
        for i in 0..2 {
            assert!(
                (dueling[i] - plain[i] - v[i]).abs() < 1e-5,
                "{dueling:?} {plain:?} {v:?}"
            );
            assert!(
                (ad_dueling[i] - ad_plain[i]).abs() < 1e-5,
                "{ad_dueling:?} {ad_plain:?}"
            );
        }
        team.dueling = true;
        let q = team.q_tot(&team.features(&obs, &domain), &taken, &domain);
        (q - 1.0).square().sum(Kind::Float).backward();
        let vars = t.model.vs.variables();
        let grad_norm = |name: &str| {
            let g = vars[name].grad();
            if g.defined() {
                g.abs().sum(Kind::Float).double_value(&[])
            } else {
                0.0
            }
        };
        assert_eq!(grad_norm("v_tot.out.weight"), 0.0);
        assert!(grad_norm("q_tot.out.weight") > 0.0);
        assert!(
            grad_norm("v_tot.trunk.out.weight") > 0.0,
            "the trunk learns through the head"
        );
    }

    #[test]
    fn the_ablation_has_no_counterfactual_term() {
        let mut c = LearnConfig {
            algorithm: AlgorithmName::TracoNocaf,
            ..Default::default()
        };
        c.traco.alpha = 0.7;
        let t = Traco::new(&c.resolve().unwrap(), 3).unwrap();
        assert!(!t.caf_enabled());
        assert_eq!(t.name(), AlgorithmName::TracoNocaf);
    }
}
