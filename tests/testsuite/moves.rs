//! `usm-cli` on moves end to end: the move metrics of a point-to-point run (table, `--json`,
//! the trace's `/usm/metrics`) against the ones recomputed from its CSV rows and the S-curve's
//! closed form; the progress bar's absence off a terminal; `compare -o DIR`.

use std::path::Path;
use std::process::{Command, Output};

use crate::support::{BIN, json_stdout, mcap_messages, mcap_scenario, text, usm};

/// A jerk-limited move 0 -> 1 mm from t = 0.05 s (v_max 10 mm/s, a_max 400 mm/s^2, j_max
/// 2e4 mm/s^3) on the paper's plant, for ISMC-NN (the paper's gains) and the paper's PID.
///
/// Its plan by hand (crates/usm-plant/src/reference/p2p.rs): T_j = a_max / j_max = 0.02 s;
/// v_max j_max >= a_max^2, so T_a = T_j + v_max / a_max = 0.045 s; v_max T_a = 0.45 mm <= 1 mm,
/// so it cruises T_c = 1 / v_max - T_a = 0.055 s: the move lasts 2 T_a + T_c = 0.145 s.
const MOVE: &str = r#"
name = "move"
duration = 0.4
[plant]
a1 = 202.0
a0 = 248.4
b0 = 4940.0
[plant.friction]
model = "stribeck"
sign = "paper"
alpha0 = 1.0
alpha1 = 1.1
alpha2 = 0.5
beta1 = 20.0
beta2 = 1.5
[reference]
kind = "point-to-point"
start = 0.0
target = 1.0
t_start = 0.05
v_max = 10.0
a_max = 400.0
j_max = 20000.0
[controller]
kind = "ismc-nn"
[controller.ismc-nn]
ts = 1e-4
k1 = 10.0
k2 = 2000.0
xi1 = 800.0
xi2 = 700.0
l = [100.0, 200.0, 200.0]
gamma = 0.1
w0 = [0.0, 0.0, 0.0]
km0 = 0.0
[controller.pid]
ts = 1e-4
kp = 151.77
ki = 25304.0
kd = 0.26275
derivative_setpoint_weight = 1.0
"#;

/// The move's length by the S-curve's closed form (s).
const MOVE_TIME: f64 = 0.145;

fn json(output: &Output) -> serde_json::Value {
    assert!(output.status.success(), "{}", text(&output.stderr));
    json_stdout(output)
}

fn number(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("a number: {v}"))
}

