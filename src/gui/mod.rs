//! Running sumo-gui: an X display to show it on, real or virtual.
//!
//! sumo-gui is an X11 program. On a desktop it uses the session's `DISPLAY`; on a machine
//! without a screen (CI, a server, the tests) [`VirtualDisplay`] starts an Xvfb server for it.
//! Pass the display to SUMO alone with [`LaunchOptions::env`](crate::traci::LaunchOptions::env),
//! so this process's environment stays as it is.

pub mod xvfb;

pub use xvfb::{DisplayError, VirtualDisplay, XvfbOptions};

/// The X display sumo-gui will use: the session's, or a virtual one this process owns.
#[derive(Debug)]
pub enum GuiDisplay {
    /// `$DISPLAY` of this process (a desktop session, `xvfb-run`, ssh -X).
    Session(String),
    /// An Xvfb started for us, stopped when this value is dropped.
    Virtual(VirtualDisplay),
}

impl GuiDisplay {
    /// `$DISPLAY` if it is set, otherwise a new [`VirtualDisplay`]. With neither a `DISPLAY`
    /// nor Xvfb the error says to run `tools/setup.sh`.
    pub fn acquire() -> Result<GuiDisplay, DisplayError> {
        match std::env::var("DISPLAY") {
            Ok(name) if !name.is_empty() => Ok(GuiDisplay::Session(name)),
            _ => match VirtualDisplay::start() {
                Err(DisplayError::XvfbNotFound { binary, detail, .. }) => {
                    Err(DisplayError::XvfbNotFound {
                        what: "DISPLAY is not set",
                        binary,
                        detail,
                    })
                }
                other => other.map(GuiDisplay::Virtual),
            },
        }
    }

    /// The value for `DISPLAY`, e.g. `:0`.
    pub fn name(&self) -> &str {
        match self {
            GuiDisplay::Session(name) => name,
            GuiDisplay::Virtual(display) => display.name(),
        }
    }
}
