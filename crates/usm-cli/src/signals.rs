//! The signals a command listens to: SIGINT, SIGTERM and SIGHUP stop a run at its next sample
//! (so that its temporary trace files are removed), and the program then exits with 128 + the
//! signal's number; SIGXFSZ is caught so that a write past the file size limit fails (and the
//! run cleans up) instead of ending the program.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use crate::output::Failure;

/// The flags the signal handlers set, made once in `main` and handed to each command.
pub struct Signals {
    /// Set by SIGINT, SIGTERM or SIGHUP: a run stops at its next sample.
    stop: Arc<AtomicBool>,
    /// The number of the last of those signals caught, 0 for none.
    caught: Arc<AtomicUsize>,
}

impl Signals {
    /// Installs the handlers. Where one cannot be installed, its signal keeps its default
    /// action.
    pub fn catch() -> Self {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
        let signals = Self {
            stop: Arc::new(AtomicBool::new(false)),
            caught: Arc::new(AtomicUsize::new(0)),
        };
        for signal in [SIGINT, SIGTERM, SIGHUP] {
            // The number first, so that the flag never stands without it.
            let Ok(number) = usize::try_from(signal) else {
                continue;
            };
            let _ = signal_hook::flag::register_usize(signal, Arc::clone(&signals.caught), number);
            let _ = signal_hook::flag::register(signal, Arc::clone(&signals.stop));
        }
        // Caught only so that its default action (ending the program) does not apply.
        let _ = signal_hook::flag::register(SIGXFSZ, Arc::new(AtomicBool::new(false)));
        signals
    }

    /// The flag a run watches: set, it stops at its next sample.
    pub fn stop(&self) -> &AtomicBool {
        &self.stop
    }

    /// Whether a stopping signal has been caught.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    /// The exit status for the signal caught: 128 + its number (130 if none was recorded).
    pub fn status(&self) -> u8 {
        match self.caught.load(Ordering::SeqCst) {
            0 => 130,
            n => u8::try_from(128 + n).unwrap_or(130),
        }
    }

    /// Runs `work` (a read that may block) as [`unless_stopped`] does: its result, or, when a
    /// signal comes first, the signal's status and "interrupted while {what}".
    pub fn wait_for<T: Send + 'static>(
        &self,
        what: &str,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> Result<T, Failure> {
        match unless_stopped(&self.stop, work) {
            Ok(Some(done)) => Ok(done),
            Ok(None) => Err(Failure {
                code: self.status(),
                message: format!("interrupted while {what}"),
            }),
            Err(e) => Err(Failure::io(format!(
                "cannot start the thread for {what}: {e}"
            ))),
        }
    }

    /// Stops before a command when a signal came during the parse.
    pub fn check(&self) -> Result<(), Failure> {
        if self.stopped() {
            return Err(Failure {
                code: self.status(),
                message: "interrupted before anything was run".to_owned(),
            });
        }
        Ok(())
    }
}

/// How often a wait looks at the signal flag.
const POLL: Duration = Duration::from_millis(20);

/// Runs `work` on a thread of its own and returns its result, or `None` as soon as `stop` is
/// set. An input's read can block for ever (a FIFO without a writer, a pipe that never
/// delivers), and the signal handlers only set a flag: the wait watches the flag, so that
/// SIGINT, SIGTERM and SIGHUP still end the program. A blocked thread ends with the process; a
/// panic in `work` is resumed here.
///
/// # Errors
/// The operating system's, when it cannot start a thread.
pub fn unless_stopped<T: Send + 'static>(
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send + 'static,
) -> std::io::Result<Option<T>> {
    let (done, result) = mpsc::sync_channel(1);
    let worker = std::thread::Builder::new()
        .name("read".to_owned())
        .spawn(move || {
            // The receiver is gone only when the wait has given up: nothing to tell.
            let _ = done.send(work());
        })?;
    loop {
        match result.recv_timeout(POLL) {
            Ok(value) => return Ok(Some(value)),
            Err(RecvTimeoutError::Timeout) if stop.load(Ordering::SeqCst) => return Ok(None),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => match worker.join() {
                Err(panic) => std::panic::resume_unwind(panic),
                // It sends before it ends: a thread that ended sent, or panicked.
                Ok(()) => return Ok(None),
            },
        }
    }
}
