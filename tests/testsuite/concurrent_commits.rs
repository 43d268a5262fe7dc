//! A run's MCAP and CSV traces are committed together under a lock on their folder: two runs
//! writing the same pair at once leave one run's pair, never the MCAP of one and the CSV of the
//! other.

use std::fs::File;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::support::{BIN, MINIMAL_SCENARIO, mcap_scenario, text};

/// `run s.toml -o s.mcap --csv s.csv` in `dir` with `duration` (s), started.
fn start(dir: &Path, duration: &str) -> std::process::Child {
    Command::new(BIN)
        .args(["run", "s.toml", "-o", "s.mcap", "--csv", "s.csv", "--set"])
        .arg(format!("duration={duration}"))
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

/// The duration (s) of the run that wrote the MCAP trace, and the last time (s) in the CSV.
fn pair(dir: &Path) -> (f64, f64) {
    let mcap = std::fs::read(dir.join("s.mcap")).expect("the MCAP trace");
    let scenario: serde_json::Value =
        serde_json::from_str(&mcap_scenario(&mcap)).expect("the scenario's JSON");
    let duration = scenario["duration"].as_f64().expect("a duration");
    let csv = std::fs::read_to_string(dir.join("s.csv")).expect("the CSV trace");
    let last = csv.lines().last().expect("a row");
    let t: f64 = last.split(',').next().expect("t").parse().expect("a time");
    (duration, t)
}

/// While another holds the folder's lock, a finished run waits before its traces appear; once
/// it is released, both appear.
#[test]
fn a_run_commits_only_when_it_holds_its_folders_lock() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), MINIMAL_SCENARIO).expect("write");
    let lock = File::open(dir.path()).expect("the folder");
    lock.lock().expect("the lock");
    let mut child = start(dir.path(), "0.01");
    // A 10-sample run ends within milliseconds; give it two seconds to show it waits.
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(2) {
        assert!(
            child.try_wait().expect("wait").is_none(),
            "the run ended while another held the lock"
        );
        assert!(!dir.path().join("s.mcap").exists() && !dir.path().join("s.csv").exists());
        std::thread::sleep(Duration::from_millis(50));
    }
    lock.unlock().expect("unlock");
    let out = child.wait_with_output().expect("the run ends");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(pair(dir.path()).0, 0.01);
}

/// Two runs of different lengths on the same pair of paths, started together twenty times:
/// each time, the MCAP trace and the CSV trace on disk are of the same run.
#[test]
fn two_runs_on_the_same_paths_leave_one_runs_pair() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), MINIMAL_SCENARIO).expect("write");
    for round in 0..20 {
        let a = start(dir.path(), "0.01");
        let b = start(dir.path(), "0.012");
        for child in [a, b] {
            let out = child.wait_with_output().expect("the run ends");
            assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        }
        let (duration, last) = pair(dir.path());
        // the last row is at the last sample's time, within one sample (1 ms) of the end
        assert!(
            (duration - last).abs() <= 1e-3 + 1e-12,
            "round {round}: the MCAP trace is of the {duration} s run, the CSV ends at {last} s"
        );
    }
}

/// A set of figures is renamed into place under the same lock: while another holds the
/// folder's lock, `run --plot` waits before any figure appears; once it is released, all do.
#[test]
fn a_figure_set_commits_only_when_it_holds_its_folders_lock() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), MINIMAL_SCENARIO).expect("write");
    let figures = dir.path().join("figs");
    std::fs::create_dir(&figures).expect("the folder");
    let lock = File::open(&figures).expect("the folder");
    lock.lock().expect("the lock");
    let mut child = Command::new(BIN)
        .args(["run", "s.toml", "--no-trace", "--plot", "figs"])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let svgs = || {
        std::fs::read_dir(&figures)
            .expect("the folder")
            .filter_map(Result::ok)
            .filter(|e| e.path().extension().is_some_and(|x| x == "svg"))
            .count()
    };
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(2) {
        assert!(
            child.try_wait().expect("wait").is_none(),
            "the run ended while another held the lock"
        );
        assert_eq!(svgs(), 0, "a figure appeared while another held the lock");
        std::thread::sleep(Duration::from_millis(50));
    }
    lock.unlock().expect("unlock");
    let out = child.wait_with_output().expect("the run ends");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(svgs() >= 4, "{} figures", svgs());
}
