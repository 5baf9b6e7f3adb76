//! SIGINT and SIGTERM during a run (issue 24): the handler only raises a flag; the run looks
//! at it between frames ([`check`]), stops after the frame in flight, leaves its output
//! directory consistent and returns [`Interrupted`], which `main` turns into exit status
//! 128 + the signal's number (130 for SIGINT, 143 for SIGTERM), as a shell reports a process
//! the signal ended. A second signal ends the process at once, with the same status (for a run
//! stuck in set-up). Without [`install`] the signals keep their default action.
//!
//! No paper: command-line plumbing.

use std::fmt;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Set by the first SIGINT or SIGTERM.
static REQUESTED: AtomicBool = AtomicBool::new(false);
/// Which signal it was.
static SIGNAL: AtomicUsize = AtomicUsize::new(0);

/// The run stopped because of a signal.
#[derive(Debug, Clone, Copy)]
pub struct Interrupted {
    pub signal: i32,
}

impl Interrupted {
    /// The process's exit status: 128 + the signal's number.
    pub fn exit_code(&self) -> i32 {
        128 + self.signal
    }
}

impl fmt::Display for Interrupted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self.signal {
            2 => "SIGINT",
            15 => "SIGTERM",
            _ => "a signal",
        };
        write!(f, "interrupted ({name})")
    }
}

impl std::error::Error for Interrupted {}

/// Handles SIGINT and SIGTERM from here on: the first one raises the flag, a second one
/// exits at once.
pub fn install() -> anyhow::Result<()> {
    #[cfg(unix)]
    {
        use anyhow::Context as _;
        use signal_hook::consts::{SIGINT, SIGTERM};
        for signal in [SIGINT, SIGTERM] {
            // In this order: the shutdown looks at the flag before this signal raises it.
            signal_hook::flag::register_conditional_shutdown(signal, 128 + signal, &REQUESTED)
                .and_then(|_| signal_hook::flag::register_usize(signal, &SIGNAL, signal as usize))
                .and_then(|_| signal_hook::flag::register(signal, &REQUESTED))
                .context("installing the SIGINT/SIGTERM handler")?;
        }
    }
    Ok(())
}

/// `Err` once a signal has come.
pub fn check() -> Result<(), Interrupted> {
    if REQUESTED.load(Ordering::SeqCst) {
        return Err(Interrupted { signal: SIGNAL.load(Ordering::SeqCst) as i32 });
    }
    Ok(())
}
