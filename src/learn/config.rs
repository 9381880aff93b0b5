//! The learner's TOML config: serde structs with defaults (CoPO's public reference settings,
//! `../shared/reference/SCENARIOS.md`) and a [`LearnConfig::resolve`] step that validates.
//!
//! Every section may be omitted; unknown keys are an error (a typo must not silently fall
//! back to a default).
//!
//! ```
//! use traco_sumo::learn::{LearnConfig, AlgorithmName};
//! let c = LearnConfig::from_toml_str("algorithm = \"traco\"\n[traco]\norder_dim = 4\n").unwrap();
//! assert_eq!(c.algorithm, AlgorithmName::Traco);
//! assert_eq!(c.traco.order_dim, 4);
//! assert_eq!(c.ppo.minibatch, 512);
//! ```

use serde::{Deserialize, Serialize};

use super::LearnError;

/// The five algorithms, by the names the CLI and the configs use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum AlgorithmName {
    /// Independent PPO: own reward, critic on own observation.
    #[default]
    Ippo,
    /// Mean-field critic PPO.
    Mfpo,
    /// Coordinated policy optimisation (local coordination factor).
    Copo,
    /// TraCo: traffic coordinator + counterfactual advantage.
    Traco,
    /// TraCo without the counterfactual advantage (alpha = 0), the paper's ablation.
    TracoNocaf,
}

impl AlgorithmName {
    /// All five, in the order the README lists them.
    pub const ALL: [AlgorithmName; 5] = [
        AlgorithmName::Ippo,
        AlgorithmName::Mfpo,
        AlgorithmName::Copo,
        AlgorithmName::Traco,
        AlgorithmName::TracoNocaf,
    ];

    /// The config / CLI spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            AlgorithmName::Ippo => "ippo",
            AlgorithmName::Mfpo => "mfpo",
            AlgorithmName::Copo => "copo",
            AlgorithmName::Traco => "traco",
            AlgorithmName::TracoNocaf => "traco-nocaf",
        }
    }
}

impl std::fmt::Display for AlgorithmName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for AlgorithmName {
    type Err = LearnError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|a| a.as_str() == s)
            .ok_or_else(|| {
                LearnError::Config(format!(
                    "unknown algorithm {s:?}; expected one of ippo, mfpo, copo, traco, traco-nocaf"
                ))
            })
    }
}

/// The whole learner config (`[learn]` in a run's TOML, or a file of its own).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearnConfig {
    /// Which algorithm to train: `ippo`, `mfpo`, `copo`, `traco` or `traco-nocaf`.
    pub algorithm: AlgorithmName,
    /// Seed of the network initialisation, action sampling, minibatch shuffling and of the
    /// environment's episode seeds (episode n is reset with `seed + n`).
    pub seed: u64,
    /// libtorch intra-op threads (the machine has 2 cores shared with SUMO); 0 keeps
    /// libtorch's default.
    pub torch_threads: i32,
    /// Collect the next batch while the learner updates on this one, on two threads, so
    /// that both cores work (docs/learners.md "Overlapped sampling"): batch n + 1 is
    /// collected with the weights before update n (one iteration of policy lag; PPO's
    /// ratio uses the recorded behaviour log-probs). `false`: collect, then update, one
    /// after the other, with no policy lag. Both modes are deterministic and resume
    /// exactly (a resume drops the batch in flight).
    pub overlap: bool,
    /// PPO core settings.
    pub ppo: PpoConfig,
    /// Sizes of the actor and critic networks.
    pub network: NetworkConfig,
    /// Which other agents count as an agent's neighbourhood.
    pub neighbourhood: NeighbourhoodConfig,
    /// Mean-field PPO settings.
    pub mfpo: MfpoConfig,
    /// CoPO settings.
    pub copo: CopoConfig,
    /// TraCo settings (also used by `traco-nocaf`).
    pub traco: TracoConfig,
}

impl Default for LearnConfig {
    fn default() -> Self {
        Self {
            algorithm: AlgorithmName::Ippo,
            seed: 0,
            torch_threads: 1,
            overlap: true,
            ppo: PpoConfig::default(),
            network: NetworkConfig::default(),
            neighbourhood: NeighbourhoodConfig::default(),
            mfpo: MfpoConfig::default(),
            copo: CopoConfig::default(),
            traco: TracoConfig::default(),
        }
    }
}

