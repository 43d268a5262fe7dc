//! What a command prints and how the program ends: stdout and stderr written in one place, and
//! every failure mapped to its exit status (see `main`'s documentation).

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use usm_scenario::parse::ScenarioError;
use usm_scenario::printable::printable_lines;
use usm_sim::runner::RunError;
use usm_sim::trace::TraceError;

/// A failure and the exit status it gives.
#[derive(Debug)]
pub struct Failure {
    /// The exit status.
    pub code: u8,
    /// What to print after `error: ` (nothing when empty).
    pub message: String,
}

/// SIGPIPE's number, for the status of a closed stdout.
const SIGPIPE_NUMBER: u8 = 13;

impl Failure {
    /// A bad scenario `file` (exit status 2).
    pub fn scenario(err: ScenarioError, file: &Path) -> Self {
        Self {
            code: 2,
            message: err.in_file(file.display().to_string()).to_string(),
        }
    }

    /// A run of the scenario `file` that failed: a bad scenario 2, a signal `signal_status`
    /// (128 + its number), a closed stdout 141, anything else 1.
    pub fn run(err: RunError, file: &Path, signal_status: u8) -> Self {
        match err {
            RunError::Scenario(e) => Self::scenario(e, file),
            RunError::Interrupted { .. } => Self {
                code: signal_status,
                message: err.to_string(),
            },
            // The CSV on stdout, whose reader has gone.
            RunError::Trace(TraceError::Io { source, .. })
                if source.kind() == std::io::ErrorKind::BrokenPipe =>
            {
                Self::closed_stdout()
            }
            other => Self::io(other.to_string()),
        }
    }

    /// Bad arguments (exit status 2).
    pub fn usage(message: String) -> Self {
        Self { code: 2, message }
    }

    /// A file that cannot be read or written, or a run that failed (exit status 1).
    pub fn io(message: String) -> Self {
        Self { code: 1, message }
    }

    /// Stdout's reader has gone: end quietly with the status of a program ended by SIGPIPE.
    pub fn closed_stdout() -> Self {
        Self {
            code: 128 + SIGPIPE_NUMBER,
            message: String::new(),
        }
    }

    /// Stdout was closed when the program started (`>&-`): the status of a closed stdout,
    /// with a line that says so (nothing was done).
    pub fn stdout_closed_at_start() -> Self {
        Self {
            code: 128 + SIGPIPE_NUMBER,
            message: "stdout is closed (`>&-`), and every command reports there: nothing was \
                      done; give it a file, a pipe or /dev/null"
                .to_owned(),
        }
    }
}

/// Writes `text` to stdout (or stderr, when stdout carries a trace), its control characters
/// other than line breaks and tabs escaped; a closed stdout is
/// [`Failure::closed_stdout`], never a panic.
pub fn emit(text: &str, to_stderr: bool) -> Result<(), Failure> {
    // What a command prints quotes its inputs (names, paths, values): no control character of
    // theirs reaches the terminal, only the text's own line breaks and tabs.
    let text = printable_lines(text);
    let written = if to_stderr {
        let mut err = std::io::stderr().lock();
        err.write_all(text.as_bytes()).and_then(|()| err.flush())
    } else {
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes()).and_then(|()| out.flush())
    };
    match written {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Failure::closed_stdout()),
        Err(e) => Err(Failure::io(format!(
            "cannot write to {}: {e}",
            if to_stderr { "stderr" } else { "stdout" }
        ))),
    }
}

/// A line on stderr, its control characters other than line breaks and tabs escaped; a stderr
/// that cannot be written to is let be.
pub fn note(text: &str) {
    let _ = writeln!(std::io::stderr(), "{}", printable_lines(text));
}

/// The program's exit: `error: MESSAGE` on stderr for a failure, and its status.
pub fn exit(result: Result<(), Failure>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            if !failure.message.is_empty() {
                note(&format!("error: {}", failure.message));
            }
            ExitCode::from(failure.code)
        }
    }
}
