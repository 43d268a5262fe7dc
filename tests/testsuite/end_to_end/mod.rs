//! `usm-cli` end to end: the binary on the shipped scenarios, its traces read back with the
//! `mcap` crate, and a corpus of malformed scenarios.

use std::process::Command;

use crate::support::{BIN, configs, files_in, text, usm};

/// Every field docs/design.md §5 names for `usm.Step`.
const STEP_FIELDS: [&str; 18] = [
    "t",
    "x_ref",
    "v_ref",
    "a_ref",
    "x",
    "v",
    "x_meas",
    "v_est",
    "e",
    "u",
    "u_cmd",
    "friction",
    "disturbance",
    "sigma1",
    "theta",
    "km",
    "w",
    "f_nn",
];

fn steps(bytes: &[u8]) -> Vec<(u64, serde_json::Value)> {
    let mut out = Vec::new();
    for message in mcap::MessageStream::new(bytes).expect("an MCAP file") {
        let message = message.expect("a message");
        if message.channel.topic == "/usm/step" {
            let value = serde_json::from_slice(&message.data).expect("JSON");
            out.push((message.log_time, value));
        }
    }
    out
}

/// `run configs/paper.toml`: the trace has the channels, schemas and message count
/// (duration / Ts / every + 1 = 5 / 1e-4 / 1 + 1 = 50001) docs/design.md promises, log time is the
/// simulated time in ns, the scenario metadata re-runs to the same metrics, and the CSV agrees
/// with the MCAP value for value.
#[test]
fn run_paper_writes_the_promised_trace() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let out = usm(
        &[
            "run",
            paper.to_str().expect("utf-8 path"),
            "--csv",
            "paper.csv",
            "--json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON report");
    assert_eq!(report["controller"], "ismc-nn");
    // Default trace name: the scenario's stem, in the current directory.
    let mcap_path = dir.path().join("paper.mcap");
    let bytes = std::fs::read(&mcap_path).expect("paper.mcap written");

    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary section");
    let mut channels: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let schema = c.schema.as_ref().expect("a schema");
            (
                c.topic.clone(),
                c.message_encoding.clone(),
                schema.name.clone(),
                schema.encoding.clone(),
            )
        })
        .collect();
    channels.sort();
    assert_eq!(
        channels,
        [
            (
                "/usm/metrics".into(),
                "json".into(),
                "usm.Metrics".into(),
                "jsonschema".into()
            ),
            (
                "/usm/step".into(),
                "json".into(),
                "usm.Step".into(),
                "jsonschema".into()
            ),
        ]
    );
    let chunk_compression: Vec<_> = summary
        .chunk_indexes
        .iter()
        .map(|c| c.compression.clone())
        .collect();
    assert!(!chunk_compression.is_empty() && chunk_compression.iter().all(|c| c == "zstd"));

    let records = steps(&bytes);
    assert_eq!(records.len(), 50_001);
    for (k, (log_time, value)) in records.iter().enumerate().step_by(997) {
        assert_eq!(*log_time, (k as f64 * 1e-4 * 1e9).round() as u64);
        let t = value["t"].as_f64().expect("t");
        assert!((t - k as f64 * 1e-4).abs() < 1e-12);
        for field in STEP_FIELDS {
            if field == "v_est" {
                // Measured velocity: the controller estimates none, so the field is omitted.
                assert!(value.get(field).is_none());
            } else {
                assert!(value.get(field).is_some(), "sample {k} lacks {field}");
            }
        }
        assert_eq!(value["w"].as_array().map(Vec::len), Some(3));
    }
    let last = &records[records.len() - 1].1;
    assert!((last["t"].as_f64().expect("t") - 5.0).abs() < 1e-12);

    // The metrics message equals the printed metrics.
    let mut metrics = None;
    for message in mcap::MessageStream::new(&bytes).expect("stream") {
        let message = message.expect("message");
        if message.channel.topic == "/usm/metrics" {
            metrics =
                Some(serde_json::from_slice::<serde_json::Value>(&message.data).expect("JSON"));
        }
    }
    assert_eq!(metrics.as_ref(), Some(&report["metrics"]));

    // The scenario metadata is the resolved scenario: re-running it gives the same metrics.
    let index = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == "scenario")
        .expect("scenario metadata");
    let meta = mcap::read::metadata(&bytes, index).expect("metadata");
    let json = &meta.metadata["json"];
    let resolved: serde_json::Value = serde_json::from_str(json).expect("JSON scenario");
    assert_eq!(resolved["sim"]["substeps"], 10);
    assert_eq!(resolved["controller"]["ismc-nn"]["model"]["b0"], 4940.0);
    std::fs::write(dir.path().join("again.json"), json).expect("write");
    let again = usm(&["run", "again.json", "--no-trace", "--json"], dir.path());
    assert!(again.status.success(), "{}", text(&again.stderr));
    let again: serde_json::Value = serde_json::from_slice(&again.stdout).expect("JSON");
    assert_eq!(again["metrics"], report["metrics"]);

    // The CSV has the same rows and the same numbers.
    let csv = std::fs::read_to_string(dir.path().join("paper.csv")).expect("paper.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(
        header,
        [
            "t",
            "x_ref",
            "v_ref",
            "a_ref",
            "x",
            "v",
            "x_meas",
            "e",
            "u",
            "u_cmd",
            "friction",
            "disturbance",
            "sigma1",
            "theta",
            "km",
            "w0",
            "w1",
            "w2",
            "f_nn",
            "faults"
        ]
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), records.len());
    for (row, (_, value)) in rows.iter().zip(&records).step_by(1009) {
        for (name, cell) in header.iter().zip(row.split(',')) {
            let number: f64 = cell.parse().expect("a number");
            let expected = match name.strip_prefix('w') {
                Some(i) if i.chars().all(|c| c.is_ascii_digit()) => {
                    value["w"][i.parse::<usize>().expect("index")].as_f64()
                }
                // The faults' bits, omitted from the JSON when there are none.
                _ if *name == "faults" => Some(value[*name].as_f64().unwrap_or(0.0)),
                _ => value[*name].as_f64(),
            };
            assert_eq!(Some(number), expected, "column {name}");
        }
    }
}

