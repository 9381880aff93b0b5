//! Typed errors: [`WireError`] for the pure codec, [`TraciError`] for everything above it.

use super::constants::TypeTag;
use std::time::Duration;

/// A codec error: the bytes do not form the TraCI value or message that was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    /// The input ends early; more bytes may complete it.
    #[error("incomplete TraCI data: {needed} more byte(s) needed")]
    Incomplete { needed: usize },
    /// A length field is above the client's limit (protects against absurd allocations).
    #[error("TraCI {what} of {len} exceeds the limit of {limit}")]
    TooLong {
        what: &'static str,
        len: usize,
        limit: usize,
    },
    /// A length field that cannot be right (negative, or shorter than its own header).
    #[error("invalid TraCI {what} length {len}")]
    InvalidLength { what: &'static str, len: i64 },
    /// Compound values nested deeper than the limit.
    #[error("TraCI compound values nested deeper than {limit} levels")]
    TooDeep { limit: usize },
    /// A byte that should name something (type tag, result code, domain...) names nothing known.
    #[error("unknown TraCI {what} 0x{value:02x}")]
    Unknown { what: &'static str, value: u8 },
    /// A typed value of the wrong type.
    #[error("expected a TraCI {expected:?} value, got {got:?}")]
    UnexpectedType { expected: TypeTag, got: TypeTag },
    /// A command or response id other than the expected one.
    #[error("expected {expected}, got command id 0x{got:02x}")]
    UnexpectedCommand { expected: &'static str, got: u8 },
    /// A string that is not UTF-8 (keep SUMO ids ASCII).
    #[error("TraCI string is not valid UTF-8")]
    InvalidUtf8,
    /// Bytes left over where a command or message should have ended.
    #[error("{count} unexpected trailing byte(s) after {what}")]
    TrailingBytes { what: &'static str, count: usize },
    /// A structurally wrong compound (e.g. a wrong item count).
    #[error("malformed TraCI value: {0}")]
    Malformed(String),
}

/// Anything that can go wrong talking to SUMO. Each message is complete in itself (no
/// [`source`](std::error::Error::source) chain), so printing it once says it all.
#[derive(Debug, thiserror::Error)]
pub enum TraciError {
    /// SUMO answered a command with an error (or "not implemented") status. The other
    /// commands of the same message were still executed by SUMO.
    #[error("TraCI command #{index} ({command}) failed: {message}")]
    CommandFailed {
        index: usize,
        command: String,
        message: String,
    },
    /// SUMO's reply could not be decoded.
    #[error("malformed TraCI reply ({context}): {error}")]
    Protocol { context: String, error: WireError },
    /// SUMO died, closed the socket, or the socket failed.
    #[error("connection to SUMO lost: {reason}{}", tail(stderr_tail))]
    ConnectionLost { reason: String, stderr_tail: String },
    /// SUMO did not answer within the read timeout (hung or stopped).
    #[error("SUMO did not answer within {after:?}{}", tail(stderr_tail))]
    Timeout {
        after: Duration,
        stderr_tail: String,
    },
    /// The server speaks a TraCI API version this client does not know.
    #[error("unsupported TraCI API version {version} (server says {server:?}); this client supports {supported:?}")]
    UnsupportedApiVersion {
        version: i32,
        server: String,
        supported: &'static [i32],
    },
    /// The SUMO binary was not found.
    #[error("SUMO binary {binary:?} not found ({detail}); install SUMO with `bash tools/setup.sh`, or set SUMO_BINARY / the sumo binary setting")]
    SumoNotFound { binary: String, detail: String },
    /// SUMO could not be started or connected to.
    #[error("could not launch {binary:?}: {message}{}", tail(stderr_tail))]
    Launch {
        binary: String,
        message: String,
        stderr_tail: String,
    },
    /// A batch that breaks the client's rules (e.g. a command queued after simulationStep).
    #[error("invalid TraCI batch: {0}")]
    InvalidBatch(String),
    /// A subscribed variable that SUMO reported with an error status.
    #[error("subscription of {object:?} variable 0x{var:02x} failed: {message}")]
    SubscriptionVariable {
        object: String,
        var: u8,
        message: String,
    },
    /// The result asked for is not in the reply (a handle from another batch, or a command
    /// that failed).
    #[error("no result for TraCI command #{index} ({command})")]
    NoResult { index: usize, command: String },
    /// The client was already closed.
    #[error("the TraCI client is closed")]
    Closed,
}

fn tail(stderr_tail: &str) -> String {
    if stderr_tail.trim().is_empty() {
        String::new()
    } else {
        format!("; SUMO's stderr ends with:\n{}", stderr_tail.trim_end())
    }
}

impl TraciError {
    /// True if SUMO is gone (died, closed, hung): the caller should start a new SUMO.
    pub fn is_connection_lost(&self) -> bool {
        matches!(
            self,
            TraciError::ConnectionLost { .. } | TraciError::Timeout { .. } | TraciError::Closed
        )
    }

    /// True if SUMO rejected a command but the connection is fine (e.g. an unknown vehicle).
    pub fn is_command_failed(&self) -> bool {
        matches!(
            self,
            TraciError::CommandFailed { .. } | TraciError::SubscriptionVariable { .. }
        )
    }

    /// SUMO's stderr tail, if this error carries one.
    pub fn stderr_tail(&self) -> Option<&str> {
        match self {
            TraciError::ConnectionLost { stderr_tail, .. }
            | TraciError::Timeout { stderr_tail, .. }
            | TraciError::Launch { stderr_tail, .. } => Some(stderr_tail),
            _ => None,
        }
    }

    pub(crate) fn protocol(context: impl Into<String>, error: WireError) -> TraciError {
        TraciError::Protocol {
            context: context.into(),
            error,
        }
    }
}