/// The move metrics recomputed from a CSV trace of every sample, by their definitions
/// (docs/design.md §5), from the columns t, x_ref, v_ref, a_ref and x alone:
/// (t_start, move_time, settling_time, overshoot, overshoot_pct, final_error, band).
fn move_metrics_of_csv(csv: &str, band: Option<f64>) -> [Option<f64>; 7] {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (t, xr, vr, ar, x) = (col("t"), col("x_ref"), col("v_ref"), col("a_ref"), col("x"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let first = &rows[0];
    let last = rows.last().expect("rows");
    let (start, target) = (first[xr], last[xr]);
    let band = band.unwrap_or(0.01 * (target - start).abs());
    let departs = rows
        .iter()
        .position(|r| (r[xr], r[vr], r[ar]) != (first[xr], first[vr], first[ar]))
        .expect("the reference moves");
    let t_start = rows[departs - 1][t];
    // The first row of the last run of rows with the property, to the end.
    let from_end = |holds: &dyn Fn(&Vec<f64>) -> bool| {
        let outside = rows.iter().rposition(|r| !holds(r));
        match outside {
            None => Some(rows[0][t]),
            Some(i) if i + 1 < rows.len() => Some(rows[i + 1][t]),
            Some(_) => None,
        }
    };
    let arrived = from_end(&|r| r[xr] == target && r[vr] == 0.0 && r[ar] == 0.0).expect("at rest");
    let settled = from_end(&|r| (r[x] - target).abs() <= band);
    let dir = (target - start).signum();
    let overshoot = rows
        .iter()
        .map(|r| (r[x] - target) * dir)
        .fold(0.0_f64, f64::max);
    [
        Some(t_start),
        Some(arrived - t_start),
        settled.map(|s| (s - t_start).max(0.0)),
        Some(overshoot),
        Some(100.0 * overshoot / (target - start).abs()),
        Some(last[x] - target),
        Some(band),
    ]
}

fn move_metrics_of_json(m: &serde_json::Value) -> [Option<f64>; 7] {
    let f = |k: &str| m[k].as_f64();
    [
        f("t_start"),
        f("move_time"),
        f("settling_time"),
        f("overshoot"),
        f("overshoot_pct"),
        f("final_error"),
        f("band"),
    ]
}

fn assert_close(a: [Option<f64>; 7], b: [Option<f64>; 7], what: &str) {
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        match (x, y) {
            (Some(x), Some(y)) => assert!(
                (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                "{what}: field {i}: {x} against {y}"
            ),
            (None, None) => {}
            _ => panic!("{what}: field {i}: {x:?} against {y:?}"),
        }
    }
}

/// A point-to-point run's move metrics (`--json`) are those recomputed from its CSV rows, for
/// the default band (1 % of the 1 mm move) and a band set in `[metrics]`; its move time is the
/// S-curve's 0.145 s to within a sample, counted from t_start = 0.05 s; the loop settles
/// within the run; the table shows the rows, with their units.
#[test]
fn point_to_point_move_metrics_agree_with_the_csv_rows() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("move.toml"), MOVE).expect("write");
    for (controller, band) in [("ismc-nn", None), ("pid", Some(2e-4))] {
        let mut args = vec![
            "run",
            "move.toml",
            "--no-trace",
            "--csv",
            "move.csv",
            "--json",
            "--controller",
            controller,
        ];
        let set = band.map(|b| format!("metrics.band={b}"));
        if let Some(set) = &set {
            args.extend(["--set", set]);
        }
        let report = json(&usm(&args, dir.path()));
        let m = &report["metrics"]["move"];
        let csv = std::fs::read_to_string(dir.path().join("move.csv")).expect("the CSV");
        assert_close(
            move_metrics_of_json(m),
            move_metrics_of_csv(&csv, band),
            controller,
        );
        assert!((number(&m["t_start"]) - 0.05).abs() < 1e-9, "{m}");
        let move_time = number(&m["move_time"]);
        assert!(
            (MOVE_TIME..=MOVE_TIME + 1e-4 + 1e-9).contains(&move_time),
            "{controller}: {move_time}"
        );
        let settling = number(&m["settling_time"]);
        assert!(settling > 0.0 && settling < 0.35, "{controller}: {m}");
        assert_eq!((number(&m["start"]), number(&m["target"])), (0.0, 1.0));
    }
    let table = usm(&["run", "move.toml", "--no-trace"], dir.path());
    assert!(table.status.success(), "{}", text(&table.stderr));
    let out = text(&table.stdout);
    for (row, unit) in [
        ("move_time", "s"),
        ("settling_time", "s"),
        ("band", "mm"),
        ("overshoot", "mm"),
        ("overshoot_pct", "%"),
        ("final_error", "mm"),
    ] {
        assert!(
            out.lines()
                .any(|l| l.starts_with(row) && l.trim_end().ends_with(&format!(" {unit}"))),
            "{row}: {out}"
        );
    }
}

