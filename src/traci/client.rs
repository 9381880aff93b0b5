//! [`TraciClient`]: a connection to one SUMO, its child process, and its subscription store.

use super::batch::{Batch, BatchReply, Handle, ServerVersion};
use super::codec::{begin_message, finish_message, write_command, Decode};
use super::connection::Connection;
use super::constants::{cmd, SUPPORTED_API_VERSIONS};
use super::error::TraciError;
use super::launch::{Isolation, LaunchOptions, SumoProcess};
use super::subscription::SubscriptionStore;
use super::variable::Var;
use std::net::SocketAddr;
use std::time::Duration;
use tokio::net::TcpStream;

/// How often a launch is retried when another process grabbed the free port first.
const PORT_RACE_RETRIES: usize = 3;

/// An async TraCI client. Drive several SUMOs side by side by holding one client each and
/// joining their futures (e.g. `futures::join!` or `tokio::join!`); a client needs no
/// background task, so a current-thread runtime is enough.
///
/// Dropping the client kills the SUMO it launched; [`TraciClient::close`] ends it politely.
#[derive(Debug)]
pub struct TraciClient {
    conn: Connection,
    sumo: Option<SumoProcess>,
    store: SubscriptionStore,
    scratch: Option<Batch>,
    version: ServerVersion,
    broken: Option<String>,
}

impl TraciClient {
    /// Starts SUMO with `options`, connects (retrying while SUMO loads) and checks the API
    /// version.
    pub async fn launch(options: &LaunchOptions) -> Result<TraciClient, TraciError> {
        let mut attempt = 0;
        loop {
            let mut sumo = SumoProcess::spawn(options)?;
            match connect_with_retries(&mut sumo, options).await {
                Ok(stream) => {
                    let conn = Connection::from_stream(stream, options.read_timeout)
                        .map_err(|e| launch_error(&mut sumo, format!("socket setup: {e}")))?;
                    // SUMO opens its port before loading the inputs, so a bad net file shows up
                    // as a connection closed during the handshake: report it as a launch error.
                    let binary = sumo.binary().to_owned();
                    return TraciClient::handshake(conn, Some(sumo))
                        .await
                        .map_err(|e| match e {
                            TraciError::ConnectionLost {
                                reason,
                                stderr_tail,
                            } => TraciError::Launch {
                                binary,
                                message: format!("SUMO quit during startup ({reason})"),
                                stderr_tail,
                            },
                            other => other,
                        });
                }
                Err(e) => {
                    attempt += 1;
                    let port_taken = e
                        .stderr_tail()
                        .is_some_and(|t| t.contains("in use") || t.contains("bind"));
                    if !port_taken || attempt >= PORT_RACE_RETRIES {
                        return Err(e);
                    }
                }
            }
        }
    }

    /// Connects to a TraCI server that is already running (no child process is managed).
    pub async fn connect(
        addr: SocketAddr,
        read_timeout: Duration,
    ) -> Result<TraciClient, TraciError> {
        let conn = Connection::connect(addr, read_timeout).await.map_err(|e| {
            TraciError::ConnectionLost {
                reason: format!("connect to {addr}: {e}"),
                stderr_tail: String::new(),
            }
        })?;
        TraciClient::handshake(conn, None).await
    }

    async fn handshake(
        conn: Connection,
        sumo: Option<SumoProcess>,
    ) -> Result<TraciClient, TraciError> {
        let mut client = TraciClient {
            conn,
            sumo,
            store: SubscriptionStore::new(),
            scratch: None,
            version: ServerVersion {
                api: 0,
                server: String::new(),
            },
            broken: None,
        };
        let version = client.call(|b| b.get_version()).await?;
        if !SUPPORTED_API_VERSIONS.contains(&version.api) {
            return Err(TraciError::UnsupportedApiVersion {
                version: version.api,
                server: version.server,
                supported: SUPPORTED_API_VERSIONS,
            });
        }
        client.version = version;
        Ok(client)
    }

    /// The server's version (API 20 is SUMO 1.15).
    pub fn version(&self) -> &ServerVersion {
        &self.version
    }

    /// The SUMO child, if this client launched it.
    pub fn process(&self) -> Option<&SumoProcess> {
        self.sumo.as_ref()
    }

    /// The last lines of SUMO's stderr (empty if SUMO was not launched by this client).
    pub fn stderr_tail(&mut self) -> String {
        self.sumo
            .as_mut()
            .map(SumoProcess::stderr_tail)
            .unwrap_or_default()
    }

    /// The subscription results of the last step.
    pub fn subscriptions(&self) -> &SubscriptionStore {
        &self.store
    }

