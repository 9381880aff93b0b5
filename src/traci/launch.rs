//! Starting SUMO as a child process with a TraCI server on a free port, in a private network
//! namespace where the kernel allows one ([`super::netns`]).
//!
//! The child is killed (and reaped) when its [`SumoProcess`] is dropped, so a panicking or
//! finished caller never leaves SUMO running. SUMO's stderr is kept (the last lines) because
//! its error messages explain most failures: a bad net file, a bad option, a crash.

use super::error::TraciError;
use super::netns;
use std::collections::VecDeque;
use std::ffi::OsString;
use std::io::{BufRead, BufReader};
use std::net::{Ipv4Addr, SocketAddr, TcpListener};
use std::os::fd::OwnedFd;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::Duration;
use tokio::net::TcpStream;

/// Environment variable naming the SUMO binary (overridden by [`LaunchOptions::binary`]).
pub const SUMO_BINARY_ENV: &str = "SUMO_BINARY";
/// Environment variable naming the sumo-gui binary, used when [`LaunchOptions::gui`] is set
/// (a separate variable: `$SUMO_BINARY` usually names plain `sumo`, which has no GUI options).
pub const SUMO_GUI_BINARY_ENV: &str = "SUMO_GUI_BINARY";
/// Lines of SUMO's stderr kept for error messages.
const STDERR_LINES: usize = 40;

/// How to start SUMO.
#[derive(Debug, Clone)]
pub struct LaunchOptions {
    /// The binary; `None` means `$SUMO_BINARY`, else `sumo` (with [`gui`](Self::gui):
    /// `$SUMO_GUI_BINARY`, else `sumo-gui`).
    pub binary: Option<PathBuf>,
    /// Start `sumo-gui` (with `--start --quit-on-end`) instead of `sumo`. sumo-gui needs an X
    /// display: set `DISPLAY` in [`env`](Self::env), e.g. from a
    /// [`VirtualDisplay`](crate::gui::VirtualDisplay).
    pub gui: bool,
    /// SUMO's arguments, e.g. `["-n", "net.xml", "-r", "routes.xml", "--step-length", "0.1"]`.
    /// `--remote-port` is added by the launcher.
    pub args: Vec<String>,
    /// Connection attempts while SUMO loads its inputs.
    pub connect_attempts: u32,
    /// Pause between connection attempts.
    pub connect_interval: Duration,
    /// Bound on one request/reply round trip once connected.
    pub read_timeout: Duration,
    /// Environment variables set for the SUMO child only (e.g. `DISPLAY` for sumo-gui), on top
    /// of this process's environment.
    pub env: Vec<(OsString, OsString)>,
}

impl Default for LaunchOptions {
    fn default() -> Self {
        LaunchOptions {
            binary: None,
            gui: false,
            args: Vec::new(),
            connect_attempts: 400,
            connect_interval: Duration::from_millis(25),
            read_timeout: super::connection::DEFAULT_READ_TIMEOUT,
            env: Vec::new(),
        }
    }
}

impl LaunchOptions {
    /// Options running `sumo` with `args`.
    pub fn new<S: Into<String>>(args: impl IntoIterator<Item = S>) -> Self {
        LaunchOptions {
            args: args.into_iter().map(Into::into).collect(),
            ..Self::default()
        }
    }

    /// Sets an environment variable for the SUMO child only:
    /// `options.env("DISPLAY", display.name())`.
    pub fn env(mut self, key: impl Into<OsString>, value: impl Into<OsString>) -> Self {
        self.env.push((key.into(), value.into()));
        self
    }

    /// The binary that will be started: the setting, else `$SUMO_BINARY` or `sumo`
    /// (`$SUMO_GUI_BINARY` or `sumo-gui` with [`gui`](Self::gui)).
    pub fn resolved_binary(&self) -> PathBuf {
        if let Some(b) = &self.binary {
            return b.clone();
        }
        let (variable, default) = if self.gui {
            (SUMO_GUI_BINARY_ENV, "sumo-gui")
        } else {
            (SUMO_BINARY_ENV, "sumo")
        };
        match std::env::var_os(variable) {
            Some(b) if !b.is_empty() => PathBuf::from(b),
            _ => PathBuf::from(default),
        }
    }
}

/// Finds `binary` as a path or on `PATH`.
pub fn find_binary(binary: &Path) -> Result<PathBuf, TraciError> {
    find_executable(binary).map_err(|detail| TraciError::SumoNotFound {
        binary: binary.display().to_string(),
        detail: detail.to_owned(),
    })
}

