//! `usm-cli` end to end on which controller ran: `--controller` is what the trace, its metrics
//! and a re-run of its scenario say; defaults that depend on the sample time follow the
//! controller that runs; a diverging closed loop is an error, not a result, whose message says
//! what to try; a trace beyond its size limit is refused before the run simulates.

use std::path::Path;
use std::process::{Command, Output};

use crate::support::{
    BIN, configs, files_in, json_stdout, mcap_messages, mcap_scenario, text, usm,
};

/// The trace's `scenario` metadata (JSON text) and its `/usm/metrics` message.
fn scenario_and_metrics(mcap_path: &Path) -> (String, serde_json::Value) {
    let bytes = std::fs::read(mcap_path).expect("the trace was written");
    let metrics = mcap_messages(&bytes, "/usm/metrics").pop();
    (mcap_scenario(&bytes), metrics.expect("a metrics message"))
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
    let report = json_stdout(&out);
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
    let again = json_stdout(&again);
    assert_eq!(again["controller"], "ismc");
    assert_eq!(again["metrics"], report["metrics"]);

    // The file's own controller gives other metrics: the comparison above can fail.
    let nn = usm(
        &["run", paper, "--set", short, "--no-trace", "--json"],
        dir.path(),
    );
    assert!(nn.status.success(), "{}", text(&nn.stderr));
    let nn = json_stdout(&nn);
    assert_eq!(nn["metrics"]["controller"], "ismc-nn");
    assert_ne!(nn["metrics"]["e_rms"], report["metrics"]["e_rms"]);
}

/// A Dormand-Prince scenario whose two controllers have different sample times: ISMC-NN
/// `ts_nn`, the PID `ts_pid`. `h_min` is left to its default, `Ts / 1000` of the controller
/// that runs (SimConfig's documented default).
fn two_rates(ts_nn: f64, ts_pid: f64) -> String {
    let paper = crate::support::shipped("paper-pid.toml");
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
    let printed = json_stdout(&check);
    let h_min = printed["sim"]["h_min"].as_f64().expect("h_min");
    assert!((h_min - 1e-5).abs() < 1e-17, "h_min = {h_min:e}");

    let compare = usm(
        &["compare", "rates.toml", "--controllers", "pid", "--json"],
        dir.path(),
    );
    assert!(compare.status.success(), "{}", text(&compare.stderr));
    let compare = json_stdout(&compare);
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
    let run = json_stdout(&run);
    assert_eq!(compare["results"][0]["controller"], "pid");
    assert_eq!(compare["results"][0]["metrics"], run["metrics"]);
    assert_eq!(run["metrics"]["samples"], 4001, "0.02 s / 5 us + 1");
}

/// The time `t = ... s` a divergence message names.
fn time_in(message: &str) -> f64 {
    let at = message.find("t = ").expect("names the time") + 4;
    let rest = &message[at..];
    let end = rest.find(" s").expect("the time in s");
    rest[..end].parse().expect("a number")
}

/// `--set controller.ismc-nn.ts=0.1` on the paper scenario: the loop is unstable at that rate
/// (the state passes 1e170 mm within 5 s). Exit 1, a message with the time (a sample time:
/// a multiple of 0.1 s, inside the 5 s run), the setting used and what to try; no trace and no
/// temporary file; no metrics on stdout, also with --json.
#[test]
fn a_diverging_run_is_exit_1_and_leaves_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    for json in [false, true] {
        let mut args = vec![
            "run",
            paper.to_str().expect("utf-8"),
            "--set",
            "controller.ismc-nn.ts=0.1",
            "-o",
            "d.mcap",
            "--csv",
            "d.csv",
        ];
        if json {
            args.push("--json");
        }
        let out = usm(&args, dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(out.stdout.is_empty(), "printed: {}", text(&out.stdout));
        assert!(err.contains("diverged"), "{err}");
        let t = time_in(&err);
        assert!(t > 0.0 && t <= 5.0, "t = {t}: {err}");
        assert!(((t / 0.1) - (t / 0.1).round()).abs() < 1e-9, "t = {t}");
        assert!(err.contains("controller.ismc-nn.ts = 0.1"), "{err}");
        // 1e6 (1 mm + the sine's 1 mm amplitude + x0 = 0)
        assert!(err.contains("position x = "), "{err}");
        assert!(err.contains("bound 2.000e6 mm"), "{err}");
        assert!(err.contains("smaller"), "says what to try: {err}");
        let left = files_in(dir.path());
        assert!(left.is_empty(), "left behind: {left:?}");
    }
}