/// A reference that does not hold still at the end (the default sine) has no move metrics:
/// none in `--json`, no rows in the table; a `[metrics] band` set for it is said to be unused.
#[test]
fn a_sine_is_no_move() {
    let dir = tempfile::tempdir().expect("temp dir");
    let sine = MOVE.replace("kind = \"point-to-point\"", "kind = \"sine\"");
    let sine: String = sine
        .lines()
        .filter(|l| {
            !["start", "target", "t_start", "v_max", "a_max", "j_max"]
                .iter()
                .any(|k| l.starts_with(&format!("{k} =")))
        })
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.path().join("sine.toml"), sine).expect("write");
    let report = json(&usm(
        &[
            "run",
            "sine.toml",
            "--no-trace",
            "--json",
            "--set",
            "duration=0.05",
        ],
        dir.path(),
    ));
    assert!(report["metrics"].get("move").is_none(), "{report}");
    let table = usm(
        &[
            "run",
            "sine.toml",
            "--no-trace",
            "--set",
            "duration=0.05",
            "--set",
            "metrics.t_settle=0.01",
        ],
        dir.path(),
    );
    assert!(!text(&table.stdout).contains("settling_time"));
    assert!(table.stderr.is_empty(), "{}", text(&table.stderr));
    // A band set for it is unused, and said so (a warning: the run goes on).
    for command in ["run", "compare"] {
        let mut args = vec![
            command,
            "sine.toml",
            "--set",
            "duration=0.05",
            "--set",
            "metrics.band=0.01",
        ];
        if command == "run" {
            args.push("--no-trace");
        }
        let out = usm(&args, dir.path());
        let err = text(&out.stderr);
        assert!(out.status.success(), "{command}: {err}");
        assert_eq!(
            err.matches("warning: `metrics.band` = 0.01 mm is not used")
                .count(),
            1,
            "{command}: {err}"
        );
    }
}

/// A band that is not a finite length > 0 is refused before the run, exit 2, naming
/// `metrics.band` and what it takes.
#[test]
fn a_bad_band_is_refused_naming_the_key() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("move.toml"), MOVE).expect("write");
    for band in ["0", "-0.01", "inf", "nan"] {
        let set = format!("metrics.band={band}");
        let out = usm(
            &["run", "move.toml", "--no-trace", "--set", &set],
            dir.path(),
        );
        assert_eq!(out.status.code(), Some(2), "{band}: {}", text(&out.stderr));
        let err = text(&out.stderr);
        assert!(
            err.contains("metrics.band") && err.contains("> 0 mm"),
            "{band}: {err}"
        );
    }
}

/// The messages of an MCAP trace on `topic`, as JSON, and its scenario metadata.
fn mcap_contents(path: &Path, topic: &str) -> (Vec<serde_json::Value>, String) {
    let bytes = std::fs::read(path).expect("the MCAP trace");
    (mcap_messages(&bytes, topic), mcap_scenario(&bytes))
}

/// `compare -o DIR --csv DIR` with DIR new (its parent exists): the folder is created, and
/// said so; each controller's trace is DIR/move-<controller>.mcap and .csv; each MCAP's
/// `/usm/metrics` is the metrics printed for it, and the scenario it stores re-runs (`run`) to
/// those same metrics.
#[test]
fn compare_o_writes_each_controllers_trace_and_each_reruns_to_its_metrics() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("move.toml"), MOVE).expect("write");
    let out = usm(
        &[
            "compare",
            "move.toml",
            "-o",
            "traces",
            "--csv",
            "traces",
            "--json",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert!(err.contains("created the folder traces"), "{err}");
    let report = json(&out);
    let results = report["results"].as_array().expect("results");
    let mut names: Vec<String> = std::fs::read_dir(dir.path().join("traces"))
        .expect("the folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "move-ismc-nn.csv",
            "move-ismc-nn.mcap",
            "move-ismc.csv",
            "move-ismc.mcap",
            "move-pid.csv",
            "move-pid.mcap"
        ]
    );
    assert_eq!(results.len(), 3);
    for r in results {
        let controller = r["controller"].as_str().expect("a name");
        let mcap = format!("traces/move-{controller}.mcap");
        assert_eq!(r["trace"], serde_json::json!(mcap), "{r}");
        assert_eq!(
            r["csv"],
            serde_json::json!(format!("traces/move-{controller}.csv"))
        );
        let (metrics, scenario) = mcap_contents(&dir.path().join(&mcap), "/usm/metrics");
        assert_eq!(metrics, [r["metrics"].clone()], "{controller}");
        let rerun = dir.path().join(format!("rerun-{controller}.json"));
        std::fs::write(&rerun, scenario).expect("write");
        let again = json(&usm(
            &[
                "run",
                rerun.to_str().expect("utf-8"),
                "--no-trace",
                "--json",
            ],
            dir.path(),
        ));
        assert_eq!(again["controller"], controller);
        assert_eq!(
            again["metrics"], r["metrics"],
            "{controller} re-runs to its metrics"
        );
        assert!(r["metrics"]["move"]["move_time"].is_number(), "{r}");
    }
}