/// What `ppo.train_batch` counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BatchUnit {
    /// Environment steps (summed over the envs side by side), as RLlib's
    /// `count_steps_by = env_steps`: one update holds every agent's transitions of those
    /// steps, however many agents live.
    #[default]
    EnvSteps,
    /// Agent-steps (each living agent's step counts once); the collector still stops on a
    /// whole environment step, so a batch may hold up to one step's agents more.
    AgentSteps,
}

/// PPO core settings. Defaults are CoPO's reference runs (RLlib's PPO with CoPO's torch
/// IPPO config, `../shared/reference/SCENARIOS.md`) unless a comment says otherwise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Steps collected per training iteration, in `batch_unit` (CoPO: 2000 environment
    /// steps, `train_batch_size`).
    pub train_batch: usize,
    /// What `train_batch` counts: `env-steps` (CoPO, RLlib's `count_steps_by`) or
    /// `agent-steps`.
    pub batch_unit: BatchUnit,
    /// Agent-steps per minibatch (CoPO: 512, `sgd_minibatch_size`); each epoch cuts the
    /// batch into `round(n / minibatch)` equal slices.
    pub minibatch: usize,
    /// Passes over the batch per iteration (CoPO: 5, `num_sgd_iter`).
    pub epochs: usize,
    /// Adam learning rate of the actor, critics and coordinator (CoPO: 3e-4, constant).
    pub learning_rate: f64,
    /// Adam epsilon (CleanRL: 1e-5).
    pub adam_eps: f64,
    /// Discount factor gamma (CoPO: 0.99).
    pub gamma: f64,
    /// GAE lambda (CoPO: 0.95).
    pub gae_lambda: f64,
    /// Surrogate clip epsilon (CoPO: 0.2).
    pub clip: f64,
    /// Value-loss clip around the old value prediction, the "old" clipped loss; 0 turns it
    /// off (CoPO: `vf_clip_param` 100).
    pub value_clip: f64,
    /// Weight of the critic losses (squared errors) in the total loss (RLlib:
    /// `vf_loss_coeff` 1.0).
    pub value_coef: f64,
    /// Weight of the entropy bonus (RLlib: `entropy_coeff` 0).
    pub entropy_coef: f64,
    /// Gradient-norm clip, applied per network (actor, each critic, coordinator); 0 turns
    /// it off (RLlib: `grad_clip` None).
    pub max_grad_norm: f64,
    /// Standardise advantages per minibatch (RLlib does it per batch; CleanRL per minibatch).
    pub normalise_advantages: bool,
    /// Initial coefficient of the adaptive KL penalty `kl_coeff x KL(old || new)`; 0 turns
    /// the penalty off (RLlib: 0.2).
    pub kl_coeff: f64,
    /// The KL the penalty aims at: after an update the coefficient is x1.5 when the mean KL
    /// exceeded 2 x target, x0.5 when it was under target / 2 (RLlib: `kl_target` 0.01).
    pub kl_target: f64,
    /// Stop an update's epochs early when the approximate KL exceeds this; 0 turns it off
    /// (RLlib has no such stop; CleanRL's `target_kl`).
    pub target_kl: f64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            train_batch: 2000,
            batch_unit: BatchUnit::EnvSteps,
            minibatch: 512,
            epochs: 5,
            learning_rate: 3e-4,
            adam_eps: 1e-5,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip: 0.2,
            value_clip: 100.0,
            value_coef: 1.0,
            entropy_coef: 0.0,
            max_grad_norm: 0.0,
            normalise_advantages: true,
            kl_coeff: 0.2,
            kl_target: 0.01,
            target_kl: 0.0,
        }
    }
}

/// Network sizes shared by all algorithms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetworkConfig {
    /// Hidden layer widths of the actor and of every critic, tanh. [64, 64]: on the
    /// intersection IPPO learned as well as with CoPO's [256, 256] (and [128, 128]) in 100k
    /// steps over 2 seeds, and trains 2.5x faster (TraCo 2x): docs/results.md, "widths".
    /// configs/tollgate.toml sets [256, 256], where TraCo gains from the width.
    pub hidden: Vec<i64>,
    /// Initial value of the state-independent log standard deviation of the Gaussian
    /// policy (-0.5: std 0.61, so few samples of a zero mean leave [-1, 1]).
    pub init_log_std: f64,
}

