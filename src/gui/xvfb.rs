//! A virtual X display (Xvfb) for sumo-gui on machines without a screen: CI, servers, tests.
//!
//! Xvfb picks its own free display number and writes it to a file descriptor once it accepts
//! connections (`-displayfd`); we hand it its stdout pipe for that, so there is no guessing of
//! numbers, no race between parallel starts and no sleep. The server is stopped (SIGTERM, then
//! SIGKILL) when the [`VirtualDisplay`] is dropped, panics included.

use crate::traci::launch::find_executable;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The Xvfb binary looked up on `PATH` by default.
pub const XVFB_BINARY: &str = "Xvfb";
/// The default screen: width x height x depth. 24-bit colour so screenshots keep SUMO's colours.
pub const DEFAULT_SCREEN: &str = "1280x800x24";
/// How long Xvfb may take to report that it is ready.
const DEFAULT_START_TIMEOUT: Duration = Duration::from_secs(10);
/// How long Xvfb may take to exit after SIGTERM before it is killed.
const STOP_GRACE: Duration = Duration::from_secs(2);
/// Bytes of Xvfb's stderr quoted in an error.
const STDERR_TAIL_BYTES: u64 = 2000;

/// Why no X display could be had.
#[derive(Debug, thiserror::Error)]
pub enum DisplayError {
    /// Xvfb is not installed (and no `DISPLAY` is set, if the caller looked at it).
    #[error("no X display for sumo-gui: {what} and Xvfb ({binary:?}) was not found ({detail}); install it with `bash tools/setup.sh` (Debian package xvfb) or run under an X session")]
    XvfbNotFound {
        what: &'static str,
        binary: String,
        detail: &'static str,
    },
    /// Xvfb was found but did not come up.
    #[error("could not start Xvfb ({binary:?}): {message}{}", tail(stderr_tail))]
    Start {
        binary: String,
        message: String,
        stderr_tail: String,
    },
}

fn tail(stderr_tail: &str) -> String {
    if stderr_tail.trim().is_empty() {
        String::new()
    } else {
        format!("; Xvfb's stderr ends with:\n{}", stderr_tail.trim_end())
    }
}

/// How to start Xvfb.
#[derive(Debug, Clone)]
pub struct XvfbOptions {
    /// The binary, a path or a name on `PATH`.
    pub binary: PathBuf,
    /// Screen geometry `WIDTHxHEIGHTxDEPTH`, e.g. `1280x800x24`.
    pub screen: String,
    /// How long Xvfb may take to accept connections.
    pub start_timeout: Duration,
}

impl Default for XvfbOptions {
    fn default() -> Self {
        XvfbOptions {
            binary: PathBuf::from(XVFB_BINARY),
            screen: DEFAULT_SCREEN.to_owned(),
            start_timeout: DEFAULT_START_TIMEOUT,
        }
    }
}

/// A running Xvfb server. Stopped when dropped.
///
/// ```no_run
/// use traco_sumo::gui::VirtualDisplay;
/// use traco_sumo::traci::LaunchOptions;
/// let display = VirtualDisplay::start()?;
/// let options = LaunchOptions { gui: true, ..LaunchOptions::new(["-c", "sumo_nets/tollgate.sumocfg"]) }
///     .env("DISPLAY", display.name());
/// # Ok::<(), traco_sumo::gui::DisplayError>(())
/// ```
#[derive(Debug)]
pub struct VirtualDisplay {
    child: Child,
    name: String,
    number: u32,
}

impl VirtualDisplay {
    /// Starts Xvfb with a [`DEFAULT_SCREEN`] screen on a free display number.
    pub fn start() -> Result<VirtualDisplay, DisplayError> {
        VirtualDisplay::start_with(&XvfbOptions::default())
    }

    /// Starts Xvfb with `options` and waits until it accepts connections.
    pub fn start_with(options: &XvfbOptions) -> Result<VirtualDisplay, DisplayError> {
        let binary =
            find_executable(&options.binary).map_err(|detail| DisplayError::XvfbNotFound {
                what: "a virtual display was asked for",
                binary: options.binary.display().to_string(),
                detail,
            })?;
        let binary_name = binary.display().to_string();
        let start_error = |message: String, stderr_tail: String| DisplayError::Start {
            binary: binary_name.clone(),
            message,
            stderr_tail,
        };
        // Xvfb's log goes to an unnamed file, not a pipe: nobody reads it while all is well,
        // and a full pipe would block the server.
        let mut log = tempfile::tempfile()
            .map_err(|e| start_error(format!("log file: {e}"), String::new()))?;
        let log_for_child = log
            .try_clone()
            .map_err(|e| start_error(format!("log file: {e}"), String::new()))?;
        let mut child = Command::new(&binary)
            // fd 1 is our pipe: Xvfb writes "<number>\n" there once it is ready.
            .args(["-displayfd", "1", "-screen", "0", &options.screen])
            .args(["-nolisten", "tcp"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(log_for_child)
            .spawn()
            .map_err(|e| start_error(format!("spawn failed: {e}"), String::new()))?;

        let (sender, receiver) = mpsc::channel();
        if let Some(stdout) = child.stdout.take() {
            // A thread, because a pipe read has no timeout in std; it ends at Xvfb's first
            // line or its exit.
            std::thread::Builder::new()
                .name("xvfb-displayfd".into())
                .spawn(move || {
                    let mut line = String::new();
                    let result = BufReader::new(stdout).read_line(&mut line).map(|_| line);
                    let _ = sender.send(result);
                })
                .map_err(|e| start_error(format!("reader thread: {e}"), String::new()))?;
        }
        let failure = match receiver.recv_timeout(options.start_timeout) {
            Ok(Ok(line)) => match line.trim().parse::<u32>() {
                Ok(number) => {
                    return Ok(VirtualDisplay {
                        child,
                        name: format!(":{number}"),
                        number,
                    })
                }
                Err(_) if line.is_empty() => "Xvfb exited before it was ready".to_owned(),
                Err(_) => format!("expected a display number from -displayfd, got {line:?}"),
            },
            Ok(Err(e)) => format!("reading the display number: {e}"),
            Err(_) => format!("not ready within {:?}", options.start_timeout),
        };
        stop(&mut child);
        Err(start_error(failure, read_tail(&mut log)))
    }

    /// The display name for `DISPLAY`, e.g. `:1`.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The display number.
    pub fn number(&self) -> u32 {
        self.number
    }
    /// Xvfb's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }
}

impl Drop for VirtualDisplay {
    fn drop(&mut self) {
        stop(&mut self.child);
    }
}

/// SIGTERM first, so Xvfb removes its lock file and socket; SIGKILL if it lingers.
fn stop(child: &mut Child) {
    if child.try_wait().ok().flatten().is_some() {
        return;
    }
    if let Ok(pid) = libc::pid_t::try_from(child.id()) {
        // SAFETY: kill(2) on our own child, which has not been reaped (try_wait saw it
        // running), so the pid cannot have been reused.
        unsafe {
            libc::kill(pid, libc::SIGTERM);
        }
        let deadline = Instant::now() + STOP_GRACE;
        while Instant::now() < deadline {
            if child.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    let _ = child.kill();
    let _ = child.wait();
}

fn read_tail(log: &mut std::fs::File) -> String {
    let len = log.seek(SeekFrom::End(0)).unwrap_or(0);
    let _ = log.seek(SeekFrom::Start(len.saturating_sub(STDERR_TAIL_BYTES)));
    let mut bytes = Vec::new();
    let _ = log.read_to_end(&mut bytes);
    String::from_utf8_lossy(&bytes).into_owned()
}