/// `compare` with one controller diverging: the others' results are printed, the diverged one is
/// named with its time, and the exit status is 1. Here ISMC-NN and ISMC diverge at
/// ts = 0.1 s, and the PID (at its own 1e-4 s) runs.
#[test]
fn compare_reports_a_diverged_controller_and_the_others() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper_pid = configs().join("paper-pid.toml");
    let paper_pid = paper_pid.to_str().expect("utf-8");
    let set = [
        "--set",
        "controller.ismc-nn.ts=0.1",
        "--set",
        "duration=1.5",
    ];
    let mut args = vec!["compare", paper_pid, "--json"];
    args.extend_from_slice(&set);
    let out = usm(&args, dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let report = json_stdout(&out);
    let results = report["results"].as_array().expect("results");
    let by_name = |name: &str| {
        results
            .iter()
            .find(|r| r["controller"] == name)
            .unwrap_or_else(|| panic!("no {name} in {report}"))
    };
    let pid = by_name("pid");
    assert!(
        pid["metrics"]["e_ss"].as_f64().expect("e_ss") < 1e-2,
        "{pid}"
    );
    for name in ["ismc-nn", "ismc"] {
        let r = by_name(name);
        assert!(r.get("metrics").is_none(), "{r}");
        let t = r["diverged"]["t"].as_f64().expect("diverged at t");
        assert!(t > 0.0 && t <= 1.5, "{r}");
        assert!(err.contains(&format!("{name}: ")), "{err}");
    }

    // The table too, and the same exit status.
    let mut args = vec!["compare", paper_pid];
    args.extend_from_slice(&set);
    let out = usm(&args, dir.path());
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(table.contains("pid"), "{table}");
    assert!(table.contains("diverged"), "{table}");
    assert!(files_in(dir.path()).is_empty());
}

