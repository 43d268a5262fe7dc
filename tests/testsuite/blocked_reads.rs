//! Inputs that never deliver (a FIFO without a writer, a pipe held open and empty): every
//! command that reads a scenario or a shard from one still ends on SIGINT, SIGTERM or SIGHUP,
//! with 128 + the signal's number, says what it was reading, and writes nothing.

use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::support::{BIN, files_in, mkfifo, wait_at_most};

/// Sends `signal` (a name for kill(1): INT, TERM, HUP) to `child` after 300 ms, then waits at
/// most 5 s for it: its exit status and stderr. A child still running then is killed and the
/// test fails.
fn signalled(mut child: Child, signal: &str, what: &str) -> (Option<i32>, String) {
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.try_wait().expect("try_wait").is_none(),
        "{what}: ended before the signal: the read did not block"
    );
    let sent = Command::new("kill")
        .args(["-s", signal, &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(sent.success());
    let sent_at = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                e.read_to_string(&mut err).expect("stderr");
            }
            return (status.code(), err);
        }
        if sent_at.elapsed() > Duration::from_secs(5) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running 5 s after SIG{signal}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `usm-cli ARGS` in `dir`, stdin empty and closed, stderr captured.
fn start(args: &[&str], dir: &Path) -> Child {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("usm-cli starts")
}

/// Every command that reads a scenario, given a FIFO without a writer: each signal ends it
/// with its status (SIGHUP 129, SIGINT 130, SIGTERM 143), naming the read it interrupted, and
/// the folder holds only the FIFO afterwards.
#[test]
fn a_scenario_fifo_without_a_writer_ends_on_a_signal() {
    let dir = tempfile::tempdir().expect("temp dir");
    mkfifo(&dir.path().join("s.toml"));
    let cases: [(&[&str], &str, i32); 7] = [
        (&["check", "s.toml"], "TERM", 143),
        (&["run", "s.toml", "-o", "t.mcap"], "INT", 130),
        (&["compare", "s.toml", "-o", "out"], "HUP", 129),
        (&["analyze", "s.toml"], "INT", 130),
        (&["sweep", "s.toml", "--csv", "sweep.csv"], "TERM", 143),
        (&["fit", "s.toml"], "INT", 130),
        (&["fit", "s.toml", "--plot", "fit.svg"], "HUP", 129),
    ];
    for (args, signal, status) in cases {
        let what = args.join(" ");
        let (code, err) = signalled(start(args, dir.path()), signal, &what);
        assert_eq!(code, Some(status), "{what}: {err}");
        assert!(err.contains("interrupted while"), "{what}: {err}");
        assert_eq!(files_in(dir.path()), ["s.toml"], "{what}: left behind");
    }
}

/// `check /dev/stdin` with stdin a pipe that is held open and never written to ends on
/// SIGTERM with 143.
#[test]
fn a_scenario_on_a_silent_pipe_ends_on_a_signal() {
    let dir = tempfile::tempdir().expect("temp dir");
    let child = Command::new(BIN)
        .args(["check", "/dev/stdin"])
        .current_dir(dir.path())
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("usm-cli starts");
    // The pipe's write end stays open (in `child.stdin`) until the child has ended.
    let (code, err) = signalled(child, "TERM", "check /dev/stdin");
    assert_eq!(code, Some(143), "{err}");
    assert!(
        err.contains("interrupted while reading the scenario /dev/stdin"),
        "{err}"
    );
}

/// `merge` with a shard that is a FIFO without a writer (after a readable one) refuses it at
/// once, before opening it (which would wait for a writer), with exit 2 and no output file.
#[test]
fn merge_of_a_fifo_without_a_writer_is_refused_at_once() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(
        dir.path().join("a.csv"),
        "# not read as a shard: the merge never gets there\n",
    )
    .expect("write");
    mkfifo(&dir.path().join("b.csv"));
    let child = start(&["merge", "a.csv", "b.csv", "-o", "out.csv"], dir.path());
    let (status, err) = wait_at_most(child, Duration::from_secs(10), "merge");
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("b.csv: it is not a regular file"), "{err}");
    let mut left = files_in(dir.path());
    left.sort();
    assert_eq!(left, ["a.csv", "b.csv"]);
}
