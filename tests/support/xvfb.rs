//! A private X display for GUI tests: `Xvfb` on a free display number (chosen by Xvfb
//! itself through `-displayfd`, so parallel tests and other users' displays never clash),
//! killed and reaped on drop. Pass [`Xvfb::display`] as `DISPLAY` to the child only; the
//! test process's own environment is left alone.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// A running Xvfb server.
pub struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    /// Starts Xvfb with one `width`x`height`x24 screen, no TCP listener; waits (at most
    /// 20 s) until it reports its display number.
    pub fn start(width: u32, height: u32) -> Result<Xvfb, String> {
        let mut child = Command::new("Xvfb")
            .args(["-displayfd", "1", "-nolisten", "tcp", "-screen", "0"])
            .arg(format!("{width}x{height}x24"))
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| format!("cannot start Xvfb (apt-get install xvfb): {e}"))?;
        let stdout = child.stdout.take().expect("piped");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        let mut server = Xvfb {
            child,
            display: String::new(),
        };
        match rx.recv_timeout(Duration::from_secs(20)) {
            Ok(line) if line.trim().parse::<u32>().is_ok() => {
                server.display = format!(":{}", line.trim());
                Ok(server)
            }
            Ok(line) => Err(format!("Xvfb reported no display number: {line:?}")),
            Err(_) => Err("Xvfb did not report a display within 20 s".into()),
        }
    }

    /// The `DISPLAY` value, e.g. `:3`.
    pub fn display(&self) -> &str {
        &self.display
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