/// A comparison in which one controller fails writes no partial set: PID runs first and ends,
/// ISMC-NN then diverges (ts = 0.1 s is unstable); exit 1, saying no trace was written, and the
/// folder it created is gone again; an existing folder is left empty.
#[test]
fn a_failure_in_one_controller_leaves_no_partial_set_of_traces() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("move.toml"), MOVE).expect("write");
    std::fs::create_dir(dir.path().join("kept")).expect("mkdir");
    for folder in ["new", "kept"] {
        let out = usm(
            &[
                "compare",
                "move.toml",
                "--controllers",
                "pid,ismc-nn",
                "--set",
                "controller.ismc-nn.ts=0.1",
                "--set",
                "duration=3",
                "-o",
                folder,
                "--csv",
                folder,
            ],
            dir.path(),
        );
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("ismc-nn: the closed loop diverged"), "{err}");
        assert!(err.contains("no trace was written"), "{err}");
        // The PID's metrics are still printed.
        assert!(text(&out.stdout).contains("pid"), "{}", text(&out.stdout));
    }
    assert!(
        !dir.path().join("new").exists(),
        "the created folder is removed"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path().join("kept"))
        .expect("dir")
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// Folders that cannot take the traces are refused before anything runs: a file (exit 1), a
/// folder whose parent does not exist (exit 1), a trace name that is a folder (exit 1, named,
/// left as it is), `--csv -` (exit 2: several CSV traces cannot share stdout).
#[test]
fn compare_refuses_folders_that_cannot_take_the_traces() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("move.toml"), MOVE).expect("write");
    std::fs::create_dir_all(dir.path().join("taken/move-pid.mcap")).expect("mkdir");
    // A duration that would take far longer than any test to simulate: a refusal that comes
    // back at once came before the simulation.
    let cases: [(&[&str], i32, &str); 4] = [
        (&["-o", "move.toml"], 1, "move.toml: it is not a folder"),
        (
            &["-o", "no/such"],
            1,
            "the folder no it would be created in",
        ),
        (
            &["-o", "taken"],
            1,
            "taken/move-pid.mcap: it exists and is not a regular file",
        ),
        (&["--csv", "-"], 2, "cannot share stdout"),
    ];
    for (extra, code, says) in cases {
        let mut args = vec![
            "compare",
            "move.toml",
            "--set",
            "duration=50000",
            "--set",
            "trace.every=100000",
        ];
        args.extend_from_slice(extra);
        let out = usm(&args, dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{extra:?}: {err}");
        assert!(err.contains(says), "{extra:?}: {err}");
    }
    assert!(dir.path().join("taken/move-pid.mcap").is_dir());
    assert!(!dir.path().join("no").exists());
}

/// Counts what the sample loop tells a progress observer.
#[derive(Default)]
struct Counting {
    calls: Vec<(u64, u64)>,
}

impl usm_sim::runner::Progress for Counting {
    fn update(&mut self, done: u64, total: u64) {
        self.calls.push((done, total));
    }
}

/// Runs MOVE with ISMC-NN through the library, its CSV trace to `csv`, observed by `progress`
/// when given one (`run_staged`), by nobody otherwise (`run`).
struct LibraryRun<'a> {
    csv: &'a Path,
    progress: Option<&'a mut Counting>,
}

impl LibraryRun<'_> {
    fn call(self, parsed: usm_scenario::parse::Parsed) -> usm_sim::runner::RunOutcome {
        use usm_scenario::plan::{Plan, TraceTargets};
        use usm_sim::runner;
        let (scenario, source) = (&parsed.scenario, &parsed.source);
        let stop = std::sync::atomic::AtomicBool::new(false);
        let targets = TraceTargets {
            mcap: None,
            csv: Some(self.csv.to_owned()),
        };
        let kind = usm_scenario::scenario::ControllerKind::IsmcNn;
        let plan = Plan::new(scenario, source, kind, Path::new("."))
            .and_then(|plan| plan.trace_to(source, targets))
            .expect("the plan");
        match self.progress {
            Some(progress) => {
                runner::run_staged(plan, &stop, progress).and_then(runner::Staged::commit)
            }
            None => runner::run(plan, &stop),
        }
        .expect("the run")
    }
}