    /// Sends `batch` as one message and parses the whole reply. `Err` means the exchange
    /// itself failed (connection, malformed reply, invalid batch); a command SUMO rejected
    /// shows up as an error from [`BatchReply::get`] / [`BatchReply::check`].
    pub async fn execute<'b>(
        &mut self,
        batch: &'b mut Batch,
    ) -> Result<BatchReply<'b>, TraciError> {
        if let Some(reason) = &self.broken {
            // SUMO's stderr went with the first error: not again.
            let reason = format!("the connection failed earlier: {reason}");
            return Err(TraciError::ConnectionLost {
                reason,
                stderr_tail: String::new(),
            });
        }
        let (request, reply) = batch.prepare()?;
        if let Err(e) = self.conn.round_trip(request, reply).await {
            let e = self.with_stderr(e);
            self.broken = Some(match &e {
                TraciError::ConnectionLost { reason, .. } => reason.clone(),
                TraciError::Timeout { after, .. } => {
                    format!("SUMO did not answer within {after:?}")
                }
                other => other.to_string(),
            });
            return Err(e);
        }
        batch.parse_reply(&mut self.store)?;
        Ok(BatchReply::new(batch))
    }

    /// Runs a one-command batch (reusing an internal buffer) and returns its result.
    pub async fn call<T: Decode>(
        &mut self,
        build: impl FnOnce(&mut Batch) -> Handle<T>,
    ) -> Result<T, TraciError> {
        let mut batch = self.scratch.take().unwrap_or_default();
        batch.clear();
        let handle = build(&mut batch);
        let result = match self.execute(&mut batch).await {
            Ok(reply) => reply.get(handle),
            Err(e) => Err(e),
        };
        self.scratch = Some(batch);
        result
    }

    /// Reads one variable in its own round trip.
    pub async fn get<T: Decode>(&mut self, var: Var<T>, object: &str) -> Result<T, TraciError> {
        self.call(|b| b.get(var, object)).await
    }

    /// Advances the simulation one step; subscription results land in
    /// [`TraciClient::subscriptions`].
    pub async fn simulation_step(&mut self) -> Result<(), TraciError> {
        self.call(|b| b.simulation_step()).await
    }

    /// Ends the session: sends close, lets SUMO exit (killing it after 2 s).
    pub async fn close(mut self) -> Result<(), TraciError> {
        let mut request = Vec::with_capacity(8);
        let start = begin_message(&mut request);
        write_command(&mut request, cmd::CLOSE, |_| {});
        finish_message(&mut request, start).map_err(|e| TraciError::protocol("close", e))?;
        let mut reply = Vec::new();
        let result = match &self.broken {
            Some(_) => Ok(()),
            None => self.conn.round_trip(&request, &mut reply).await,
        };
        if let Some(sumo) = self.sumo.as_mut() {
            sumo.finish(Duration::from_secs(2));
        }
        result.map_err(|e| self.with_stderr(e))
    }

    fn with_stderr(&mut self, e: TraciError) -> TraciError {
        match e {
            TraciError::ConnectionLost { reason, .. } => {
                let (how, stderr_tail) = match self.sumo.as_mut() {
                    Some(sumo) => sumo.describe_end(),
                    None => (None, String::new()),
                };
                // "SUMO was killed by signal 9 (SIGKILL)" says why the socket closed.
                let reason = match how {
                    Some(how) if reason == "SUMO closed the connection" => how,
                    Some(how) => format!("{reason}; {how}"),
                    None => reason,
                };
                TraciError::ConnectionLost {
                    reason,
                    stderr_tail,
                }
            }
            TraciError::Timeout { after, .. } => TraciError::Timeout {
                after,
                stderr_tail: self.stderr_tail(),
            },
            other => other,
        }
    }
}

fn launch_error(sumo: &mut SumoProcess, message: String) -> TraciError {
    TraciError::Launch {
        binary: sumo.binary().to_owned(),
        message,
        stderr_tail: sumo.stderr_tail(),
    }
}

/// Connects to the freshly started SUMO, which only listens once its inputs are loaded.
async fn connect_with_retries(
    sumo: &mut SumoProcess,
    options: &LaunchOptions,
) -> Result<TcpStream, TraciError> {
    let addr = sumo.addr();
    let mut last_error = String::new();
    for _ in 0..options.connect_attempts.max(1) {
        if let Some(status) = sumo.try_exit_status() {
            return Err(launch_error(
                sumo,
                format!("SUMO exited ({status}) before accepting a TraCI connection"),
            ));
        }
        match sumo.connect().await {
            Ok(stream) => return Ok(stream),
            Err(e) => last_error = e.to_string(),
        }
        tokio::time::sleep(options.connect_interval).await;
    }
    let message = format!(
        "no TraCI server on {addr}{} after {} attempts ({last_error})",
        match sumo.isolation() {
            Isolation::PrivateNetwork => " (in SUMO's private network)",
            Isolation::HostNetwork { .. } => "",
        },
        options.connect_attempts
    );
    Err(launch_error(sumo, message))
}
