//! The learners: one PPO core shared by five multi-agent algorithms.
//!
//! Data flows one way: an [`crate::env::api::ParallelEnv`] is driven by the
//! [`collector::RolloutCollector`], which cuts every agent's life into
//! [`buffer::Trajectory`] pieces (agents spawn and finish at any step); an algorithm
//! ([`Learner`]) turns a [`buffer::Rollout`] into advantages and PPO updates; the
//! [`trainer::Trainer`] loops, logs [`metrics::ProgressRow`]s and writes atomic
//! [`checkpoint`]s.
//!
//! | module | responsibility |
//! |---|---|
//! | [`config`] | TOML config with defaults and `resolve()` |
//! | [`buffer`] | per-agent steps and trajectories, flattening into tensors |
//! | [`collector`] | the rollout collector over any `ParallelEnv` |
//! | [`gae`] | GAE(lambda) over one trajectory, with its bootstrap |
//! | [`policy`] | the shared Gaussian policy |
//! | [`nets`] | MLP and masked cross-attention |
//! | [`optim`] | Adam whose moments can be checkpointed |
//! | [`ppo`] | clipped surrogate, value loss, minibatch epochs |
//! | [`ippo`], [`mfpo`], [`copo`], [`traco`] | the algorithms, one file each |
//! | [`checkpoint`] | atomic save / load |
//! | [`trainer`] | training loop and deterministic evaluation |
//! | [`metrics`] | episode metrics and the `progress.csv` row |
//! | [`run`] | run configs, run folders, `progress.csv`, the training session |
//! | [`plot`] | learning and generalisation curves (PNG) |
//! | [`eval`] | evaluation reports, the uniform random baseline |

pub mod blas;
pub mod buffer;
pub mod checkpoint;
pub mod collector;
pub mod config;
pub mod copo;
pub mod eval;
pub mod gae;
pub mod ippo;
pub mod malloc;
pub mod metrics;
pub mod mfpo;
pub mod nets;
pub mod optim;
pub mod parallel;
pub mod plot;
pub mod policy;
pub mod ppo;
pub mod run;
pub mod traco;
pub mod trainer;
pub mod value_norm;

use rand_chacha::ChaCha8Rng;

use crate::env::api::AgentId;
pub use buffer::{AgentState, Rollout};
pub use config::{AlgorithmName, LearnConfig};

/// Errors of the learning layer. Each message is complete in itself (no
/// [`source`](std::error::Error::source) chain), so printing it once says it all.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// The config is invalid; the message names the key and the accepted range.
    #[error("invalid learner config: {0}")]
    Config(String),
    /// The TOML text could not be parsed into a config.
    #[error("cannot parse learner config: {0}")]
    ConfigParse(toml::de::Error),
    /// A libtorch operation failed (shape mismatch, missing variable, ...); the message is
    /// libtorch's first line, without its C++ backtrace.
    #[error("libtorch error: {}", checkpoint::first_line(&.0.to_string()))]
    Torch(tch::TchError),
    /// The environment broke the contract the learner relies on.
    #[error("environment contract violated: {0}")]
    EnvContract(String),
    /// The environment itself returned an error.
    #[error("environment error: {0}")]
    Env(Box<dyn std::error::Error + Send + Sync>),
    /// Writing a checkpoint failed; the previous checkpoint at `path` is untouched.
    #[error(
        "cannot write checkpoint {path}: {error} (the previous checkpoint, if any, is intact)"
    )]
    CheckpointWrite {
        path: std::path::PathBuf,
        error: std::io::Error,
    },
    /// Reading a checkpoint failed or the file is not a valid checkpoint.
    #[error("cannot read checkpoint {path}: {reason}")]
    CheckpointRead {
        path: std::path::PathBuf,
        reason: String,
    },
    /// A non-finite number appeared in a loss or an advantage.
    #[error("numerical failure: {0}")]
    NonFinite(String),
}

impl From<toml::de::Error> for LearnError {
    fn from(e: toml::de::Error) -> Self {
        LearnError::ConfigParse(e)
    }
}

impl From<tch::TchError> for LearnError {
    fn from(e: tch::TchError) -> Self {
        LearnError::Torch(e)
    }
}

/// How the policy picks actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActMode {
    /// Sample from the Gaussian (training).
    Sample,
    /// Take the Gaussian's mean (evaluation).
    Deterministic,
}