impl Default for NetworkConfig {
    fn default() -> Self {
        Self {
            hidden: vec![64, 64],
            init_log_std: -0.5,
        }
    }
}

/// The neighbourhood used by MFPO, CoPO and TraCo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NeighbourhoodConfig {
    /// Radius in metres of an agent's neighbourhood (the paper's domain: 40 m). Neighbours
    /// the environment reports farther away are ignored.
    pub radius: f32,
    /// At most this many neighbours (the nearest) are fed to the networks; tensors are
    /// padded to this size and masked. 16: on the intersection 48% of agent-steps have
    /// more than 8 agents within 40 m and 1% more than 16 (an IPPO episode's FCD trace).
    pub max_neighbours: usize,
}

impl Default for NeighbourhoodConfig {
    fn default() -> Self {
        Self {
            radius: 40.0,
            max_neighbours: 16,
        }
    }
}

/// Mean-field PPO.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MfpoConfig {
    /// Neighbours within this distance (metres) enter the mean field (reference: 10 m).
    pub mean_field_radius: f32,
}

impl Default for MfpoConfig {
    fn default() -> Self {
        Self {
            mean_field_radius: 10.0,
        }
    }
}

/// CoPO (Peng et al. 2021).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CopoConfig {
    /// Initial mean of the LCF distribution N(mu, sigma) (reference: 0).
    pub lcf_init_mean: f64,
    /// Initial standard deviation of the LCF distribution (reference: 0.1).
    pub lcf_init_std: f64,
    /// Adam learning rate of mu and sigma (reference: 1e-4).
    pub meta_learning_rate: f64,
    /// Meta-gradient steps on mu and sigma per training iteration (reference: 5).
    pub meta_iterations: usize,
    /// Discount of the global critic (reference: 1).
    pub global_gamma: f64,
}

impl Default for CopoConfig {
    fn default() -> Self {
        Self {
            lcf_init_mean: 0.0,
            lcf_init_std: 0.1,
            meta_learning_rate: 1e-4,
            meta_iterations: 5,
            global_gamma: 1.0,
        }
    }
}