/// Finds `binary` as a path (if it has a directory part) or on `PATH`; the error says which.
pub(crate) fn find_executable(binary: &Path) -> Result<PathBuf, &'static str> {
    if binary.components().count() > 1 {
        return if binary.is_file() {
            Ok(binary.to_path_buf())
        } else {
            Err("no such file")
        };
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .map(|dir| dir.join(binary))
        .find(|p| p.is_file())
        .ok_or("not on PATH")
}

/// A free TCP port on 127.0.0.1 (bound and released; SUMO binds it right after).
pub fn free_loopback_port() -> std::io::Result<u16> {
    let listener = TcpListener::bind((Ipv4Addr::LOCALHOST, 0))?;
    Ok(listener.local_addr()?.port())
}

#[derive(Debug, Default)]
struct TailState {
    lines: VecDeque<String>,
    eof: bool,
}

/// The last lines of a child's stderr, filled by a reader thread.
#[derive(Debug, Default)]
struct StderrTail {
    state: Mutex<TailState>,
    eof: Condvar,
}

impl StderrTail {
    fn text(&self, wait_for_eof: Duration) -> String {
        let guard = self.state.lock().unwrap_or_else(|p| p.into_inner());
        // A dying SUMO writes its last words just before the socket closes: give the reader
        // thread a moment to see them.
        let (guard, _) = self
            .eof
            .wait_timeout_while(guard, wait_for_eof, |s| !s.eof)
            .unwrap_or_else(|p| p.into_inner());
        summarise(guard.lines.iter().map(String::as_str))
    }
}

/// Lines of SUMO's stderr shown in an error, at most.
const SHOWN_STDERR_LINES: usize = 10;

/// The part of SUMO's stderr that can explain a failure: without its echoes of TraCI
/// errors (`Answered with error to command ...`, which the client already has as
/// replies), runs of the same line said once with a count, the last
/// [`SHOWN_STDERR_LINES`] lines.
fn summarise<'a>(lines: impl Iterator<Item = &'a str>) -> String {
    let mut runs: Vec<(&str, usize)> = Vec::new();
    for line in lines.filter(|l| !l.contains("Answered with error to command")) {
        match runs.last_mut() {
            Some((last, n)) if *last == line => *n += 1,
            _ => runs.push((line, 1)),
        }
    }
    let skip = runs.len().saturating_sub(SHOWN_STDERR_LINES);
    runs[skip..]
        .iter()
        .map(|(line, n)| match n {
            1 => format!("{line}\n"),
            n => format!("{line} (x{n})\n"),
        })
        .collect()
}

/// How a SUMO that is gone ended, for an error message; `external` is true for the
/// signals something outside sends (kill, Ctrl-C, a shutdown), after which SUMO's stderr
/// explains nothing.
fn describe_exit(status: ExitStatus) -> (String, bool) {
    use std::os::unix::process::ExitStatusExt as _;
    match status.signal() {
        Some(signal) => {
            let (name, external) = match signal {
                libc::SIGHUP => ("SIGHUP", true),
                libc::SIGINT => ("SIGINT", true),
                libc::SIGKILL => ("SIGKILL", true),
                libc::SIGTERM => ("SIGTERM", true),
                libc::SIGABRT => ("SIGABRT", false),
                libc::SIGSEGV => ("SIGSEGV", false),
                libc::SIGBUS => ("SIGBUS", false),
                libc::SIGFPE => ("SIGFPE", false),
                _ => ("", false),
            };
            let text = if name.is_empty() {
                format!("SUMO was killed by signal {signal}")
            } else {
                format!("SUMO was killed by signal {signal} ({name})")
            };
            (text, external)
        }
        None => (format!("SUMO exited ({status})"), false),
    }
}

/// Where SUMO's TraCI port can be reached from (see [`super::netns`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Isolation {
    /// SUMO runs in a private network namespace: its port is on a loopback of its own,
    /// reached only through the socket the launcher holds.
    PrivateNetwork,
    /// SUMO runs on this host's network: while it waits for our connection, its port is
    /// open on every interface. `reason` says why it is not isolated.
    HostNetwork { reason: String },
}

/// Set once the kernel refused a private network: later launches skip the attempt.
static NETNS_UNAVAILABLE: OnceLock<String> = OnceLock::new();
static WARNED_DISPLAY: AtomicBool = AtomicBool::new(false);