/// The loop's results are the same to the byte with and without a progress observer (its
/// metrics and its CSV trace), and the observer hears 0, 4096, 8192, ... of the 4001 * 5 =
/// 20 001 samples of a 2 s move: every PROGRESS_EVERY samples, before each, with the total.
#[test]
fn progress_only_observes_the_loop() {
    use usm_scenario::parse::{Format, parse};
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = MOVE.replace("duration = 0.4", "duration = 2.0");
    let (plain, observed) = (
        dir.path().join("plain.csv"),
        dir.path().join("observed.csv"),
    );
    let a = LibraryRun {
        csv: &plain,
        progress: None,
    }
    .call(parse(scenario.as_bytes(), Format::Toml, &[]).expect("parses"));
    let mut counting = Counting::default();
    let b = LibraryRun {
        csv: &observed,
        progress: Some(&mut counting),
    }
    .call(parse(scenario.as_bytes(), Format::Toml, &[]).expect("parses"));
    assert_eq!(a.metrics, b.metrics);
    assert_eq!(
        serde_json::to_string(&a.metrics).expect("JSON"),
        serde_json::to_string(&b.metrics).expect("JSON")
    );
    let (pa, pb) = (
        std::fs::read(&plain).expect("read"),
        std::fs::read(&observed).expect("read"),
    );
    assert!(pa.len() > 1000 && pa == pb, "the CSV traces differ");
    assert_eq!(usm_sim::runner::PROGRESS_EVERY, 4096);
    let total = 20_001;
    let expected: Vec<(u64, u64)> = (0..total).step_by(4096).map(|k| (k, total)).collect();
    assert_eq!(counting.calls, expected);
}

/// A run that takes more than a second of wall time (stopped by SIGINT after 2.5 s, by
/// timeout(1)) with stderr piped, not a terminal, writes no progress bar there: no carriage
/// return, no escape code, only the message of the interruption; with --json too.
#[test]
fn no_progress_bar_when_stderr_is_not_a_terminal() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("move.toml"), MOVE).expect("write");
    for json in [false, true] {
        let mut args = vec![
            "--preserve-status",
            "-s",
            "INT",
            "2.5",
            BIN,
            "run",
            "move.toml",
            "--no-trace",
            "--set",
            "duration=10000",
        ];
        if json {
            args.push("--json");
        }
        let out = Command::new("timeout")
            .args(&args)
            .current_dir(dir.path())
            .output()
            .expect("timeout(1) runs");
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(130), "{err}");
        assert!(
            err.starts_with("error: interrupted at t = ") && err.lines().count() == 1,
            "stderr: {err:?}"
        );
        assert!(!err.contains('\r') && !err.contains('\x1b'), "{err:?}");
        assert!(out.stdout.is_empty(), "{}", text(&out.stdout));
    }
}