/// What an agent's actor was conditioned on, beyond its own observation.
///
/// The collector stores it with the step so the update recomputes exactly the inputs the
/// action was sampled with.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ActorContext {
    /// Values appended to the observation for the actor (CoPO's phi, TraCo's order z).
    pub extra: Vec<f32>,
    /// The state the extra values were computed from, when the update must recompute them
    /// with gradient (TraCo: the neighbourhood at the step the held order was issued).
    pub source: Option<std::sync::Arc<AgentState>>,
}

/// One agent's decision for one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The unbounded Gaussian sample (or the mean); the env receives it clipped to [-1, 1].
    pub raw_action: [f32; 2],
    /// log pi(raw_action | inputs), of the unclipped sample.
    pub log_prob: f32,
    /// The Gaussian the action came from.
    pub dist: policy::ActionDist,
    pub context: ActorContext,
}

/// Diagnostics of one update; the same names for every algorithm.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct UpdateStats {
    /// Clipped-surrogate loss (to minimise), mean over minibatches of the last epoch.
    pub policy_loss: f64,
    /// Sum of the algorithm's critic losses.
    pub value_loss: f64,
    /// Mean policy entropy.
    pub entropy: f64,
    /// The algorithm's extra loss: TraCo's Q_tot MSE (eq. 11), CoPO's meta objective, else 0.
    pub aux_loss: f64,
    /// Approximate KL(old || new), the (ratio - 1) - log(ratio) estimator.
    pub approx_kl: f64,
    /// KL(old || new) of the action distributions (exact for the Gaussians), mean over the
    /// last epoch's minibatches: what the adaptive penalty controls.
    pub kl: f64,
    /// The KL penalty coefficient used in this update (RLlib's `kl_coeff`).
    pub kl_coeff: f64,
    /// 1 - Var(returns - V) / Var(returns) of the (individual) critic before the update.
    pub explained_variance: f64,
    /// Share of samples whose ratio left [1 - clip, 1 + clip].
    pub clip_fraction: f64,
    /// Mean advantage before normalisation.
    pub advantage_mean: f64,
    /// Number of agent-steps in the update.
    pub samples: usize,
    /// What the learner's extra critics and advantage terms do (TraCo, CoPO); `None` where
    /// an algorithm has no such part.
    pub team: TeamStats,
}

/// Diagnostics of the team parts of a learner, measured before the update on its batch: do
/// the team critics fit, and how much does the team term move the advantage?
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct TeamStats {
    /// Explained variance of the team value (TraCo's V_tot on the domain returns, CoPO's
    /// neighbourhood critic on the neighbourhood returns).
    pub team_explained_variance: Option<f64>,
    /// TraCo: explained variance of Q_tot on its eq.-10 targets, at the taken actions.
    pub q_explained_variance: Option<f64>,
    /// TraCo: std of the counterfactual term alpha A^D / (1 + n_i) over the std of A^s
    pub team_advantage_scale: Option<f64>,
    /// Correlation of the team advantage with the ego's own (TraCo: A^D with A^s, CoPO: the
    /// neighbourhood advantage with the individual one): near 1, the team term repeats the ego's own
    /// signal; near 0, it adds another one (or noise).
    pub team_advantage_corr: Option<f64>,
    /// TraCo: correlation of A^D with the domain's realised advantage (V_tot's
    /// lambda-return minus V_tot, both in reward units). A^D = Q_tot(a_i) - Q_tot(a_i^-),
    /// and the realised advantage's mean given the action is about Q_tot(a_i) - V_tot: they
    /// differ by a term that does not depend on the agent's own action, so a positive value
    /// says Q_tot's dependence on that action points where the domain's returns went. A
    /// necessary check, not a sufficient one: the returns' noise keeps the correlation low
    /// even for an exact Q_tot (`team_q_agreement` is the same batch's reference). With
    /// `traco.caf_outcome = "domain-return"` A^D contains the realised return itself, so
    /// the value is high by construction and says little.
    pub team_advantage_agreement: Option<f64>,
    /// TraCo: the mean A^D over the steps that ended the ego's life with a penalty (crash,
    /// out of road, toll violation), less A^D's batch mean, in units of A^D's std over the
    /// batch; empty when no such step is in the batch. The domain's value goes on after
    /// the ego ends, so a positive value says the team critic credits the actions that
    /// removed the ego (its neighbours drive on more freely).
    pub team_advantage_at_failures: Option<f64>,
    /// TraCo: correlation of Q_tot(a_i) - V_tot with the same realised advantage: the
    /// reference for `team_advantage_agreement` under the same returns' noise. Near it, A^D
    /// follows the returns as far as Q_tot does; A^D's agreement far below it says Q_tot
    /// tracks the outcomes but its dependence on the agent's own action does not. Q_tot -
    /// V_tot also holds the state-dependent gap between the two heads' targets (one-step
    /// against lambda-return), which does not depend on the action.
    pub team_q_agreement: Option<f64>,
}