/// Every field, v_est included, when the controller estimates the velocity from position.
#[test]
fn estimated_velocity_appears_in_the_trace() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let out = usm(
        &[
            "run",
            paper.to_str().expect("utf-8"),
            "-o",
            "est.mcap",
            "--set",
            "duration=0.01",
            "--set",
            "sensor.measure_velocity=false",
            "--set",
            "controller.ismc-nn.velocity={ estimated = { cutoff_hz = 800.0 } }",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let records = steps(&std::fs::read(dir.path().join("est.mcap")).expect("trace"));
    assert_eq!(records.len(), 101);
    for (_, value) in &records {
        for field in STEP_FIELDS {
            assert!(value.get(field).is_some(), "lacks {field}");
        }
    }
}

/// `[trace] compression` and `level` choose the chunks' compression; every choice holds the
/// same messages, and a level outside the compression's range is refused before any run.
#[test]
fn trace_compression_is_a_setting() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let paper = paper.to_str().expect("utf-8");
    let mut messages = Vec::new();
    for (compression, level, name) in [("lz4", "0", "lz4"), ("zstd", "5", "zstd"), ("none", "", "")]
    {
        let file = format!("{compression}.mcap");
        let mut args = vec![
            "run",
            paper,
            "-o",
            &file,
            "--set",
            "duration=0.2",
            "--set",
            "trace.chunk_size=65536",
        ];
        let compression_arg = format!("trace.compression=\"{compression}\"");
        let level_arg = format!("trace.level={level}");
        args.extend(["--set", &compression_arg]);
        if !level.is_empty() {
            args.extend(["--set", &level_arg]);
        }
        let out = usm(&args, dir.path());
        assert!(out.status.success(), "{}", text(&out.stderr));
        let bytes = std::fs::read(dir.path().join(&file)).expect("written");
        let summary = mcap::Summary::read(&bytes)
            .expect("summary")
            .expect("a summary section");
        assert!(
            summary.chunk_indexes.len() > 1,
            "{compression}: 64 KiB chunks"
        );
        assert!(
            summary.chunk_indexes.iter().all(|c| c.compression == name),
            "{compression}"
        );
        messages.push(steps(&bytes));
    }
    assert_eq!(messages[0].len(), 2001);
    assert!(messages[0] == messages[1] && messages[1] == messages[2]);

    for (set, expected) in [
        (
            vec!["trace.compression=\"zstd\"", "trace.level=0"],
            "1 to 22",
        ),
        (
            vec!["trace.compression=\"lz4\"", "trace.level=13"],
            "0 to 12",
        ),
        (vec!["trace.level=23"], "1 to 22"),
        (
            vec!["trace.compression=\"none\"", "trace.level=1"],
            "no level",
        ),
        (vec!["trace.chunk_size=10"], "1024 to 268435456"),
    ] {
        let mut args = vec!["run", paper, "--no-trace"];
        for s in &set {
            args.extend(["--set", s]);
        }
        let out = usm(&args, dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set:?}: {err}");
        assert!(
            err.contains("trace.") && err.contains(expected),
            "{set:?}: {err}"
        );
    }
}

