//! The environment factory: one place that turns "which env" (a net path or
//! `synthetic`) into environments the trainer and the evaluator drive.
//!
//! [`EnvSpec`] says what to build; [`build_envs`] builds K of them as [`AnyEnv`], one enum
//! over the concrete environments, so the CLI and the learner never name a concrete type.
//!
//! [`EnvSource::Sumo`] builds [`SumoEnv`]s (one SUMO process each); [`EnvSource::Synthetic`]
//! the synthetic test track, which exercises the training pipeline without SUMO.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::api::{Action, AgentId, AgentInfo, Observation, ParallelEnv, StepResult};
use super::error::EnvError;
use super::reward::RewardOverrides;
use super::sumo::{SumoEnv, SumoEnvConfig};
use super::synthetic::{SyntheticConfig, SyntheticError, SyntheticTrack};
use crate::scenario::bundled::{resolve_net, NetLookupError};
use crate::scenario::{ScenarioError, ScenarioKind};

/// The `--net` value that selects the synthetic test track instead of a SUMO network.
pub const SYNTHETIC: &str = "synthetic";

/// Where the environment comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvSource {
    /// The synthetic track (a test fixture, no SUMO).
    Synthetic,
    /// A SUMO network, with an optional scenario spec (TOML; default: built in for the four
    /// scenarios, generic for any other net). `net` is a file, or a bundled scenario's name
    /// (`tollgate`, `sumo_nets/tollgate.net.xml` from any folder): see
    /// [`crate::scenario::bundled::resolve_net`], which [`build_envs`] applies.
    Sumo {
        net: PathBuf,
        scenario: Option<PathBuf>,
    },
}

impl EnvSource {
    /// `synthetic`, a path to a `.net.xml`, or a bundled scenario's name.
    pub fn from_net(net: &str, scenario: Option<PathBuf>) -> Self {
        if net == SYNTHETIC {
            EnvSource::Synthetic
        } else {
            EnvSource::Sumo {
                net: PathBuf::from(net),
                scenario,
            }
        }
    }

    /// A short name for run folders and reports: `synthetic`, a scenario name
    /// (`tollgate`), or the net's file stem.
    pub fn short_name(&self) -> String {
        match self {
            EnvSource::Synthetic => SYNTHETIC.to_string(),
            EnvSource::Sumo { net, .. } => net_stem(net),
        }
    }
}

/// The file name of a net without `.net.xml` (`sumo_nets/tollgate.net.xml` -> `tollgate`).
pub fn net_stem(net: &Path) -> String {
    net.file_name()
        .and_then(|n| n.to_str())
        .map(|n| {
            n.trim_end_matches(".xml")
                .trim_end_matches(".net")
                .to_string()
        })
        .unwrap_or_else(|| "net".to_string())
}

/// The scenario a net path names, if it is one of the four.
pub fn scenario_kind_of(net: &str) -> Option<ScenarioKind> {
    if net == SYNTHETIC {
        return None;
    }
    ScenarioKind::from_stem(&net_stem(Path::new(net)))
}

/// What to build.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSpec {
    pub source: EnvSource,
    /// Target number of live agents; `None` keeps the scenario's (the synthetic track: 6).
    pub agents: Option<usize>,
    /// Episode horizon in steps; `None` keeps the scenario's.
    pub horizon: Option<usize>,
    /// Changes to the scenario's reward (SUMO nets only).
    pub reward: RewardOverrides,
    /// Lidar scans per observation; `None` keeps the reference's one (SUMO nets only).
    pub lidar_frames: Option<usize>,
    /// Truncate every agent still driving at the horizon (SUMO nets; the synthetic track
    /// always ends at its horizon).
    pub end_at_horizon: bool,
    /// Base seed of the env's own randomness (SUMO's `--seed`); episodes are reset with the
    /// learner's episode seeds.
    pub seed: u64,
}

