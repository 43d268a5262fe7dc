//! Composite learning used as docs/composite.md and `--help` describe it, at its edges: traces with
//! samples a writer left `null`, traces of the wrong kind, `--at` before a fit has two samples,
//! and a staircase the run is too short for.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::support::{configs, json_stdout, mcap_messages, mcap_scenario, text, usm};

/// 0.2 s of configs/composite.toml traced every 10th sample (201 samples) into `dir`, with the
/// `--set` overrides `set`: the MCAP and the CSV trace.
fn short_composite_run(dir: &Path, set: &[&str]) -> (PathBuf, PathBuf) {
    let scenario = configs().join("composite.toml");
    let mcap = dir.join("c.mcap");
    let csv = dir.join("c.csv");
    let mut args = vec![
        "run",
        scenario.to_str().expect("UTF-8 path"),
        "--set",
        "duration=0.2",
        "--set",
        "trace.every=10",
        "-o",
        mcap.to_str().expect("UTF-8 path"),
        "--csv",
        csv.to_str().expect("UTF-8 path"),
    ];
    for s in set {
        args.extend(["--set", s]);
    }
    let out = usm(&args, dir);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    (mcap, csv)
}

/// Writes an MCAP file at `path` with the scenario `scenario` (JSON text) and `steps` on
/// `/usm/step`, as `run` lays them out (the reader needs no more).
fn write_trace(path: &Path, scenario: &str, steps: &[serde_json::Value]) {
    let file = std::fs::File::create(path).expect("create the trace");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(file)).expect("an MCAP writer");
    let channel = w
        .add_channel(0, "/usm/step", "json", &BTreeMap::new())
        .expect("a channel");
    w.write_metadata(&mcap::records::Metadata {
        name: "scenario".to_owned(),
        metadata: BTreeMap::from([("json".to_owned(), scenario.to_owned())]),
    })
    .expect("the scenario");
    for (k, step) in steps.iter().enumerate() {
        let t_ns = (k as u64) * 1_000_000;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: k as u32,
            log_time: t_ns,
            publish_time: t_ns,
        };
        w.write_to_known_channel(&header, step.to_string().as_bytes())
            .expect("a step");
    }
    w.finish().expect("the file finished");
}

/// The parts of `fit --json` that do not name the file or count its rows.
fn fit_numbers(v: &serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "weights": v["weights"],
        "rms_error": v["rms_error"],
        "max_error": v["max_error"],
        "learned": v["learned"],
        "range": v["range"],
    })
}

/// A sample whose `u`, `u_cmd` and `x_meas` are `null` (a writer's missing values: the fit
/// uses none of them) does not refuse the trace: the fit is that of the trace as written. A
/// sample whose velocity is `null` is left out, and the text says so: the fit is then exactly
/// that of the trace without the sample.
#[test]
fn null_values_in_a_sample_do_not_refuse_the_trace() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (mcap, _) = short_composite_run(dir.path(), &[]);
    let bytes = std::fs::read(&mcap).expect("the trace");
    let scenario = mcap_scenario(&bytes);
    let steps = mcap_messages(&bytes, "/usm/step");
    assert_eq!(steps.len(), 201);

    let mut nulls = steps.clone();
    for key in ["u", "u_cmd", "x_meas"] {
        nulls[4][key] = serde_json::Value::Null;
    }
    let with_null_u = dir.path().join("null-u.mcap");
    write_trace(&with_null_u, &scenario, &nulls);
    nulls[7]["v"] = serde_json::Value::Null;
    let with_null_v = dir.path().join("null-v.mcap");
    write_trace(&with_null_v, &scenario, &nulls);
    let mut without = steps.clone();
    without.remove(7);
    let without_7 = dir.path().join("without-7.mcap");
    write_trace(&without_7, &scenario, &without);

    let fit = |path: &Path, json: bool| {
        let mut args = vec!["fit", "--from", path.to_str().expect("UTF-8 path")];
        if json {
            args.push("--json");
        }
        let out = usm(&args, dir.path());
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}: {}",
            path.display(),
            text(&out.stderr)
        );
        out
    };
    let original = fit_numbers(&json_stdout(&fit(&mcap, true)));
    assert_eq!(
        fit_numbers(&json_stdout(&fit(&with_null_u, true))),
        original
    );
    let null_v = fit_numbers(&json_stdout(&fit(&with_null_v, true)));
    assert_eq!(null_v, fit_numbers(&json_stdout(&fit(&without_7, true))));
    assert_ne!(null_v, original, "the velocity of sample 7 counts");
    // the figures of the trace draw too, around the samples without a value
    let figures = dir.path().join("figures");
    std::fs::create_dir(&figures).expect("a folder");
    let out = usm(
        &[
            "plot",
            with_null_v.to_str().expect("UTF-8 path"),
            "-o",
            figures.to_str().expect("UTF-8 path"),
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let shown = text(&fit(&with_null_v, false).stdout);
    assert!(
        shown.contains("200 velocities")
            && shown.contains("1 sample without a finite time or velocity left out"),
        "{shown}"
    );
}

/// The CSV trace given where the MCAP trace is expected is named as such, with what to give.
#[test]
fn a_csv_trace_given_to_fit_from_is_named() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (_, csv) = short_composite_run(dir.path(), &[]);
    for args in [
        &["fit", "--from", csv.to_str().expect("UTF-8 path")][..],
        &["plot", csv.to_str().expect("UTF-8 path")],
    ] {
        let out = usm(args, dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("c.csv")
                && err.contains("is a CSV trace")
                && err.contains("-o TRACE.mcap"),
            "{args:?}: {err}"
        );
    }
}

