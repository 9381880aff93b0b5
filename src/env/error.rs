//! Typed errors of the environment layer.
//!
//! [`EnvError`] is `#[non_exhaustive]`: the SUMO-facing environment adds variants (TraCI
//! failures, a simulator that died) without breaking callers that match on it.

use std::path::PathBuf;

/// A geometric input that cannot describe a real shape (SUMO's INVALID values, NaN, zero sizes).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A coordinate, angle or size was NaN, infinite, or SUMO's INVALID (-1073741824).
    #[error("{what} is not a valid number ({value}); SUMO reports -1073741824 for unknown values")]
    NotFinite { what: &'static str, value: f64 },
    /// A length or width must be strictly positive.
    #[error("{what} must be positive, got {value}")]
    NotPositive { what: &'static str, value: f64 },
    /// A polyline needs at least two distinct points.
    #[error("a polyline needs at least 2 distinct points, got {got}")]
    TooFewPoints { got: usize },
}

/// Errors of the environment layer. Each message is complete in itself (no
/// [`source`](std::error::Error::source) chain), so printing it once says it all.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// A shape built from simulator data was invalid.
    #[error("invalid geometry: {0}")]
    Geometry(GeometryError),
    /// A configuration value is out of its valid range.
    #[error("invalid configuration: {field} = {value}: {reason}")]
    InvalidConfig {
        field: &'static str,
        value: String,
        reason: &'static str,
    },
    /// A sensor reading or input vector has the wrong length for the observation layout.
    #[error("{what} has {got} values, the layout expects {expected}")]
    SizeMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// Reset asked for more agents than there are spawn slots.
    #[error("{requested} agents requested but the spawn roads only have {available} slots; lower the agent count (--agents, env.agents) or lengthen the spawn roads")]
    NotEnoughSpawnSlots { requested: usize, available: usize },
    /// An agent id the population manager does not know.
    #[error("unknown agent {0}")]
    UnknownAgent(String),
    /// Writing metrics failed.
    #[error("cannot write {path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// Talking to SUMO failed (launch, a rejected command, a lost connection at reset).
    #[error(transparent)]
    Traci(#[from] crate::traci::TraciError),
    /// The scenario (network or config) could not be loaded.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// `step` was called before `reset` or after the episode ended.
    #[error(
        "no episode is running: call reset first (the last episode ended when no agent was left)"
    )]
    NoEpisode,
    /// A live agent was given no action.
    #[error("agent {0} is alive but got no action; every agent in agents() must act")]
    MissingAction(crate::env::api::AgentId),
    /// Serialising metrics failed.
    #[error("cannot serialise metrics: {0}")]
    Serialise(String),
    /// Drawing a picture failed.
    #[error("cannot draw {path}: {message}")]
    Draw { path: PathBuf, message: String },
}

impl From<GeometryError> for EnvError {
    fn from(e: GeometryError) -> Self {
        EnvError::Geometry(e)
    }
}

impl EnvError {
    pub(crate) fn config(field: &'static str, value: impl ToString, reason: &'static str) -> Self {
        EnvError::InvalidConfig {
            field,
            value: value.to_string(),
            reason,
        }
    }
}
