//! A trace depends on the scenario and its seed only: not on where the scenario file is, the
//! working directory, the clock, the time zone, the host or the user (docs/design.md §5).

use std::path::Path;
use std::process::Command;

use crate::support::{BIN, configs};

/// Runs `configs/realistic.toml` (seeded noise and disturbance) copied into `scenario_dir`,
/// from the working directory `cwd`, with the environment `env`; returns the MCAP and CSV bytes.
fn run_in(scenario_dir: &Path, cwd: &Path, env: &[(&str, &str)]) -> (Vec<u8>, Vec<u8>) {
    std::fs::create_dir_all(scenario_dir).expect("scenario dir");
    std::fs::create_dir_all(cwd).expect("working dir");
    let scenario = scenario_dir.join("realistic.toml");
    std::fs::copy(configs().join("realistic.toml"), &scenario).expect("copy the scenario");
    let mut command = Command::new(BIN);
    command
        .args(["run", scenario.to_str().expect("utf-8 path")])
        .args(["-o", "trace.mcap", "--csv", "trace.csv"])
        // Uncompressed, so that a path or a name inside the trace would show as plain bytes.
        .args([
            "--set",
            "trace.compression=\"none\"",
            "--set",
            "duration=0.2",
        ])
        .current_dir(cwd);
    for (key, value) in env {
        command.env(key, value);
    }
    let out = command.output().expect("the binary runs");
    assert!(
        out.status.success(),
        "run failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mcap = std::fs::read(cwd.join("trace.mcap")).expect("the MCAP trace");
    let csv = std::fs::read(cwd.join("trace.csv")).expect("the CSV trace");
    (mcap, csv)
}

fn contains(haystack: &[u8], needle: &str) -> bool {
    haystack
        .windows(needle.len())
        .any(|w| w == needle.as_bytes())
}

#[test]
fn a_trace_holds_no_path_clock_host_or_user() {
    let root = tempfile::tempdir().expect("temp dir");
    let a_dir = root.path().join("alpha-first-machine");
    let b_dir = root.path().join("b").join("deeper").join("second");
    let (mcap_a, csv_a) = run_in(
        &a_dir,
        &a_dir.join("out"),
        &[("TZ", "UTC"), ("LC_ALL", "C"), ("USER", "alice-user")],
    );
    let (mcap_b, csv_b) = run_in(
        &b_dir,
        &root.path().join("elsewhere"),
        &[
            ("TZ", "Pacific/Kiritimati"),
            ("LC_ALL", "C.UTF-8"),
            ("USER", "bob-operator"),
            ("HOSTNAME", "bench-rig-7"),
        ],
    );
    assert!(mcap_a == mcap_b, "the MCAP trace depends on where it ran");
    assert!(csv_a == csv_b, "the CSV trace depends on where it ran");

    let scenario_json = {
        let start = mcap_a
            .windows(8)
            .position(|w| w == b"{\"name\":")
            .expect("the scenario metadata, uncompressed");
        String::from_utf8_lossy(&mcap_a[start..start + 200]).into_owned()
    };
    assert!(
        scenario_json.contains("\"name\":\"realistic\""),
        "{scenario_json}"
    );
    for what in [
        root.path().to_str().expect("utf-8 path"),
        "alpha-first-machine",
        "deeper",
        "alice-user",
        "bob-operator",
        "bench-rig-7",
        "Kiritimati",
    ] {
        assert!(!contains(&mcap_a, what), "the MCAP trace holds {what:?}");
        assert!(!contains(&csv_a, what), "the CSV trace holds {what:?}");
    }
}