/// `--at` between the first and the second sample leaves one sample to fit over: the error
/// names --at and the earliest time that works (the second sample, t = 1 ms with every = 10
/// at Ts = 0.1 ms); at that time the fit runs. `--at` at the first and last samples, and
/// `--after` equal to `--at`, are fine.
#[test]
fn at_before_the_second_sample_names_the_second_sample() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (mcap, _) = short_composite_run(dir.path(), &[]);
    let from = mcap.to_str().expect("UTF-8 path");
    for at in ["0", "0.0005"] {
        let out = usm(&["fit", "--from", from, "--at", at], dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{at}: {err}");
        assert!(
            err.contains(&format!("--at {at}:")) && err.contains("expected --at 0.001 or later"),
            "{at}: {err}"
        );
    }
    for args in [
        &["--at", "0.001"][..],
        &["--at", "0.2"],
        &["--at", "0.1", "--after", "0.1"],
    ] {
        let mut all = vec!["fit", "--from", from, "--json"];
        all.extend_from_slice(args);
        let out = usm(&all, dir.path());
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?}: {}",
            text(&out.stderr)
        );
        let j = json_stdout(&out);
        let t = args[1].parse::<f64>().expect("a time");
        assert_eq!(j["at"]["t"], t, "{args:?}: {j}");
    }
}

