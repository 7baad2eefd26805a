//! Termination signals of a run: SIGINT (Ctrl-C), SIGTERM and, on Unix, SIGHUP set the
//! run's cancel flag, so that the planner stops and returns the best verified result so far;
//! the exit code is then 128 + the signal's number (130, 143, 129). A second signal ends
//! the process at once with that code.

use signal_hook::consts::signal::{SIGINT, SIGTERM};
use signal_hook::flag;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// The signals that stop a run.
#[cfg(unix)]
pub const STOP_SIGNALS: [i32; 3] = [SIGINT, SIGTERM, signal_hook::consts::signal::SIGHUP];
/// The signals that stop a run.
#[cfg(not(unix))]
pub const STOP_SIGNALS: [i32; 2] = [SIGINT, SIGTERM];

/// The cancel flag of a run and the signal that set it.
#[derive(Clone)]
pub struct Stop {
    /// Set by the first stop signal; give it to the run control.
    pub cancel: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
    noticed: Arc<AtomicBool>,
    notice: Arc<dyn Fn(i32) + Send + Sync>,
}

impl std::fmt::Debug for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Stop")
            .field("signal", &self.signal())
            .finish_non_exhaustive()
    }
}

impl Stop {
    /// Installs the handlers of [`STOP_SIGNALS`]. `notice` is called once, by a watcher
    /// thread soon after the first signal arrives (or by [`Stop::notify`]).
    pub fn install(notice: impl Fn(i32) + Send + Sync + 'static) -> std::io::Result<Stop> {
        let stop = Stop {
            cancel: Arc::new(AtomicBool::new(false)),
            signal: Arc::new(AtomicUsize::new(0)),
            noticed: Arc::new(AtomicBool::new(false)),
            notice: Arc::new(notice),
        };
        for sig in STOP_SIGNALS {
            // The shutdown goes first: it only fires once the flag is set, by an earlier
            // signal.
            flag::register_conditional_shutdown(sig, 128 + sig, stop.cancel.clone())?;
            flag::register_usize(sig, stop.signal.clone(), sig as usize)?;
            flag::register(sig, stop.cancel.clone())?;
        }
        let watched = stop.clone();
        std::thread::Builder::new()
            .name("stop-signal".into())
            .spawn(move || loop {
                if watched.signal().is_some() {
                    watched.notify();
                    break;
                }
                std::thread::sleep(Duration::from_millis(20));
            })?;
        Ok(stop)
    }

    /// Calls the notice if a signal has arrived and it has not been called yet.
    pub fn notify(&self) {
        if let Some(sig) = self.signal() {
            if !self.noticed.swap(true, Ordering::SeqCst) {
                (self.notice)(sig);
            }
        }
    }

    /// The signal that stopped the run, if any.
    pub fn signal(&self) -> Option<i32> {
        match self.signal.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s as i32),
        }
    }

    /// The exit code of a stopped run: 128 + the signal's number (130 when the run was
    /// cancelled otherwise).
    pub fn exit_code(&self) -> u8 {
        let sig = self.signal().unwrap_or(SIGINT);
        u8::try_from(128 + sig).unwrap_or(130)
    }
}

/// The name of a stop signal (`"SIGINT"`, ...).
pub fn name(sig: i32) -> &'static str {
    signal_hook::low_level::signal_name(sig).unwrap_or("a signal")
}