/// Why this launch cannot use a private network, if it cannot.
fn host_network_reason(options: &LaunchOptions) -> Option<String> {
    if netns::disabled_by_env() {
        return Some(format!("{} turns it off", netns::NETNS_ENV));
    }
    if let Some(reason) = NETNS_UNAVAILABLE.get() {
        return Some(reason.clone());
    }
    if options.gui {
        // sumo-gui must reach its X server: a local display (":1") is a Unix socket, which
        // works from any network namespace; "host:1" goes over TCP and would not.
        let display = options
            .env
            .iter()
            .rev()
            .find(|(k, _)| k == "DISPLAY")
            .map(|(_, v)| v.clone())
            .or_else(|| std::env::var_os("DISPLAY"))
            .unwrap_or_default();
        let shown = display.to_string_lossy();
        let host = shown.split(':').next().unwrap_or("");
        if !host.is_empty() && host != "unix" {
            if !WARNED_DISPLAY.swap(true, Ordering::Relaxed) {
                tracing::warn!(
                    "sumo-gui's TraCI port is open on every interface until we connect: its \
                     DISPLAY {shown} is on the network, out of reach of a private network \
                     namespace"
                );
            }
            return Some(format!("DISPLAY {shown} is reached over the network"));
        }
    }
    None
}

/// A running SUMO child with a TraCI server. Killed and reaped on drop.
#[derive(Debug)]
pub struct SumoProcess {
    child: Child,
    binary: String,
    port: u16,
    stderr: Arc<StderrTail>,
    isolation: Isolation,
    /// The unconnected socket inside SUMO's private network (taken by [`Self::connect`]).
    private_socket: Option<OwnedFd>,
}

