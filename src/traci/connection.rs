//! The framed TCP transport: strict one request, one reply.
//!
//! One `write_all` per request and, usually, one `read` per reply into a reused buffer.
//! TCP_NODELAY is set because every message is a complete request that SUMO waits for;
//! Nagle's algorithm would add delay to every step.

use super::codec::{Reader, MAX_MESSAGE_LEN};
use super::error::{TraciError, WireError};
use std::net::SocketAddr;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// Default bound on one round trip; generous because big nets take SUMO a while per step.
pub const DEFAULT_READ_TIMEOUT: Duration = Duration::from_secs(60);

/// A TCP connection to a TraCI server.
#[derive(Debug)]
pub struct Connection {
    stream: TcpStream,
    timeout: Duration,
}

impl Connection {
    /// Connects once to `addr` (no retries; see [`launch`](super::launch) for those).
    pub async fn connect(addr: SocketAddr, timeout: Duration) -> std::io::Result<Connection> {
        let stream = TcpStream::connect(addr).await?;
        Connection::from_stream(stream, timeout)
    }

    /// Wraps a connected stream.
    pub fn from_stream(stream: TcpStream, timeout: Duration) -> std::io::Result<Connection> {
        stream.set_nodelay(true)?;
        Ok(Connection { stream, timeout })
    }

    /// The bound on one round trip.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// Sends one message and reads exactly one reply message into `reply` (cleared first).
    /// A closed socket or I/O error is [`TraciError::ConnectionLost`], no answer within the
    /// timeout is [`TraciError::Timeout`] (both with an empty stderr tail; the client adds it).
    pub async fn round_trip(
        &mut self,
        request: &[u8],
        reply: &mut Vec<u8>,
    ) -> Result<(), TraciError> {
        let timeout = self.timeout;
        match tokio::time::timeout(timeout, self.exchange(request, reply)).await {
            Ok(result) => result,
            Err(_) => Err(TraciError::Timeout {
                after: timeout,
                stderr_tail: String::new(),
            }),
        }
    }

    async fn exchange(&mut self, request: &[u8], reply: &mut Vec<u8>) -> Result<(), TraciError> {
        self.stream
            .write_all(request)
            .await
            .map_err(|e| lost(format!("sending failed: {e}")))?;
        reply.clear();
        let mut total = None;
        loop {
            if total.is_none() && reply.len() >= 4 {
                let len = Reader::new(reply).u32().unwrap_or(0) as usize;
                if !(4..=MAX_MESSAGE_LEN).contains(&len) {
                    let source = if len < 4 {
                        WireError::InvalidLength {
                            what: "message",
                            len: len as i64,
                        }
                    } else {
                        WireError::TooLong {
                            what: "message",
                            len,
                            limit: MAX_MESSAGE_LEN,
                        }
                    };
                    return Err(TraciError::protocol("reply framing", source));
                }
                reply.reserve(len.saturating_sub(reply.len()));
                total = Some(len);
            }
            if let Some(len) = total {
                if reply.len() >= len {
                    if reply.len() > len {
                        // Strict request/reply: SUMO never sends unasked data.
                        return Err(TraciError::protocol(
                            "reply framing",
                            WireError::TrailingBytes {
                                what: "reply message",
                                count: reply.len() - len,
                            },
                        ));
                    }
                    return Ok(());
                }
            }
            let n = self
                .stream
                .read_buf(reply)
                .await
                .map_err(|e| lost(format!("receiving failed: {e}")))?;
            if n == 0 {
                return Err(lost(match total {
                    Some(len) => format!(
                        "SUMO closed the connection in the middle of a reply ({} of {len} bytes)",
                        reply.len()
                    ),
                    None if reply.is_empty() => "SUMO closed the connection".to_owned(),
                    None => format!(
                        "SUMO closed the connection after {} byte(s) of a reply",
                        reply.len()
                    ),
                }));
            }
        }
    }
}

fn lost(reason: String) -> TraciError {
    TraciError::ConnectionLost {
        reason,
        stderr_tail: String::new(),
    }
}