/// Why no environment could be built.
#[derive(Debug, thiserror::Error)]
pub enum FactoryError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The net is neither a file nor a bundled scenario, or its bundled copy failed.
    #[error(transparent)]
    Net(#[from] NetLookupError),
    /// The SUMO-backed environment could not be set up (scenario, config, spawn slots).
    #[error(transparent)]
    Sumo(#[from] EnvError),
    #[error("invalid environment setting: {0}")]
    Invalid(String),
}

/// Errors of a running [`AnyEnv`].
#[derive(Debug, thiserror::Error)]
pub enum AnyEnvError {
    #[error(transparent)]
    Synthetic(#[from] SyntheticError),
    #[error(transparent)]
    Sumo(#[from] EnvError),
}

/// Any of the environments this build can run.
#[derive(Debug)]
pub enum AnyEnv {
    Synthetic(Box<SyntheticTrack>),
    /// Both boxed: the envs carry their worlds and buffers, the enum stays a pointer.
    Sumo(Box<SumoEnv>),
}

/// Builds `count` environments (the trainer steps them side by side).
pub fn build_envs(spec: &EnvSpec, count: usize) -> Result<Vec<AnyEnv>, FactoryError> {
    if count == 0 {
        return Err(FactoryError::Invalid("envs must be >= 1".into()));
    }
    match &spec.source {
        EnvSource::Synthetic => (0..count).map(|_| build_synthetic(spec)).collect(),
        EnvSource::Sumo { net, scenario } => build_sumo(spec, net, scenario.as_deref(), count),
    }
}

fn build_synthetic(spec: &EnvSpec) -> Result<AnyEnv, FactoryError> {
    if !spec.reward.is_empty() {
        return Err(FactoryError::Invalid(
            "env.reward changes a SUMO scenario's reward; the synthetic track has its own".into(),
        ));
    }
    if spec.lidar_frames.is_some() {
        return Err(FactoryError::Invalid(
            "env.lidar_frames stacks a SUMO scenario's lidar scans; the synthetic track has no lidar"
                .into(),
        ));
    }
    let mut config = SyntheticConfig::default();
    if let Some(n) = spec.agents {
        if n == 0 {
            return Err(FactoryError::Invalid("env.agents must be >= 1".into()));
        }
        config.num_agents = n;
    }
    if let Some(h) = spec.horizon {
        if h < 2 {
            return Err(FactoryError::Invalid("env.horizon must be >= 2".into()));
        }
        config.horizon = h;
        config.respawn_until = config.respawn_until.min(h * 3 / 4);
    }
    Ok(AnyEnv::Synthetic(Box::new(SyntheticTrack::new(config))))
}

/// `count` SUMO-backed environments (each its own SUMO process), SUMO seeded `seed + k`.
fn build_sumo(
    spec: &EnvSpec,
    net: &Path,
    scenario: Option<&Path>,
    count: usize,
) -> Result<Vec<AnyEnv>, FactoryError> {
    let base = sumo_config_of(spec, net, scenario)?;
    (0..count)
        .map(|k| {
            let config = SumoEnvConfig {
                sumo_seed: spec.seed.wrapping_add(k as u64),
                ..base.clone()
            };
            Ok(AnyEnv::Sumo(Box::new(SumoEnv::new(config)?)))
        })
        .collect()
}

/// The [`SumoEnvConfig`] a SUMO spec builds (what [`build_envs`] uses for its first env),
/// for callers that need the concrete SUMO env (replay in sumo-gui, FCD export) and set
/// more of its fields.
pub fn sumo_config(spec: &EnvSpec) -> Result<SumoEnvConfig, FactoryError> {
    match &spec.source {
        EnvSource::Synthetic => Err(FactoryError::Invalid(
            "the synthetic track has no SUMO simulation; this needs a run on a SUMO net".into(),
        )),
        EnvSource::Sumo { net, scenario } => sumo_config_of(spec, net, scenario.as_deref()),
    }
}

fn sumo_config_of(
    spec: &EnvSpec,
    net: &Path,
    scenario: Option<&Path>,
) -> Result<SumoEnvConfig, FactoryError> {
    let horizon = spec
        .horizon
        .map(|h| {
            u32::try_from(h)
                .map_err(|_| FactoryError::Invalid(format!("env.horizon {h} is too large")))
        })
        .transpose()?;
    Ok(SumoEnvConfig {
        // The user's file when it exists, else the bundled scenario it names.
        net: resolve_net(net)?.path,
        scenario_config: scenario.map(Path::to_path_buf),
        num_agents: spec.agents,
        horizon,
        sumo_seed: spec.seed,
        reward: spec.reward,
        lidar_frames: spec.lidar_frames.unwrap_or(1),
        end_at_horizon: spec.end_at_horizon,
        ..SumoEnvConfig::default()
    })
}

impl AnyEnv {
    /// How a scripted driver reads its speed (`None` for the synthetic track, whose
    /// observation has no speed in m/s).
    pub fn driver_gauge(&self) -> Option<crate::env::api::DriverGauge> {
        match self {
            AnyEnv::Synthetic(_) => None,
            AnyEnv::Sumo(e) => Some(e.core().driver_gauge()),
        }
    }
}

impl ParallelEnv for AnyEnv {
    type Error = AnyEnvError;

    fn observation_size(&self) -> usize {
        match self {
            AnyEnv::Synthetic(e) => e.observation_size(),
            AnyEnv::Sumo(e) => e.observation_size(),
        }
    }

    fn reset(
        &mut self,
        seed: u64,
    ) -> Result<(BTreeMap<AgentId, Observation>, BTreeMap<AgentId, AgentInfo>), Self::Error> {
        match self {
            AnyEnv::Synthetic(e) => Ok(e.reset(seed)?),
            AnyEnv::Sumo(e) => Ok(e.reset(seed)?),
        }
    }

    fn step(&mut self, actions: &BTreeMap<AgentId, Action>) -> Result<StepResult, Self::Error> {
        match self {
            AnyEnv::Synthetic(e) => Ok(e.step(actions)?),
            AnyEnv::Sumo(e) => Ok(e.step(actions)?),
        }
    }

    fn agents(&self) -> Vec<AgentId> {
        match self {
            AnyEnv::Synthetic(e) => e.agents(),
            AnyEnv::Sumo(e) => e.agents(),
        }
    }
}