impl SumoProcess {
    /// Starts SUMO with `--remote-port`, in a private network namespace where the kernel
    /// allows one (see [`super::netns`]; else on a free loopback port of this host, with a
    /// one-line warning). Does not connect: [`SumoProcess::connect`] does.
    pub fn spawn(options: &LaunchOptions) -> Result<SumoProcess, TraciError> {
        let binary = find_binary(&options.resolved_binary())?;
        let binary_name = binary.display().to_string();
        let launch_error = |message: String| TraciError::Launch {
            binary: binary_name.clone(),
            message,
            stderr_tail: String::new(),
        };
        let port = free_loopback_port().map_err(|e| launch_error(format!("no free port: {e}")))?;
        let command = || {
            let mut command = Command::new(&binary);
            command
                .envs(options.env.iter().map(|(k, v)| (k, v)))
                .args(&options.args)
                .arg("--remote-port")
                .arg(port.to_string());
            if options.gui {
                // SUMO refuses an option given twice: add only what the caller did not.
                for flag in ["--start", "--quit-on-end"] {
                    if !options.args.iter().any(|a| a == flag) {
                        command.arg(flag);
                    }
                }
            }
            command
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::piped());
            command
        };
        let spawn_failed = |e: std::io::Error| launch_error(format!("spawn failed: {e}"));
        let isolation;
        let mut private_socket = None;
        let mut child = None;
        match host_network_reason(options) {
            Some(reason) => isolation = Isolation::HostNetwork { reason },
            None => {
                let network = netns::PrivateNetwork::prepare()
                    .map_err(|e| launch_error(format!("socket pair: {e}")))?;
                let mut private = command();
                network.install(&mut private);
                let spawned = private.spawn();
                match (spawned, network.receive()) {
                    (Ok(c), netns::Received::Socket(socket)) => {
                        child = Some(c);
                        private_socket = Some(socket);
                        isolation = Isolation::PrivateNetwork;
                    }
                    (Err(_), netns::Received::Failed(failure)) => {
                        let reason = format!("no private network namespace ({failure})");
                        if NETNS_UNAVAILABLE.set(reason.clone()).is_ok() {
                            tracing::warn!(
                                "SUMO's TraCI port is open on every interface until we \
                                 connect: {reason}; see docs/reliability.md"
                            );
                        }
                        isolation = Isolation::HostNetwork { reason };
                    }
                    (Err(e), _) => return Err(spawn_failed(e)),
                    // Cannot happen (the child runs SUMO only after sending its socket),
                    // but a SUMO we cannot reach must not be left running.
                    (Ok(mut c), other) => {
                        let _ = c.kill();
                        let _ = c.wait();
                        let why = match other {
                            netns::Received::Failed(f) => f.to_string(),
                            netns::Received::Nothing(e) => e.to_string(),
                            netns::Received::Socket(_) => String::new(),
                        };
                        return Err(launch_error(format!(
                            "started, but its private network socket did not arrive ({why})"
                        )));
                    }
                }
            }
        }
        let mut child = match child {
            Some(c) => c,
            None => command().spawn().map_err(spawn_failed)?,
        };
        let stderr = Arc::new(StderrTail::default());
        if let Some(pipe) = child.stderr.take() {
            let tail = Arc::clone(&stderr);
            std::thread::Builder::new()
                .name(format!("sumo-stderr-{port}"))
                .spawn(move || {
                    for line in BufReader::new(pipe).lines() {
                        let Ok(line) = line else { break };
                        let mut s = tail.state.lock().unwrap_or_else(|p| p.into_inner());
                        if s.lines.len() == STDERR_LINES {
                            s.lines.pop_front();
                        }
                        s.lines.push_back(line);
                    }
                    tail.state.lock().unwrap_or_else(|p| p.into_inner()).eof = true;
                    tail.eof.notify_all();
                })
                .map_err(|e| launch_error(format!("stderr reader thread: {e}")))?;
        }
        Ok(SumoProcess {
            child,
            binary: binary_name,
            port,
            stderr,
            isolation,
            private_socket,
        })
    }

    /// One attempt to connect to SUMO's TraCI server (through its private network if it has
    /// one). A refused attempt (SUMO still loading) may be repeated.
    pub async fn connect(&mut self) -> std::io::Result<TcpStream> {
        match self.isolation {
            Isolation::HostNetwork { .. } => TcpStream::connect(self.addr()).await,
            Isolation::PrivateNetwork => {
                let socket = self.private_socket.take().ok_or_else(|| {
                    std::io::Error::new(
                        std::io::ErrorKind::AlreadyExists,
                        "already connected to this SUMO",
                    )
                })?;
                if let Err(e) = netns::connect(&socket, self.port) {
                    self.private_socket = Some(socket);
                    return Err(e);
                }
                let stream = std::net::TcpStream::from(socket);
                stream.set_nonblocking(true)?;
                TcpStream::from_std(stream)
            }
        }
    }

    /// Where SUMO's port can be reached from.
    pub fn isolation(&self) -> &Isolation {
        &self.isolation
    }
    /// The TraCI port SUMO listens on (inside its private network, if it has one).
    pub fn port(&self) -> u16 {
        self.port
    }
    /// The loopback address of SUMO's TraCI server; with [`Isolation::PrivateNetwork`] that
    /// loopback is SUMO's own, so use [`SumoProcess::connect`].
    pub fn addr(&self) -> SocketAddr {
        SocketAddr::from((Ipv4Addr::LOCALHOST, self.port))
    }
    /// The binary that was started.
    pub fn binary(&self) -> &str {
        &self.binary
    }
    /// The child's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }
    /// The exit status if SUMO has exited.
    pub fn try_exit_status(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }
    /// The last lines SUMO wrote to stderr. Called when something went wrong: a SUMO that
    /// closed its socket may still be shutting down, so wait (bounded) for it to exit, then
    /// briefly for the rest of its output.
    pub fn stderr_tail(&mut self) -> String {
        let deadline = std::time::Instant::now() + Duration::from_secs(1);
        while self.try_exit_status().is_none() && std::time::Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5));
        }
        let wait = if self.try_exit_status().is_some() {
            Duration::from_millis(500)
        } else {
            Duration::ZERO
        };
        self.stderr.text(wait)
    }
    /// When SUMO is gone (a lost connection): how it ended and the part of its stderr
    /// worth showing (none after an outside kill). Waits (bounded) for it to exit.
    pub fn describe_end(&mut self) -> (Option<String>, String) {
        let tail = self.stderr_tail();
        match self.try_exit_status().map(describe_exit) {
            Some((how, true)) => (Some(how), String::new()),
            Some((how, false)) => (Some(how), tail),
            None => (None, tail),
        }
    }
    /// Waits up to `timeout` for SUMO to exit by itself, then kills it.
    pub fn finish(&mut self, timeout: Duration) {
        let deadline = std::time::Instant::now() + timeout;
        while std::time::Instant::now() < deadline {
            if self.try_exit_status().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        self.kill();
    }
    /// Kills SUMO (if still running) and reaps it.
    pub fn kill(&mut self) {
        if self.try_exit_status().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

impl Drop for SumoProcess {
    fn drop(&mut self) {
        self.kill();
    }
}
