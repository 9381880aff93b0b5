//! The scenario layer's typed error: every variant names the file it is about.

use std::path::PathBuf;

/// Why a network, a scenario config or a generation step failed. Each message is complete in
/// itself (no [`source`](std::error::Error::source) chain), so printing it once says it all.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// A file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// The XML itself is broken (truncated, unbalanced tags, bad attribute syntax).
    #[error("{path}: malformed XML near byte {position}: {message}")]
    Xml {
        path: PathBuf,
        position: u64,
        message: String,
    },
    /// The file holds nothing but white space.
    #[error("{path} is empty; expected a SUMO network (a .net.xml written by netconvert)")]
    Empty { path: PathBuf },
    /// The file is text but not XML (it starts with `start`).
    #[error("{path} is not XML (it starts with \"{start}\"); expected a SUMO network (a .net.xml written by netconvert)")]
    NotXml { path: PathBuf, start: String },
    /// Well-formed XML, but not a SUMO network.
    #[error("{path} is not a SUMO network: the root element is <{found}>, expected <net> (a .net.xml written by netconvert)")]
    NotANet { path: PathBuf, found: String },
    /// An element of the network lacks an attribute or holds an unusable value.
    #[error("{path}: <{element}> '{id}': {problem}")]
    BadElement {
        path: PathBuf,
        element: &'static str,
        id: String,
        problem: String,
    },
    /// A scenario config (TOML) that does not parse or does not fit the network.
    #[error("{path}: {message}")]
    Config { path: PathBuf, message: String },
    /// A network on which no spawn road leads to a destination road.
    #[error("{path}: no usable scenario: {detail}")]
    NoSpawnDestinationPair { path: PathBuf, detail: String },
    /// An external SUMO tool is missing or failed.
    #[error("{tool} failed: {message}")]
    Tool { tool: String, message: String },
    /// Rendering a picture failed.
    #[error("{path}: cannot draw: {message}")]
    Draw { path: PathBuf, message: String },
}

impl ScenarioError {
    pub(crate) fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        ScenarioError::Io {
            path: path.into(),
            error,
        }
    }
}