/// On a terminal (a pseudo-terminal from `script`, where it exists), a run longer than a second
/// shows the bar on stderr, and Ctrl-C (SIGINT after 2.5 s) still stops it with exit 130, its
/// bar cleared before the message, and no trace or temporary file left.
#[test]
fn progress_bar_on_a_terminal_and_ctrl_c_still_cleans_up() {
    let has = |tool: &str| {
        Command::new(tool)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !(has("script") && has("timeout")) {
        eprintln!("skipped: needs script(1) and timeout(1) for a pseudo-terminal");
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("move.toml"), MOVE).expect("write");
    let command = format!(
        "timeout --preserve-status -s INT 2.5 {BIN} run move.toml -o t.mcap --set duration=1000 \
         --set trace.every=1000"
    );
    let out = Command::new("script")
        .args(["-qec", &command, "/dev/null"])
        .current_dir(dir.path())
        .output()
        .expect("script runs");
    let shown = text(&out.stdout);
    assert_eq!(out.status.code(), Some(130), "{shown}");
    assert!(
        shown.contains("ismc-nn") && shown.contains("samples"),
        "{shown:?}"
    );
    assert!(shown.contains('\r') || shown.contains('\x1b'), "{shown:?}");
    // The bar is cleared (carriage return, erase the line) before the message is printed.
    let after_bar = shown.rsplit("\r\u{1b}[2K").next().unwrap_or_default();
    assert!(
        after_bar.starts_with("error: interrupted at t = "),
        "{shown:?}"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(left, ["move.toml"], "left behind");
}

/// Ctrl-C (SIGINT after 4 s) during `compare -o DIR`: the PID (at ts = 1 ms, 1 000 000 samples,
/// about a second here) has ended, its trace complete under temporary names, and ISMC-NN
/// (10 000 000 samples, about 15 s) is running; exit 130, no trace, no temporary file, and the folder the
/// comparison created is removed again (on a machine too slow for the PID to end within 4 s,
/// the same holds).
#[test]
fn ctrl_c_during_compare_leaves_no_trace_and_no_folder() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("move.toml"), MOVE).expect("write");
    let out = Command::new("timeout")
        .args([
            "--preserve-status",
            "-s",
            "INT",
            "4",
            BIN,
            "compare",
            "move.toml",
            "--controllers",
            "pid,ismc-nn",
            "--set",
            "duration=1000",
            "--set",
            "controller.pid.ts=1e-3",
            "--set",
            "trace.every=100",
            "-o",
            "out",
            "--csv",
            "out",
        ])
        .current_dir(dir.path())
        .output()
        .expect("timeout(1) runs");
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(left, ["move.toml"], "left behind");
}

/// On a terminal (a pseudo-terminal from util-linux's `script`), the bar's estimate of the time
/// left is that of the rate the run keeps, not of the jump from 0 to where the run already is
/// when the bar appears after a second: its first estimate is at least a quarter of the time
/// the run then actually still takes (a rate estimated from that jump said "0s left" with
/// seconds to go). Skipped where `script` is not installed.
#[test]
fn the_bars_first_estimate_of_the_time_left_is_of_the_order_of_the_time_left() {
    let Ok(probe) = Command::new("script").arg("--version").output() else {
        eprintln!("skipped: no `script` to give the run a terminal");
        return;
    };
    if !probe.status.success() {
        eprintln!("skipped: `script` is not util-linux's");
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/realistic.toml");
    let log = dir.path().join("pty.log");
    // long enough to run about 10 s, several after the bar appears, however fast this build
    // simulates: a 2 s run, timed, gives the pace
    let probe_started = std::time::Instant::now();
    let probe = Command::new(BIN)
        .args(["run", config.to_str().expect("utf-8"), "--no-trace"])
        .args(["--set", "duration=2"])
        .output()
        .expect("usm-cli runs");
    assert!(probe.status.success(), "{}", text(&probe.stderr));
    let pace = probe_started.elapsed().as_secs_f64() / 2.0;
    let duration = (10.0 / pace).clamp(10.0, 4000.0).round();
    let command = format!(
        "{BIN} run {} --no-trace --set duration={duration}",
        config.display()
    );
    let started = std::time::Instant::now();
    let out = Command::new("script")
        .args(["-qec", &command])
        .arg(&log)
        .output()
        .expect("script runs");
    let total = started.elapsed().as_secs_f64();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let screen = std::fs::read_to_string(&log).expect("the terminal's log");
    // the bar's redraws, each ending "<percent>% of <n> samples, <eta> left"
    let first = screen
        .split(['\r', '\n'])
        .find_map(|line| {
            let (head, _) = line.split_once(" left")?;
            let (progress, eta) = head.rsplit_once(", ")?;
            let percent: f64 = progress
                .split('%')
                .next()?
                .rsplit(' ')
                .next()?
                .parse()
                .ok()?;
            let eta: f64 = eta.strip_suffix('s')?.parse().ok()?;
            (percent > 0.0).then_some((percent, eta))
        })
        .unwrap_or_else(|| panic!("no bar with a time left drawn: {screen:?}"));
    let (percent, eta) = first;
    // the time still to go when it was drawn, from the run's own pace
    let left = total * (1.0 - percent / 100.0);
    assert!(
        left > 2.0,
        "the run is too fast to judge the estimate ({total} s)"
    );
    assert!(
        eta >= 0.25 * left,
        "at {percent} % the bar said {eta} s left; about {left:.1} s were"
    );
}
