//! `usm-cli` end to end on which controller ran: `--controller` is what the trace, its metrics
//! and a re-run of its scenario say; defaults that depend on the sample time follow the
//! controller that runs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_usm-cli");

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

fn usm(args: &[&str], dir: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The names of the files in `dir`, hidden ones included.
fn files_in(dir: &Path) -> Vec<std::ffi::OsString> {
    std::fs::read_dir(dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect()
}

/// The trace's `scenario` metadata (JSON text) and its `/usm/metrics` message.
fn scenario_and_metrics(mcap_path: &Path) -> (String, serde_json::Value) {
    let bytes = std::fs::read(mcap_path).expect("the trace was written");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary section");
    let index = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == "scenario")
        .expect("scenario metadata");
    let meta = mcap::read::metadata(&bytes, index).expect("metadata");
    let json = meta.metadata["json"].clone();
    let mut metrics = None;
    for message in mcap::MessageStream::new(&bytes).expect("stream") {
        let message = message.expect("message");
        if message.channel.topic == "/usm/metrics" {
            metrics = Some(serde_json::from_slice(&message.data).expect("JSON metrics"));
        }
    }
    (json, metrics.expect("a metrics message"))
}

fn json_of(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// `run configs/paper.toml --controller ismc`: the trace's scenario says `kind = "ismc"`, its
/// metrics and the `--json` report name ISMC, and re-running the embedded scenario without
/// `--controller` gives the same metrics. ISMC-NN's differ (its network learns), so the re-run
/// cannot pass by running the file's ISMC-NN.
#[test]
fn the_override_is_what_the_trace_says_ran() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let paper = paper.to_str().expect("utf-8");
    let short = "duration=1.5";
    let out = usm(
        &[
            "run",
            paper,
            "--controller",
            "ismc",
            "--set",
            short,
            "-o",
            "ismc.mcap",
            "--json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report = json_of(&out);
    assert_eq!(report["controller"], "ismc");
    assert_eq!(report["metrics"]["controller"], "ismc");
    assert!(
        report["metrics"].get("w").is_none(),
        "ISMC has no network weights"
    );

    let (scenario, metrics) = scenario_and_metrics(&dir.path().join("ismc.mcap"));
    let parsed: serde_json::Value = serde_json::from_str(&scenario).expect("JSON scenario");
    assert_eq!(parsed["controller"]["kind"], "ismc");
    assert_eq!(metrics["controller"], "ismc");
    assert_eq!(metrics, report["metrics"]);

    std::fs::write(dir.path().join("again.json"), &scenario).expect("write");
    let again = usm(&["run", "again.json", "--no-trace", "--json"], dir.path());
    assert!(again.status.success(), "{}", text(&again.stderr));
    let again = json_of(&again);
    assert_eq!(again["controller"], "ismc");
    assert_eq!(again["metrics"], report["metrics"]);

    // The file's own controller gives other metrics: the comparison above can fail.
    let nn = usm(
        &["run", paper, "--set", short, "--no-trace", "--json"],
        dir.path(),
    );
    assert!(nn.status.success(), "{}", text(&nn.stderr));
    let nn = json_of(&nn);
    assert_eq!(nn["metrics"]["controller"], "ismc-nn");
    assert_ne!(nn["metrics"]["e_rms"], report["metrics"]["e_rms"]);
}

/// A Dormand-Prince scenario whose two controllers have different sample times: ISMC-NN
/// `ts_nn`, the PID `ts_pid`. `h_min` is left to its default, `Ts / 1000` of the controller
/// that runs (SimConfig's documented default).
fn two_rates(ts_nn: f64, ts_pid: f64) -> String {
    let paper = std::fs::read_to_string(configs().join("paper-pid.toml")).expect("paper-pid.toml");
    let mut out = String::new();
    let mut section = String::new();
    for line in paper.lines() {
        if line.starts_with('[') {
            section = line.split_whitespace().next().unwrap_or("").to_owned();
        }
        let replaced = match (section.as_str(), line.split_whitespace().next()) {
            ("[controller]", Some("kind")) => "kind = \"ismc-nn\"".to_owned(),
            ("[controller.ismc-nn]", Some("ts")) => format!("ts = {ts_nn:e}"),
            ("[controller.pid]", Some("ts")) => format!("ts = {ts_pid:e}"),
            ("[sim]", Some("integrator")) => "integrator = \"dopri\"".to_owned(),
            ("[sim]", Some("substeps")) => String::new(),
            ("", Some("duration")) => "duration = 0.02".to_owned(),
            _ => line.to_owned(),
        };
        out.push_str(&replaced);
        out.push('\n');
    }
    out
}

/// `run --controller pid` on a scenario whose file names ISMC-NN: the resolved `sim.h_min` is
/// the PID's `Ts / 1000`, not ISMC-NN's.
#[test]
fn ts_defaults_follow_the_controller_that_runs() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (ts_nn, ts_pid) = (1e-4, 2e-5);
    std::fs::write(dir.path().join("rates.toml"), two_rates(ts_nn, ts_pid)).expect("write");
    for (controller, ts) in [("pid", ts_pid), ("ismc-nn", ts_nn)] {
        let out = usm(
            &[
                "run",
                "rates.toml",
                "--controller",
                controller,
                "-o",
                "rates.mcap",
            ],
            dir.path(),
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
        let (scenario, metrics) = scenario_and_metrics(&dir.path().join("rates.mcap"));
        let scenario: serde_json::Value = serde_json::from_str(&scenario).expect("JSON");
        assert_eq!(scenario["controller"]["kind"], controller);
        assert_eq!(metrics["controller"], controller);
        let h_min = scenario["sim"]["h_min"].as_f64().expect("h_min resolved");
        assert!(
            (h_min - ts / 1000.0).abs() <= 1e-12 * ts,
            "{controller}: h_min = {h_min:e}, expected {:e}",
            ts / 1000.0
        );
    }
}

/// ISMC-NN at 10 ms, the PID at 5 us: ISMC-NN's default `h_min` (10 us) would exceed the PID's
/// sample time, which `h_min` may not. `compare` and `check` resolve it per controller, so both
/// accept the scenario, and the PID's metrics in `compare` are those of `run --controller pid`.
#[test]
fn compare_and_check_resolve_each_controller_on_its_own() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("rates.toml"), two_rates(1e-2, 5e-6)).expect("write");
    let check = usm(&["check", "rates.toml", "--json"], dir.path());
    assert!(check.status.success(), "{}", text(&check.stderr));
    // check prints the file's own controller resolved: ISMC-NN's h_min.
    let printed = json_of(&check);
    let h_min = printed["sim"]["h_min"].as_f64().expect("h_min");
    assert!((h_min - 1e-5).abs() < 1e-17, "h_min = {h_min:e}");

    let compare = usm(
        &["compare", "rates.toml", "--controllers", "pid", "--json"],
        dir.path(),
    );
    assert!(compare.status.success(), "{}", text(&compare.stderr));
    let compare = json_of(&compare);
    let run = usm(
        &[
            "run",
            "rates.toml",
            "--controller",
            "pid",
            "--no-trace",
            "--json",
        ],
        dir.path(),
    );
    assert!(run.status.success(), "{}", text(&run.stderr));
    let run = json_of(&run);
    assert_eq!(compare["results"][0]["controller"], "pid");
    assert_eq!(compare["results"][0]["metrics"], run["metrics"]);
    assert_eq!(run["metrics"]["samples"], 4001, "0.02 s / 5 us + 1");
}