/// A staircase whose round trips do not all fit in the run is warned about (`check` and
/// `run`), naming the speeds never completed and the time the last round trip ends, by hand:
/// at 1 and 2 mm/s with a_max = 100 mm/s^2, j_max = 1e4 mm/s^3 (A^2 / J = 1 mm/s), T_a = 0.02
/// and 0.03 s; round trips of 2 (2 T_a + 0.04 + 0.01) s = 0.18 and 0.22 s end at 0.17 s and
/// 0.39 s (the last hold not counted). The shipped staircase (1.35 s cycle, 10 s) is not warned
/// about.
#[test]
fn a_staircase_longer_than_the_run_is_warned_about() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = configs().join("composite-staircase.toml");
    let file = file.to_str().expect("UTF-8 path");
    let out = usm(
        &[
            "check",
            file,
            "--set",
            "reference.speeds=[1.0, 2.0]",
            "--set",
            "duration=0.3",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("warning: `reference.speeds`")
            && err.contains("end at t = 0.39 s")
            && err.contains("round trip at speeds[1] = 2 mm/s")
            && err.contains("duration at least 0.39 s"),
        "{err}"
    );
    // 1e9 mm/s (a speed in nm/s?) is never reached in 10 s at 100 mm/s^2
    let out = usm(
        &[
            "run",
            file,
            "--set",
            "reference.speeds=[1e9]",
            "--set",
            "duration=0.01",
            "--no-trace",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert!(
        err.contains("warning: `reference.speeds`") && err.contains("speeds[0] = 1e9 mm/s"),
        "{err}"
    );
    // 1000 speeds of 0.01 i mm/s: the round trips from 0.7 mm/s on end after 10 s, and the
    // speeds are named in six digits (0.7, not 0.7000000000000001)
    let speeds: Vec<String> = (1..=1000)
        .map(|i| format!("{}", 0.01 * f64::from(i)))
        .collect();
    let set = format!("reference.speeds=[{}]", speeds.join(","));
    let out = usm(&["check", file, "--set", &set], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("speeds[69] to speeds[999] (0.7 mm/s to 10 mm/s)"),
        "{err}"
    );
    let out = usm(&["check", file], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(!err.contains("reference.speeds"), "{err}");
}

/// A trace of one sample (`trace.every` longer than the run) is refused naming the file, its
/// sample count, and what would give more: the run's 101 samples (0.01 s at Ts = 0.1 ms) kept
/// every 1000th, i.e. the first alone.
#[test]
fn a_trace_of_one_sample_names_trace_every() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = usm(
        &[
            "run",
            configs()
                .join("composite.toml")
                .to_str()
                .expect("UTF-8 path"),
            "--set",
            "duration=0.01",
            "--set",
            "trace.every=1000",
            "-o",
            "one.mcap",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let out = usm(&["fit", "--from", "one.mcap"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--from one.mcap: the trace holds 1 sample(s) (trace.every = 1000: one sample in 1000 kept)")
            && err.contains("smaller `trace.every`"),
        "{err}"
    );
}

/// `composite = {}` at a 1 kHz loop (ts = 1e-3 s) is refused for the recommended 500 Hz
/// filter, a value the file never wrote: the error says where it came from and what to set
/// (below the 500 Hz Nyquist frequency, e.g. 250 Hz), and the value it suggests is accepted.
/// Likewise kappa = 2 s with max(l) = 6000 at ts = 1e-4 s: kappa <= 1 / (1e-4 * 6000) =
/// 1.667 s, the suggestion 1.66 (three digits, rounded down).
#[test]
fn a_recommended_value_refused_says_it_is_the_recommended_one() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let composite = configs().join("composite.toml");
    for (file, sets, key, says, fix) in [
        (
            &paper,
            &[
                "controller.ismc-nn.composite={}",
                "controller.ismc-nn.ts=1e-3",
            ][..],
            "filter_hz",
            "500 Hz is the recommended value, which the table takes when it does not set \
             `filter_hz`; at ts = 0.001 s, set `filter_hz` below 500 Hz, e.g. filter_hz = 250)",
            "controller.ismc-nn.composite.filter_hz=250",
        ),
        (
            &composite,
            &["controller.ismc-nn.l=[100.0, 200.0, 6000.0]"][..],
            "kappa",
            "2 s is the recommended value, which the table takes when it does not set `kappa`; \
             at these ts and l, set `kappa` = 1.66 or less)",
            "controller.ismc-nn.composite.kappa=1.66",
        ),
    ] {
        let mut args = vec!["check", file.to_str().expect("UTF-8 path")];
        for set in sets {
            args.extend(["--set", set]);
        }
        let out = usm(&args, dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{key}: {err}");
        assert!(
            err.contains(&format!("`controller.ismc-nn.composite.{key}`")) && err.contains(says),
            "{key}: {err}"
        );
        args.extend(["--set", fix]);
        let out = usm(&args, dir.path());
        assert_eq!(out.status.code(), Some(0), "{key}: {}", text(&out.stderr));
    }
    // a value the file set itself gets the error's own words only
    let out = usm(
        &[
            "check",
            composite.to_str().expect("UTF-8 path"),
            "--set",
            "controller.ismc-nn.composite.filter_hz=6000",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!err.contains("recommended"), "{err}");
}

/// On a plant without friction the least-squares floor is exactly 0, so the learned curve has
/// no ratio to it: the text says so (and gives the learned curve's error, which is not 0)
/// instead of printing `inf x the floor`; the JSON's ratios are `null`.
#[test]
fn a_floor_of_zero_has_no_ratio() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let (mcap, _) = short_composite_run(d, &["plant.friction={ model = \"none\" }"]);
    let args = |json: bool| {
        let mut a = vec![
            "fit",
            "--from",
            mcap.to_str().expect("UTF-8 path"),
            "--at",
            "0.2",
            "--after",
            "0.1",
        ];
        if json {
            a.push("--json");
        }
        usm(&a, d)
    };
    let out = args(false);
    let report = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(!report.contains("inf"), "{report}");
    assert_eq!(
        report.matches("no ratio to a floor of 0").count(),
        2,
        "the range measure and the worst from --after: {report}"
    );
    let out = args(true);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let v = json_stdout(&out);
    assert_eq!(v["range"]["floor"]["rms_error"], 0.0, "{v}");
    assert!(
        v["range"]["learned"]["rms_error"].as_f64() > Some(0.0),
        "{v}"
    );
    assert!(v["range"]["ratio"].is_null(), "{v}");
    assert!(v["after"]["ratio"].is_null(), "{v}");
}