/// Runs the binary, but gives up after `secs` seconds: a run that should be refused before it
/// simulates must not be left to simulate for hours.
fn usm_within(args: &[&str], dir: &Path, secs: u64) -> Output {
    use std::process::Stdio;
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let start = std::time::Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed().as_secs() >= secs {
            let _ = child.kill();
            let _ = child.wait();
            panic!("usm-cli {args:?} still ran after {secs} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.wait_with_output().expect("output")
}

/// The number just before `suffix` in `message`, e.g. 171 in "about 171 GB as MCAP".
fn number_before(message: &str, suffix: &str) -> f64 {
    let end = message
        .find(suffix)
        .unwrap_or_else(|| panic!("no {suffix:?} in: {message}"));
    let start = message[..end].rfind(' ').map_or(0, |i| i + 1);
    message[start..end]
        .parse()
        .unwrap_or_else(|e| panic!("{:?}: {e}", &message[start..end]))
}

/// The smallest `trace.every` that keeps at most `max` of `samples` samples (samples 0,
/// every, 2 every, ...), by search: independent of the program's arithmetic.
fn smallest_every(samples: u64, max: u64) -> u64 {
    (1..)
        .find(|every| samples.div_ceil(*every) <= max)
        .expect("some every")
}

/// `duration = 5e4` s at the paper's ts = 1e-4 s with `trace.every = 1`: 5e8 + 1 samples (5e9
/// RK4 steps, under the limit of 1e10), all of them records, a trace of about 80 GB of MCAP and
/// 180 GB of CSV. Refused with exit 2
/// before anything is simulated or written (within seconds, no file left), at `trace.every`,
/// with the records, the estimated sizes (within 25 % of those of a short run of the same
/// scenario scaled up) and what to do.
#[test]
fn a_trace_over_the_record_limit_is_refused_before_simulating() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let paper = paper.to_str().expect("utf-8");

    // The bytes per record of this scenario's traces, from a run of 0.5 s: 5001 records.
    let out = usm(
        &[
            "run",
            paper,
            "--set",
            "duration=0.5",
            "-o",
            "short.mcap",
            "--csv",
            "short.csv",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let per_record = |name: &str| {
        std::fs::metadata(dir.path().join(name))
            .expect("written")
            .len() as f64
            / 5001.0
    };
    let (mcap_per_record, csv_per_record) = (per_record("short.mcap"), per_record("short.csv"));
    std::fs::remove_file(dir.path().join("short.mcap")).expect("remove");
    std::fs::remove_file(dir.path().join("short.csv")).expect("remove");

    let samples = 500_000_001_u64; // t = 0, 1e-4, ..., 5e4 s
    let out = usm_within(
        &[
            "run",
            paper,
            "--set",
            "duration=5e4",
            "-o",
            "long.mcap",
            "--csv",
            "long.csv",
        ],
        dir.path(),
        30,
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(out.stdout.is_empty(), "printed: {}", text(&out.stdout));
    assert!(err.contains("trace.every"), "names the key: {err}");
    assert!(err.contains(&samples.to_string()), "the records: {err}");
    assert!(err.contains("100000000 records"), "the limit: {err}");
    let every = smallest_every(samples, 100_000_000);
    assert_eq!(every, 6);
    assert!(err.contains(&format!("trace.every = {every}")), "{err}");
    assert!(err.contains("--no-trace"), "{err}");
    assert!(err.contains("shorter `duration`"), "{err}");
    for (suffix, per_record) in [
        (" GB as MCAP", mcap_per_record),
        (" GB as CSV", csv_per_record),
    ] {
        let estimate = number_before(&err, suffix) * 1e9;
        let expected = per_record * samples as f64;
        assert!(
            (estimate / expected - 1.0).abs() < 0.25,
            "{suffix}: {estimate:e} B estimated, {expected:e} B expected: {err}"
        );
    }
    let left = files_in(dir.path());
    assert!(left.is_empty(), "left behind: {left:?}");

    // A CSV alone is a trace too.
    let out = usm_within(
        &[
            "run",
            paper,
            "--set",
            "duration=5e4",
            "--no-trace",
            "--csv",
            "long.csv",
        ],
        dir.path(),
        30,
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(" GB as CSV"), "{err}");
    assert!(!err.contains(" GB as MCAP"), "no MCAP was asked for: {err}");
    assert!(files_in(dir.path()).is_empty());
}

/// The PID of paper-pid.toml with kp = 1e6 V/mm diverges within a millisecond. Over 5e4 s it
/// has 5e8 + 1 samples: with a trace, refused (exit 2); with `--no-trace`, in `compare` (which
/// writes no trace) and in `check`, the trace's limit does not apply: the run starts, and ends
/// at the divergence (exit 1), long before its end.
#[test]
fn no_trace_and_compare_are_not_held_to_the_trace_limit() {
    let dir = tempfile::tempdir().expect("temp dir");
    let pid = configs().join("paper-pid.toml");
    let pid = pid.to_str().expect("utf-8");
    let set = ["--set", "duration=5e4", "--set", "controller.pid.kp=1e6"];
    let with = |args: &[&str]| {
        let mut all = args.to_vec();
        all.extend_from_slice(&set);
        usm_within(&all, dir.path(), 60)
    };
    let traced = with(&["run", pid, "-o", "pid.mcap"]);
    assert_eq!(traced.status.code(), Some(2), "{}", text(&traced.stderr));
    assert!(text(&traced.stderr).contains("trace.every"));

    for args in [
        &["run", pid, "--no-trace"][..],
        &["compare", pid, "--controllers", "pid"][..],
    ] {
        let out = with(args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("diverged at t = "), "{args:?}: {err}");
        assert!(!err.contains("trace.every"), "{args:?}: {err}");
    }
    let check = with(&["check", pid]);
    assert!(check.status.success(), "{}", text(&check.stderr));
    assert!(files_in(dir.path()).is_empty());
}

/// What `run` checks before simulating, through the library: at `trace.every = 3` and
/// ts = 1e-4 s, 29999.9997 s is samples k = 0 ..= 299 999 997 and records k = 0, 3, ...,
/// 299 999 997: 1e8, the limit, accepted; 30000 s is k = 0 ..= 3e8 and 1e8 + 1 records,
/// refused, for an MCAP or a CSV trace, and accepted without a trace.
#[test]
fn the_record_limit_at_its_boundary() {
    use usm_scenario::parse::{self, Format, Override};
    use usm_scenario::plan::{MAX_TRACE_RECORDS, Plan, TraceTargets};

    assert_eq!(MAX_TRACE_RECORDS, 100_000_000);
    let bytes = std::fs::read(configs().join("paper.toml")).expect("paper.toml");
    let check = |duration: &str, targets: &TraceTargets| {
        let set: Vec<Override> = [format!("duration={duration}"), "trace.every=3".to_owned()]
            .iter()
            .map(|s| s.parse().expect("override"))
            .collect();
        let parsed = parse::parse(&bytes, Format::Toml, &set).expect("parses");
        let kind = parsed.scenario.controller.kind;
        Plan::new(&parsed.scenario, &parsed.source, kind, Path::new("."))
            .and_then(|plan| plan.trace_to(&parsed.source, targets.clone()))
            .map(drop)
    };
    let mcap = TraceTargets {
        mcap: Some("t.mcap".into()),
        csv: None,
    };
    let csv = TraceTargets {
        mcap: None,
        csv: Some("t.csv".into()),
    };
    for targets in [&mcap, &csv] {
        check("29999.9997", targets).expect("1e8 records: at the limit");
        let err = check("30000", targets).expect_err("1e8 + 1 records");
        assert_eq!(err.path.as_deref(), Some("trace.every"), "{err}");
        assert!(err.message.contains("100000001 records"), "{err}");
        assert!(err.message.contains("trace.every = 4"), "{err}");
    }
    check("30000", &TraceTargets::default()).expect("no trace: no limit");
}

/// The divergence message says "no trace was written" only when a trace was asked for: not
/// with `--no-trace`, nor in `compare`, which writes none.
#[test]
fn the_divergence_message_speaks_of_a_trace_only_when_one_was_asked_for() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let paper = paper.to_str().expect("utf-8");
    let set = ["--set", "controller.ismc-nn.ts=0.1"];
    for (args, asked) in [
        (&["run", paper, "-o", "d.mcap"][..], true),
        (&["run", paper, "--no-trace", "--csv", "d.csv"][..], true),
        (&["run", paper, "--no-trace"][..], false),
        (&["compare", paper, "--controllers", "ismc-nn"][..], false),
    ] {
        let mut all = args.to_vec();
        all.extend_from_slice(&set);
        let out = usm(&all, dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("diverged"), "{args:?}: {err}");
        assert_eq!(
            err.contains("no trace was written"),
            asked,
            "{args:?}: {err}"
        );
        assert!(files_in(dir.path()).is_empty());
    }
}

/// In `compare`, ISMC diverges at the `controller.ismc-nn.ts` it shares with ISMC-NN: its
/// message says that it uses that section's settings; ISMC-NN's, whose own section it is,
/// does not.
#[test]
fn ismc_s_divergence_says_whose_settings_it_uses() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper_pid = configs().join("paper-pid.toml");
    let out = usm(
        &[
            "compare",
            paper_pid.to_str().expect("utf-8"),
            "--controllers",
            "ismc-nn,ismc",
            "--set",
            "controller.ismc-nn.ts=0.1",
            "--set",
            "duration=1.5",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let line = |name: &str| {
        err.lines()
            .find(|l| l.starts_with(&format!("error: {name}: ")))
            .unwrap_or_else(|| panic!("no {name} line in: {err}"))
    };
    let shared = "ISMC uses the settings of [controller.ismc-nn]";
    assert!(line("ismc").contains(shared), "{err}");
    assert!(
        line("ismc").contains("controller.ismc-nn.ts = 0.1"),
        "{err}"
    );
    assert!(!line("ismc-nn").contains(shared), "{err}");
}

/// kp = 1.7e308 V/mm: the first error of 6e-4 mm asks for 1e305 V, and the plant's state
/// overflows to NaN within the next sample, from a state inside the divergence bounds. The
/// message gives the unstable loop as a cause beside a stiff friction model.
#[test]
fn a_state_that_overflows_within_a_sample_names_an_unstable_loop_too() {
    let dir = tempfile::tempdir().expect("temp dir");
    let pid = configs().join("paper-pid.toml");
    let out = usm(
        &[
            "run",
            pid.to_str().expect("utf-8"),
            "--no-trace",
            "--set",
            "controller.pid.kp=1.7e308",
            "--set",
            "duration=0.01",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("non-finite state"), "{err}");
    assert!(err.contains("sim.substeps"), "{err}");
    assert!(err.contains("the closed loop is unstable"), "{err}");
    assert!(err.contains("gains and its sample time `ts`"), "{err}");
}

/// A reference so large that the errors' squares overflow an f64 (|e| beyond about 1e154 mm)
/// while the state stays inside the divergence bounds (a million times that reference): the
/// sums of `e_rms`, `u_rms` become infinite. That is an error with exit 1 that names the metric
/// and leaves no trace, not a result whose `--json` shows `null` (serde_json's infinity). A
/// reference of 1e100 mm, whose squares fit, still gives finite metrics and exit 0.
#[test]
fn metrics_that_overflow_are_an_error_not_a_null() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let paper = paper.to_str().expect("utf-8");
    let run = |amplitude: &str| {
        let set = format!("reference.amplitude={amplitude}");
        usm(
            &[
                "run",
                paper,
                "--set",
                &set,
                "--set",
                "duration=0.01",
                "-o",
                "o.mcap",
                "--json",
            ],
            dir.path(),
        )
    };
    let out = run("1e200");
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err} {}", text(&out.stdout));
    assert!(out.stdout.is_empty(), "printed: {}", text(&out.stdout));
    assert!(err.contains("overflowed") && err.contains("e_rms"), "{err}");
    assert!(err.contains("no trace was written"), "{err}");
    assert!(
        files_in(dir.path()).is_empty(),
        "{:?}",
        files_in(dir.path())
    );

    let out = run("1e100");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let metrics = &json_stdout(&out)["metrics"];
    for key in ["e_rms", "e_max", "iae", "u_rms", "u_max", "u_tv"] {
        assert!(
            metrics[key].as_f64().is_some_and(f64::is_finite),
            "{key}: {metrics}"
        );
    }
}