/// TraCo. The paper gives none of these sizes; see README "Learners" for the reasons.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TracoConfig {
    /// Order dimension d_z (z_i in R^{d_z}, tanh-bounded to (-1, 1)).
    pub order_dim: usize,
    /// Cross-attention heads.
    pub heads: usize,
    /// Width of the attention's queries, keys and values (divisible by `heads`).
    pub attention_dim: i64,
    /// Weight alpha of the counterfactual advantage, A = A^s + alpha A^D (eq. 6); forced to 0
    /// for `traco-nocaf`.
    pub alpha: f64,
    /// Order re-issue interval k in steps: an order is held for k steps (Table 1: 1..8).
    pub order_interval: usize,
    /// Weight of the coordinator's Q_tot ascent along dQ_tot/dz (eq. 12) in the loss; it
    /// acts only on samples whose PPO ratio is inside the clip range.
    pub order_ascent_coef: f64,
    /// Order dropout: the probability that an order issued in training is the null order
    /// (`null_order`; z = 0 by default), so that the actor learns to act on its own
    /// observation and a(z^-) in eq. (5) is an action of the trained policy (the paper is
    /// silent; 0 turns it off).
    pub null_order_prob: f64,
    /// Hidden widths of Q_tot's head on the team critic's shared trunk (V_tot and Q_tot
    /// share the trunk over the domain; the head takes [trunk features, a_i, mean a_-i]).
    pub q_head_hidden: Vec<i64>,
    /// Hidden widths of the coordinator's order MLP; unset means `network.hidden`. The
    /// coordinator and the team critic can be narrower than the actor: their weights, not
    /// the actor's, are what makes TraCo's update cost more than IPPO's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coordinator_hidden: Option<Vec<i64>>,
    /// Hidden widths of the team critic's trunk (V_tot and Q_tot's shared features; its
    /// last width is the features' width); unset means `network.hidden`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub team_hidden: Option<Vec<i64>>,
    /// Q_tot as V_tot plus an action head (a dueling form): Q_tot = stop_grad(V_tot(s_i)) +
    /// MLP_q([h, a_i, mean a_-i]), so the head fits r_tot + gamma V_tot(s') - V_tot(s_i), the
    /// part the actions can change, instead of the whole domain value; A^D and dQ/dz are
    /// the head's alone (V_tot cancels). Off (the default): Q_tot is the head alone.
    #[serde(skip_serializing_if = "is_false")]
    pub q_dueling: bool,
    /// V_tot and Q_tot learn their targets standardised by running statistics (MAPPO's
    /// value normalisation, `learn::value_norm`); their outputs are mapped back to reward
    /// units for the returns, A^D and the logs. The domain return sums the rewards of the
    /// agent and up to 16 neighbours, a scale Adam's step needs thousands of updates to
    /// reach. Eq. 12 then ascends the standardised Q_tot, so `order_ascent_coef` acts on a
    /// gradient divided by the returns' std (unless `order_ascent_in_reward_units`). Off:
    /// raw targets.
    #[serde(skip_serializing_if = "is_false")]
    pub team_value_norm: bool,
    /// With `team_value_norm`, eq. 12 ascends Q_tot in reward units (the standardised
    /// Q_tot's gradient times the returns' std), as it does without normalisation: Adam
    /// normalises each weight's step, so the ascent's share of the coordinator's gradient,
    /// next to the PPO loss's through z, is what this scale sets. Off: the standardised
    /// Q_tot (a gradient divided by the returns' std). No effect without `team_value_norm`.
    #[serde(skip_serializing_if = "is_false")]
    pub order_ascent_in_reward_units: bool,
    /// What A^D (eq. 5) takes as the domain's outcome with the order, against Q_tot of the
    /// null order's action: `q-tot` (the paper's form, Q_tot of the taken action) or
    /// `domain-return` (the domain's realised lambda-return, the V_tot target).
    #[serde(skip_serializing_if = "CafOutcome::is_default")]
    pub caf_outcome: CafOutcome,
    /// What A^D subtracts from the outcome: `null-order` (eq. 5, Q_tot of the null order's
    /// action) or `v-tot` (V_tot of the state, no counterfactual: an ablation that leaves the
    /// domain's advantage without the counterfactual baseline).
    #[serde(skip_serializing_if = "CafBaseline::is_default")]
    pub caf_baseline: CafBaseline,
    /// What the null order z^- ("acting on its own observation") is: `zero` (z = 0, an input
    /// the actor sees only through order dropout) or `empty-domain` (the coordinator's order
    /// for the agent's own observation with no neighbours: an order the coordinator issues
    /// to every lone agent, so no dropout is needed for the actor to have seen such orders).
    /// Used by A^D's baseline and by dropout.
    #[serde(skip_serializing_if = "NullOrder::is_default")]
    pub null_order: NullOrder,
}

/// The null order z^- of eq. (5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum NullOrder {
    /// z^- = 0.
    #[default]
    Zero,
    /// z^- = f(o_i, empty domain): the coordinator's order when no agent is within the
    /// radius (its attention then reads only the learned empty slot).
    EmptyDomain,
}

impl NullOrder {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// The first term of the counterfactual advantage A^D = outcome - Q_tot(s_i, a_i^-, a_-i).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum CafOutcome {
    /// Q_tot(s_i, a_i, a_-i) of the action taken (eq. 5 with the sampled action).
    #[default]
    QTot,
    /// The domain's realised lambda-return G_tot from the step (V_tot's target, in reward
    /// units): the outcome as it happened, not as Q_tot reads it, so A^D's dependence on
    /// the sampled action does not rest on Q_tot's action input. Q_tot of the null order
    /// stays, as a baseline that does not depend on the sampled action.
    DomainReturn,
}

impl CafOutcome {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// The second term of A^D = outcome - baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum CafBaseline {
    /// Q_tot(s_i, a_i^-, a_-i), the null order's action (eq. 5): the counterfactual.
    #[default]
    NullOrder,
    /// V_tot(s_i), the domain's value whatever the agent does: not a counterfactual, so with
    /// `caf_outcome = "domain-return"` A^D is the domain's realised advantage G_tot - V_tot
    /// (a neighbourhood reward in the advantage); it measures what the counterfactual
    /// baseline adds.
    VTot,
}

