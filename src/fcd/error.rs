//! The FCD layer's typed error: every variant names the trace it is about and, for bad
//! content, where in it (line and byte).

use std::fmt;
use std::path::PathBuf;

/// A place in a trace: 1-based line and 0-based byte offset of the uncompressed XML.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    pub line: u64,
    pub byte: u64,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}, byte {}", self.line, self.byte)
    }
}

/// Why reading, summarising or drawing an FCD trace failed. Each message is complete in
/// itself (no [`source`](std::error::Error::source) chain), so printing it once says it all.
#[derive(Debug, thiserror::Error)]
pub enum FcdError {
    /// The trace (or an output file) could not be opened, read or written.
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// The XML itself is broken (bad syntax, mismatched tags, bad escapes, bad UTF-8).
    #[error("{path}: malformed XML at {at}: {message}")]
    Xml {
        path: PathBuf,
        at: Location,
        message: String,
    },
    /// The input ends before `</fcd-export>`: SUMO was killed, the disk filled up, or
    /// the file was cut. Every timestep before the cut was complete and was yielded.
    #[error(
        "{path}: the trace ends early at {at} (after {complete_timesteps} complete timesteps{}); \
         the file was cut before </fcd-export>",
        last_time.map(|t| format!(", the last at t={t}")).unwrap_or_default()
    )]
    Truncated {
        path: PathBuf,
        at: Location,
        complete_timesteps: u64,
        last_time: Option<f64>,
    },
    /// The input holds no XML element at all.
    #[error("{path}: the file is empty (no <fcd-export> element); expected a trace written by `sumo --fcd-output`")]
    Empty { path: PathBuf },
    /// The input is text but not XML (it starts with `start`).
    #[error("{path} is not XML (it starts with \"{start}\"); expected an FCD trace written by `sumo --fcd-output`")]
    NotXml { path: PathBuf, start: String },
    /// Well-formed XML, but not an FCD trace.
    #[error("{path} is not an FCD trace: the root element is <{found}>, expected <fcd-export> (written by `sumo --fcd-output`)")]
    NotFcd { path: PathBuf, found: String },
    /// An element lacks a required attribute or holds an unusable value.
    #[error("{path}: <{element}>{} at {at}: attribute '{attribute}' {problem}",
        id.as_ref().map(|i| format!(" '{i}'")).unwrap_or_default())]
    Attribute {
        path: PathBuf,
        at: Location,
        element: &'static str,
        id: Option<String>,
        attribute: &'static str,
        problem: String,
    },
    /// Rendering a picture failed.
    #[error("{path}: cannot draw: {message}")]
    Draw { path: PathBuf, message: String },
}

impl FcdError {
    /// Whether the trace was merely cut short (the timesteps before the cut are usable).
    pub fn is_truncated(&self) -> bool {
        matches!(self, FcdError::Truncated { .. })
    }

    pub(crate) fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        FcdError::Io {
            path: path.into(),
            error,
        }
    }
}