/// A resolved scenario (as `check --json` prints it and a trace stores it) leaves the
/// compression level to the compression, so it re-runs under another compression with one
/// `--set`.
#[test]
fn a_resolved_scenario_takes_another_compression() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let out = usm(
        &["check", paper.to_str().expect("utf-8"), "--json"],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    std::fs::write(dir.path().join("resolved.json"), &out.stdout).expect("written");
    for compression in ["lz4", "none", "zstd"] {
        let set = format!("trace.compression=\"{compression}\"");
        let out = usm(
            &[
                "run",
                "resolved.json",
                "--no-trace",
                "--set",
                "duration=0.01",
                "--set",
                &set,
            ],
            dir.path(),
        );
        assert!(out.status.success(), "{compression}: {}", text(&out.stderr));
    }
}

/// A disk that fills up mid-run (here a file size limit, with SIGXFSZ ignored so that writes
/// fail with EFBIG): the trace writer's error ends the run with exit 1, naming the file, and
/// neither trace nor temporary file is left.
#[test]
fn a_write_error_mid_run_is_exit_1_and_leaves_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    // 2000 blocks of 512 or 1024 bytes: far below the 12 MB trace.
    let script = format!(
        "trap '' XFSZ; ulimit -f 2000; exec '{BIN}' run '{}' -o big.mcap --csv big.csv",
        paper.display()
    );
    let out = Command::new("sh")
        .args(["-c", &script])
        .current_dir(dir.path())
        .output()
        .expect("sh runs");
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("big."), "names the file: {err}");
    let left = files_in(dir.path());
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// Ctrl-C during a run that writes both traces: exit 130, and nothing is left, the files the
/// trace writer thread had open included.
#[test]
fn sigint_mid_run_is_exit_130_and_leaves_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let child = Command::new(BIN)
        .args([
            "run",
            paper.to_str().expect("utf-8"),
            "-o",
            "long.mcap",
            "--csv",
            "long.csv",
            "--set",
            "duration=600",
        ])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    // Until the temporary files exist: the run is under way.
    let started = std::time::Instant::now();
    while std::fs::read_dir(dir.path()).expect("dir").count() < 2 {
        assert!(started.elapsed().as_secs() < 30, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let out = child.wait_with_output().expect("waits");
    assert_eq!(out.status.code(), Some(130), "{}", text(&out.stderr));
    let left = files_in(dir.path());
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// The official `mcap` Python reader (`pip install mcap`, which brings LZ4 and zstd) reads a
/// trace of each compression as docs/traces.md's snippet does: the scenario metadata, every step
/// message, and the same e_ss as the run printed. The Python is `USM_PYTHON` (default
/// `python3`). Without the package the test says so and is skipped, unless
/// USM_REQUIRE_PYTHON_MCAP=1 (CI sets it), when it fails.
#[test]
fn the_python_mcap_reader_reads_the_trace() {
    let python = std::env::var("USM_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let probe = Command::new(&python)
        .args(["-c", "import mcap.reader"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        let why = format!("{python} with the mcap package (pip install mcap) is not available");
        assert!(
            std::env::var("USM_REQUIRE_PYTHON_MCAP").as_deref() != Ok("1"),
            "{why}, and USM_REQUIRE_PYTHON_MCAP=1"
        );
        eprintln!("SKIPPED the_python_mcap_reader_reads_the_trace: {why}");
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let paper = paper.to_str().expect("utf-8");
    let script = r#"
import json, sys
from mcap.reader import make_reader

with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    scenario = json.loads(next(reader.iter_metadata()).metadata["json"])
    steps = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=["/usm/step"])]
e_ss = max(abs(s["e"]) for s in steps if s["t"] >= 1.0)
print(json.dumps({"name": scenario["name"], "steps": len(steps), "e_ss": e_ss}))
"#;
    for compression in ["lz4", "zstd", "none"] {
        let set = format!("trace.compression=\"{compression}\"");
        let out = usm(
            &[
                "run",
                paper,
                "-o",
                "p.mcap",
                "--json",
                "--set",
                "duration=1.5",
                "--set",
                &set,
            ],
            dir.path(),
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let read = Command::new(&python)
            .args(["-c", script, "p.mcap"])
            .current_dir(dir.path())
            .output()
            .expect("python3 runs");
        assert!(
            read.status.success(),
            "{compression}: {}",
            text(&read.stderr)
        );
        let read: serde_json::Value = serde_json::from_slice(&read.stdout).expect("JSON");
        assert_eq!(read["name"], "paper", "{compression}");
        assert_eq!(read["steps"], 15001, "{compression}");
        assert_eq!(read["e_ss"], report["metrics"]["e_ss"], "{compression}");
    }
}

#[test]
fn same_scenario_and_seed_give_byte_identical_traces() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let paper = paper.to_str().expect("utf-8");
    for name in ["a.mcap", "b.mcap"] {
        let out = usm(
            &["run", paper, "-o", name, "--set", "duration=0.5"],
            dir.path(),
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
    }
    let a = std::fs::read(dir.path().join("a.mcap")).expect("a");
    let b = std::fs::read(dir.path().join("b.mcap")).expect("b");
    assert!(a == b, "traces differ");
}

fn compare(config: &str, extra: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = configs().join(config);
    let mut args = vec!["compare", path.to_str().expect("utf-8"), "--json"];
    args.extend_from_slice(extra);
    let out = usm(&args, dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(
        std::fs::read_dir(dir.path()).expect("dir").count(),
        0,
        "compare writes no file"
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

fn e_ss(report: &serde_json::Value, controller: &str) -> f64 {
    report["results"]
        .as_array()
        .expect("results")
        .iter()
        .find(|r| r["controller"] == controller)
        .and_then(|r| r["metrics"]["e_ss"].as_f64())
        .unwrap_or_else(|| panic!("no e_ss for {controller}"))
}

#[test]
fn compare_ranks_ismc_nn_ahead_of_ismc_on_the_paper_scenario() {
    let report = compare("paper.toml", &["--controllers", "ismc-nn,ismc"]);
    let (nn, ismc) = (e_ss(&report, "ismc-nn"), e_ss(&report, "ismc"));
    assert!(nn < ismc, "ISMC-NN e_ss {nn:e} vs ISMC {ismc:e}");
}

/// `trace.every = 10` keeps every 10th sample: duration / Ts / every + 1 = 0.5 / 1e-4 / 10 + 1
/// = 501 messages and CSV rows, at t = 0, 1 ms, 2 ms, ...
#[test]
fn decimation_keeps_every_nth_sample() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let out = usm(
        &[
            "run",
            paper.to_str().expect("utf-8"),
            "-o",
            "d.mcap",
            "--csv",
            "d.csv",
            "--set",
            "duration=0.5",
            "--set",
            "trace.every=10",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let records = steps(&std::fs::read(dir.path().join("d.mcap")).expect("trace"));
    assert_eq!(records.len(), 501);
    for (i, (log_time, value)) in records.iter().enumerate() {
        assert_eq!(*log_time, i as u64 * 1_000_000);
        assert!((value["t"].as_f64().expect("t") - i as f64 * 1e-3).abs() < 1e-12);
    }
    let csv = std::fs::read_to_string(dir.path().join("d.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 502, "a header and 501 rows");
}

/// `u` in the trace is what the plant gets, after the actuator; `u_cmd` is the controller's.
#[test]
fn trace_u_is_the_applied_voltage() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let out = usm(
        &[
            "run",
            paper.to_str().expect("utf-8"),
            "-o",
            "a.mcap",
            "--set",
            "duration=0.2",
            "--set",
            "actuator.u_max=0.3",
            "--set",
            "actuator.u_min=-0.3",
            "--set",
            "controller.ismc-nn.u_max=100.0",
            "--set",
            "controller.ismc-nn.u_min=-100.0",
            "--json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let records = steps(&std::fs::read(dir.path().join("a.mcap")).expect("trace"));
    let mut clipped = 0;
    for (_, value) in &records {
        let (u, u_cmd) = (
            value["u"].as_f64().expect("u"),
            value["u_cmd"].as_f64().expect("u_cmd"),
        );
        assert!(u.abs() <= 0.3);
        if u_cmd.abs() > 0.3 {
            assert_eq!(u, 0.3 * u_cmd.signum());
            clipped += 1;
        } else {
            assert_eq!(u, u_cmd);
        }
    }
    assert!(
        clipped > 0,
        "the reference asks for more than 0.3 V at some point"
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(report["metrics"]["u_max"].as_f64().expect("u_max") <= 0.3);
    assert!(report["metrics"]["sat_frac"].as_f64().expect("sat_frac") > 0.0);
}

/// `configs/realistic.toml` (LuGre friction, a noisy 0.1 um encoder, estimated velocity, a
/// disturbance): ISMC-NN ahead of ISMC with the same gains and of the PID with model
/// feed-forward on e_ss, by a clear margin (the file's comment gives the numbers for seeds 0-9).
#[test]
fn compare_ranks_ismc_nn_first_on_the_realistic_stage() {
    let report = compare("realistic.toml", &[]);
    let (nn, ismc, pid) = (
        e_ss(&report, "ismc-nn"),
        e_ss(&report, "ismc"),
        e_ss(&report, "pid"),
    );
    assert!(
        nn < 0.6 * ismc && nn < 0.6 * pid,
        "e_ss: ISMC-NN {nn:e}, ISMC {ismc:e}, PID {pid:e}"
    );
}

mod input;