/// A multi-agent learner: one policy shared by all agents, plus the algorithm's critics.
///
/// The trainer only talks to this trait, so any of the five algorithms runs by name
/// ([`build_learner`]).
pub trait Learner {
    /// The algorithm's name as used in configs and logs.
    fn name(&self) -> AlgorithmName;

    /// Chooses actions for the live agents (`agents` in a deterministic order).
    fn act(
        &mut self,
        agents: &[(&AgentId, &AgentState)],
        mode: ActMode,
        rng: &mut ChaCha8Rng,
    ) -> Result<Vec<Decision>, LearnError>;

    /// Forgets the per-agent memory of an agent that finished (held orders, LCFs).
    fn agent_finished(&mut self, id: &AgentId);

    /// Forgets all per-agent memory (a new episode reuses agent ids).
    fn episode_reset(&mut self);

    /// The weights changed under the agents (an update, or new weights copied in): drop
    /// per-agent memory that the old weights produced (TraCo's held orders).
    fn policy_changed(&mut self) {}

    /// One training iteration over a rollout: advantages, then PPO epochs.
    fn update(
        &mut self,
        rollout: &Rollout,
        rng: &mut ChaCha8Rng,
    ) -> Result<UpdateStats, LearnError>;

    /// The variables (weights) and the optimisers' state, for checkpoints.
    fn model(&self) -> &Model;
    fn model_mut(&mut self) -> &mut Model;
}

/// Weights and optimisers of a learner, in one `VarStore` with named sub-paths.
pub struct Model {
    pub vs: tch::nn::VarStore,
    /// The optimisers, each with a name used in checkpoints ("main", "lcf").
    pub optimisers: Vec<(String, optim::Adam)>,
    /// The adaptive KL penalty's coefficient (a variable of `vs`, so checkpoints keep it).
    pub kl: ppo::KlPenalty,
}

/// Builds the learner named in the config for observations of `obs_size` values.
pub fn build_learner(
    config: &LearnConfig,
    obs_size: usize,
) -> Result<Box<dyn Learner + Send>, LearnError> {
    let config = config.clone().resolve()?;
    tch::manual_seed(config.seed as i64);
    if config.torch_threads > 0 {
        tch::set_num_threads(config.torch_threads);
        blas::limit_threads(config.torch_threads);
    }
    Ok(match config.algorithm {
        AlgorithmName::Ippo => Box::new(ippo::Ippo::new(&config, obs_size)?),
        AlgorithmName::Mfpo => Box::new(mfpo::Mfpo::new(&config, obs_size)?),
        AlgorithmName::Copo => Box::new(copo::Copo::new(&config, obs_size)?),
        AlgorithmName::Traco | AlgorithmName::TracoNocaf => {
            Box::new(traco::Traco::new(&config, obs_size)?)
        }
    })
}

impl Model {
    /// A model whose "main" optimiser (PPO learning rate) covers every variable except
    /// those under the `exclude` path prefixes (e.g. CoPO's `lcf`, which has its own).
    pub fn new(vs: tch::nn::VarStore, ppo: &config::PpoConfig, exclude: &[&str]) -> Self {
        let params: Vec<(String, tch::Tensor)> = vs
            .variables()
            .into_iter()
            .filter(|(name, _)| !exclude.iter().any(|p| name.starts_with(&format!("{p}."))))
            .collect();
        let main = optim::Adam::new(params, ppo.learning_rate, ppo.adam_eps, ppo.max_grad_norm);
        // Made after the optimiser's variables were taken: the coefficient is no weight.
        let kl = ppo::KlPenalty::new(&(vs.root() / "ppo"), ppo);
        Self {
            vs,
            optimisers: vec![("main".to_string(), main)],
            kl,
        }
    }

    /// The "main" optimiser and the KL penalty, for [`ppo::run_epochs`].
    pub fn ppo_parts(&mut self) -> (&mut optim::Adam, &mut ppo::KlPenalty) {
        let opt = &mut self
            .optimisers
            .iter_mut()
            .find(|(n, _)| n == "main")
            .expect("every model has a main optimiser")
            .1;
        (opt, &mut self.kl)
    }

    /// The optimiser called `name`.
    pub fn optimiser(&mut self, name: &str) -> &mut optim::Adam {
        &mut self
            .optimisers
            .iter_mut()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no optimiser {name}"))
            .1
    }
}