impl CafBaseline {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

fn is_false(b: &bool) -> bool {
    !b
}

impl Default for TracoConfig {
    fn default() -> Self {
        Self {
            order_dim: 8,
            heads: 4,
            attention_dim: 64,
            alpha: 0.5,
            order_interval: 1,
            order_ascent_coef: 0.1,
            null_order_prob: 0.1,
            q_head_hidden: vec![64],
            coordinator_hidden: None,
            team_hidden: None,
            q_dueling: false,
            team_value_norm: false,
            order_ascent_in_reward_units: false,
            caf_outcome: CafOutcome::QTot,
            caf_baseline: CafBaseline::NullOrder,
            null_order: NullOrder::Zero,
        }
    }
}

fn check(ok: bool, msg: impl FnOnce() -> String) -> Result<(), LearnError> {
    if ok {
        Ok(())
    } else {
        Err(LearnError::Config(msg()))
    }
}

/// Hidden-layer widths: at least one layer, each of positive width.
fn check_widths(key: &str, widths: &[i64]) -> Result<(), LearnError> {
    check(!widths.is_empty() && widths.iter().all(|&h| h > 0), || {
        format!("{key} must be non-empty positive widths, got {widths:?}")
    })
}

impl LearnConfig {
    /// The hidden widths of TraCo's order MLP (`traco.coordinator_hidden`, else
    /// `network.hidden`).
    pub fn coordinator_hidden(&self) -> &[i64] {
        self.traco
            .coordinator_hidden
            .as_deref()
            .unwrap_or(&self.network.hidden)
    }

    /// The hidden widths of TraCo's team-critic trunk (`traco.team_hidden`, else
    /// `network.hidden`).
    pub fn team_hidden(&self) -> &[i64] {
        self.traco
            .team_hidden
            .as_deref()
            .unwrap_or(&self.network.hidden)
    }

    /// Parses a TOML text (then call [`LearnConfig::resolve`]).
    pub fn from_toml_str(text: &str) -> Result<Self, LearnError> {
        Ok(toml::from_str(text)?)
    }

    /// The config as TOML (saved beside each run and inside checkpoints).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a LearnConfig always serialises")
    }

