//! Whether stdout was closed when the process started (`usm-cli run ... >&-`).
//!
//! Before `main`, Rust's runtime opens `/dev/null` on any of the descriptors 0, 1, 2 that is
//! closed, so that nothing else is opened in their place; a program then writes its report to
//! `/dev/null` and ends with status 0, its output lost without a word. Afterwards a closed
//! stdout cannot be told from one that was given `/dev/null` read-write (as Python's
//! `subprocess.DEVNULL` does). So the descriptor is looked at earlier: from the ELF
//! `.init_array`, which the C runtime runs before it calls `main` (on Linux; elsewhere
//! [`stdout_was_closed`] is always false).

use std::sync::atomic::{AtomicBool, Ordering};

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Whether descriptor 1 (stdout) was closed when the process started.
pub fn stdout_was_closed() -> bool {
    STDOUT_CLOSED.load(Ordering::Relaxed)
}

#[cfg(target_os = "linux")]
#[allow(
    unsafe_code,
    reason = "a constructor must be placed in .init_array by hand"
)]
#[used]
#[unsafe(link_section = ".init_array")]
static LOOK_AT_STDOUT: extern "C" fn() = look_at_stdout;

/// Records whether descriptor 1 is open, before the Rust runtime's own start.
#[cfg(target_os = "linux")]
extern "C" fn look_at_stdout() {
    // SAFETY: F_GETFD reads the descriptor's flags and changes nothing; it fails (-1, EBADF)
    // only when the descriptor is not open.
    #[allow(unsafe_code, reason = "fcntl is a C function")]
    let flags = unsafe { libc::fcntl(1, libc::F_GETFD) };
    if flags == -1 {
        STDOUT_CLOSED.store(true, Ordering::Relaxed);
    }
}