    /// Validates every value and applies the algorithm's fixed settings
    /// (`traco-nocaf` gets alpha = 0).
    pub fn resolve(mut self) -> Result<Self, LearnError> {
        let p = &self.ppo;
        check(p.train_batch > 0, || "ppo.train_batch must be > 0".into())?;
        check(p.minibatch > 0, || "ppo.minibatch must be > 0".into())?;
        if p.batch_unit == BatchUnit::AgentSteps {
            check(p.minibatch <= p.train_batch, || {
                format!(
                    "ppo.minibatch must be in 1..=train_batch ({}) agent-steps, got {}",
                    p.train_batch, p.minibatch
                )
            })?;
        }
        check(p.epochs > 0, || "ppo.epochs must be > 0".into())?;
        check(p.learning_rate > 0.0 && p.learning_rate.is_finite(), || {
            format!("ppo.learning_rate must be > 0, got {}", p.learning_rate)
        })?;
        check(p.adam_eps > 0.0, || "ppo.adam_eps must be > 0".into())?;
        check(p.gamma > 0.0 && p.gamma <= 1.0, || {
            format!("ppo.gamma must be in (0, 1], got {}", p.gamma)
        })?;
        check((0.0..=1.0).contains(&p.gae_lambda), || {
            format!("ppo.gae_lambda must be in [0, 1], got {}", p.gae_lambda)
        })?;
        check(p.clip > 0.0 && p.clip < 1.0, || {
            format!("ppo.clip must be in (0, 1), got {}", p.clip)
        })?;
        for (key, v) in [
            ("ppo.value_clip", p.value_clip),
            ("ppo.value_coef", p.value_coef),
            ("ppo.entropy_coef", p.entropy_coef),
            ("ppo.max_grad_norm", p.max_grad_norm),
            ("ppo.target_kl", p.target_kl),
            ("ppo.kl_coeff", p.kl_coeff),
        ] {
            check(v >= 0.0 && v.is_finite(), || {
                format!("{key} must be >= 0, got {v}")
            })?;
        }
        check(p.kl_target > 0.0 && p.kl_target.is_finite(), || {
            format!("ppo.kl_target must be > 0, got {}", p.kl_target)
        })?;
        let n = &self.network;
        check_widths("network.hidden", &n.hidden)?;
        check((-5.0..=2.0).contains(&n.init_log_std), || {
            format!(
                "network.init_log_std must be in [-5, 2], got {}",
                n.init_log_std
            )
        })?;
        let nb = &self.neighbourhood;
        check(nb.radius > 0.0 && nb.radius.is_finite(), || {
            format!("neighbourhood.radius must be > 0, got {}", nb.radius)
        })?;
        check(nb.max_neighbours > 0, || {
            "neighbourhood.max_neighbours must be > 0".into()
        })?;
        check(
            self.mfpo.mean_field_radius > 0.0 && self.mfpo.mean_field_radius <= nb.radius,
            || {
                format!(
                    "mfpo.mean_field_radius must be in (0, neighbourhood.radius = {}], got {}",
                    nb.radius, self.mfpo.mean_field_radius
                )
            },
        )?;
        let c = &self.copo;
        check(c.lcf_init_std > 0.0, || {
            "copo.lcf_init_std must be > 0".into()
        })?;
        check((-1.0..=1.0).contains(&c.lcf_init_mean), || {
            "copo.lcf_init_mean must be in [-1, 1]".into()
        })?;
        check(c.meta_learning_rate > 0.0, || {
            "copo.meta_learning_rate must be > 0".into()
        })?;
        check(c.global_gamma > 0.0 && c.global_gamma <= 1.0, || {
            "copo.global_gamma must be in (0, 1]".into()
        })?;
        let t = &self.traco;
        check(t.order_dim > 0, || "traco.order_dim must be > 0".into())?;
        check(
            t.heads > 0 && t.attention_dim > 0 && t.attention_dim % t.heads as i64 == 0,
            || {
                format!(
                    "traco.attention_dim ({}) must be a positive multiple of traco.heads ({})",
                    t.attention_dim, t.heads
                )
            },
        )?;
        check(t.alpha >= 0.0 && t.alpha.is_finite(), || {
            "traco.alpha must be >= 0".into()
        })?;
        check(t.order_interval >= 1, || {
            "traco.order_interval must be >= 1".into()
        })?;
        check(t.order_ascent_coef >= 0.0, || {
            "traco.order_ascent_coef must be >= 0".into()
        })?;
        check(!t.order_ascent_in_reward_units || t.team_value_norm, || {
            "traco.order_ascent_in_reward_units needs traco.team_value_norm = true (without \
             it Q_tot is in reward units already)"
                .into()
        })?;
        check((0.0..1.0).contains(&t.null_order_prob), || {
            format!(
                "traco.null_order_prob must be in [0, 1), got {}",
                t.null_order_prob
            )
        })?;
        check(t.q_head_hidden.iter().all(|&h| h > 0), || {
            format!(
                "traco.q_head_hidden must be positive widths, got {:?}",
                t.q_head_hidden
            )
        })?;
        for (key, widths) in [
            ("traco.coordinator_hidden", &t.coordinator_hidden),
            ("traco.team_hidden", &t.team_hidden),
        ] {
            if let Some(w) = widths {
                check_widths(key, w)?;
            }
        }
        if self.algorithm == AlgorithmName::TracoNocaf {
            self.traco.alpha = 0.0;
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_reference_settings() {
        let c = LearnConfig::default().resolve().unwrap();
        assert_eq!(c.ppo.train_batch, 2000);
        assert_eq!(c.ppo.batch_unit, BatchUnit::EnvSteps);
        assert_eq!(c.ppo.kl_coeff, 0.2);
        assert_eq!(c.ppo.kl_target, 0.01);
        assert_eq!(c.ppo.value_clip, 100.0);
        assert_eq!(c.ppo.value_coef, 1.0);
        assert_eq!(c.ppo.max_grad_norm, 0.0);
        assert_eq!(c.ppo.minibatch, 512);
        assert_eq!(c.ppo.epochs, 5);
        assert_eq!(c.ppo.learning_rate, 3e-4);
        assert_eq!(c.ppo.gae_lambda, 0.95);
        assert_eq!(c.ppo.clip, 0.2);
        assert_eq!(c.ppo.gamma, 0.99);
        assert_eq!(c.copo.lcf_init_std, 0.1);
        assert_eq!(c.copo.meta_learning_rate, 1e-4);
        assert_eq!(c.mfpo.mean_field_radius, 10.0);
        assert_eq!(c.neighbourhood.radius, 40.0);
    }

    #[test]
    fn toml_round_trip_and_errors() {
        let c = LearnConfig {
            algorithm: AlgorithmName::TracoNocaf,
            ..Default::default()
        };
        let back = LearnConfig::from_toml_str(&c.to_toml_string()).unwrap();
        assert_eq!(back, c);
        assert_eq!(back.resolve().unwrap().traco.alpha, 0.0);
        assert!(matches!(
            LearnConfig::from_toml_str("[ppo]\nminibatc = 3\n"),
            Err(LearnError::ConfigParse(_))
        ));
        let bad =
            LearnConfig::from_toml_str("[ppo]\nminibatch = 4096\nbatch_unit = \"agent-steps\"\n")
                .unwrap();
        let err = bad.resolve().unwrap_err().to_string();
        assert!(err.contains("ppo.minibatch"), "{err}");
        // Unset TraCo widths write nothing (the text of configs made before they existed
        // is unchanged); set, they round-trip.
        let text = c.to_toml_string();
        assert!(!text.contains("coordinator_hidden") && !text.contains("team_hidden"));
        assert!(!text.contains("q_dueling") && !text.contains("team_value_norm"));
        assert!(!text.contains("order_ascent_in_reward_units") && !text.contains("caf_outcome"));
        assert!(!text.contains("caf_baseline") && !text.contains("null_order ="));
        let mut narrow = c.clone();
        narrow.traco.coordinator_hidden = Some(vec![32]);
        narrow.traco.team_hidden = Some(vec![48, 32]);
        narrow.traco.q_dueling = true;
        narrow.traco.team_value_norm = true;
        narrow.traco.order_ascent_in_reward_units = true;
        narrow.traco.caf_outcome = CafOutcome::DomainReturn;
        narrow.traco.caf_baseline = CafBaseline::VTot;
        narrow.traco.null_order = NullOrder::EmptyDomain;
        assert!(narrow
            .to_toml_string()
            .contains("null_order = \"empty-domain\""));
        assert!(narrow
            .to_toml_string()
            .contains("caf_outcome = \"domain-return\""));
        assert!(narrow.to_toml_string().contains("caf_baseline = \"v-tot\""));
        let back = LearnConfig::from_toml_str(&narrow.to_toml_string()).unwrap();
        assert_eq!(back, narrow);
        assert_eq!(back.coordinator_hidden(), &[32]);
        assert_eq!(back.team_hidden(), &[48, 32]);
        assert_eq!(c.team_hidden(), c.network.hidden.as_slice());
        let bad = LearnConfig::from_toml_str("[traco]\nheads = 3\n").unwrap();
        assert!(bad.resolve().is_err());
        let alone =
            LearnConfig::from_toml_str("[traco]\norder_ascent_in_reward_units = true\n").unwrap();
        let err = alone.resolve().unwrap_err().to_string();
        assert!(err.contains("needs traco.team_value_norm"), "{err}");
        let typo = LearnConfig::from_toml_str("[traco]\ncaf_outcome = \"domain\"\n").unwrap_err();
        assert!(typo.to_string().contains("domain-return"), "{typo}");
        let typo = LearnConfig::from_toml_str("[traco]\ncaf_baseline = \"v\"\n").unwrap_err();
        assert!(typo.to_string().contains("v-tot"), "{typo}");
        let typo = LearnConfig::from_toml_str("[traco]\nnull_order = \"empty\"\n").unwrap_err();
        assert!(typo.to_string().contains("empty-domain"), "{typo}");
        assert_eq!(
            "traco-nocaf".parse::<AlgorithmName>().unwrap(),
            AlgorithmName::TracoNocaf
        );
        assert!("ppo".parse::<AlgorithmName>().is_err());
    }
}
