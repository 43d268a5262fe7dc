//! The trace's rows against what they must hold, computed here from the rows themselves and
//! the scenario's definitions rather than compared with the program's own output: the paper
//! scenario's metrics recomputed from its CSV, and byte-identical traces of a seeded random
//! scenario.

use std::collections::HashMap;
use std::f64::consts::TAU;
use std::path::Path;
use std::process::Output;

use crate::support::{configs, text};

/// `usm-cli ARGS...` run in `dir`, which must succeed.
fn usm(args: &[&str], dir: &Path) -> Output {
    let out = crate::support::usm(args, dir);
    assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
    out
}

/// The CSV's columns by name, each a column of numbers (an empty cell is NaN).
fn columns(csv: &str) -> HashMap<String, Vec<f64>> {
    let mut lines = csv.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_owned)
        .collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{line}");
        for (col, cell) in cols.iter_mut().zip(cells) {
            col.push(if cell.is_empty() {
                f64::NAN
            } else {
                cell.parse().expect("a number")
            });
        }
    }
    header.into_iter().zip(cols).collect()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// `run configs/paper.toml --csv`: configs/paper.toml sets x_d = offset + A sin(2 pi f t + phase)
/// with A = 1 mm, f = 1 Hz, phase = 0, offset = 0, Ts = 1e-4 s for 5 s, no output limits, t_settle = 1 s. From the rows: t_k = k Ts;
/// x_ref = sin(2 pi t), x_ref' = 2 pi cos(2 pi t) at each row's t; e = x - x_ref; u = u_cmd (no
/// limits); and the metrics as docs/design.md §5 and docs/metrics.md define them: e_ss = max |e|
/// for t >= 1 s (docs/traces.md's Python recipe), e_max, e_rms = sqrt(mean e^2), iae = sum |e| Ts,
/// u_rms, u_max = max |u|.
#[test]
fn paper_metrics_recomputed_from_the_csv_rows() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let out = usm(
        &[
            "run",
            paper.to_str().expect("utf-8"),
            "--no-trace",
            "--csv",
            "rows.csv",
            "--json",
        ],
        dir.path(),
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let m = &report["metrics"];
    let metric = |name: &str| m[name].as_f64().unwrap_or_else(|| panic!("{name} in {m}"));
    let csv = std::fs::read_to_string(dir.path().join("rows.csv")).expect("the CSV");
    let c = columns(&csv);
    let ts = 1e-4;
    let n = c["t"].len();
    assert_eq!(n, 50_001, "5 s / 1e-4 s + 1 rows");
    assert_eq!(metric("samples"), n as f64);

    let mut e = Vec::with_capacity(n);
    for (k, &t) in c["t"].iter().enumerate() {
        assert!((t - k as f64 * ts).abs() < 1e-12, "row {k}: t = {t}");
        let x_ref = (TAU * t).sin();
        assert!((c["x_ref"][k] - x_ref).abs() < 1e-12, "row {k}: x_ref");
        assert!(
            (c["v_ref"][k] - TAU * (TAU * t).cos()).abs() < 1e-11,
            "row {k}: v_ref"
        );
        let e_k = c["x"][k] - x_ref;
        assert!(
            (c["e"][k] - e_k).abs() < 1e-12,
            "row {k}: e = {} vs x - x_ref = {e_k}",
            c["e"][k]
        );
        assert_eq!(c["u"][k], c["u_cmd"][k], "row {k}: no limits, so u = u_cmd");
        e.push(e_k);
    }
    let t = &c["t"];
    let u = &c["u"];
    let e_ss = (0..n)
        .filter(|&k| t[k] >= 1.0)
        .map(|k| e[k].abs())
        .fold(0.0, f64::max);
    let e_max = e.iter().map(|e| e.abs()).fold(0.0, f64::max);
    let e_rms = (e.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt();
    let iae = e.iter().map(|e| e.abs()).sum::<f64>() * ts;
    let u_rms = (u.iter().map(|u| u * u).sum::<f64>() / n as f64).sqrt();
    let u_max = u.iter().map(|u| u.abs()).fold(0.0, f64::max);
    for (name, ours) in [
        ("e_ss", e_ss),
        ("e_max", e_max),
        ("e_rms", e_rms),
        ("iae", iae),
        ("u_rms", u_rms),
        ("u_max", u_max),
    ] {
        let printed = metric(name);
        assert!(
            close(ours, printed, 1e-9),
            "{name}: from the rows {ours:e}, printed {printed:e}"
        );
    }
    // e_ss is the settled band: far inside the transient's peak.
    assert!(
        e_ss > 0.0 && e_ss < e_max / 10.0,
        "e_ss {e_ss:e}, e_max {e_max:e}"
    );
}

/// `configs/realistic.toml` draws sensor and disturbance noise from its seed: the same seed
/// gives byte-identical MCAP and CSV files, another seed different ones.
#[test]
fn a_seeded_random_scenario_gives_byte_identical_traces() {
    let dir = tempfile::tempdir().expect("temp dir");
    let realistic = configs().join("realistic.toml");
    let realistic = realistic.to_str().expect("utf-8");
    for (name, seed) in [("a", "seed=0"), ("b", "seed=0"), ("c", "seed=1")] {
        let (mcap, csv) = (format!("{name}.mcap"), format!("{name}.csv"));
        usm(
            &[
                "run",
                realistic,
                "-o",
                &mcap,
                "--csv",
                &csv,
                "--set",
                "duration=0.3",
                "--set",
                seed,
            ],
            dir.path(),
        );
    }
    let read = |f: &str| std::fs::read(dir.path().join(f)).expect(f);
    assert!(
        read("a.mcap") == read("b.mcap"),
        "the same seed gave different MCAP files"
    );
    assert!(
        read("a.csv") == read("b.csv"),
        "the same seed gave different CSV files"
    );
    assert!(
        read("a.mcap") != read("c.mcap"),
        "another seed gave the same MCAP file"
    );
    assert!(
        read("a.csv") != read("c.csv"),
        "another seed gave the same CSV file"
    );
    // The difference is the noise: the first row (x_meas at t = 0) already differs, the
    // reference does not.
    let (a, c) = (
        columns(&String::from_utf8(read("a.csv")).expect("utf-8")),
        columns(&String::from_utf8(read("c.csv")).expect("utf-8")),
    );
    assert_eq!(a["x_ref"], c["x_ref"]);
    assert_ne!(a["x_meas"], c["x_meas"]);
}

/// The MCAP trace read back ([`usm_sim::trace::read::read_trace`]) holds the same samples as the
/// CSV written beside it, with the scenario and metrics of the run.
#[test]
fn an_mcap_trace_reads_back_as_its_csv() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    std::fs::write(dir.path().join("s.toml"), crate::support::MINIMAL_SCENARIO).expect("written");
    usm(
        &["run", "s.toml", "-o", "t.mcap", "--csv", "t.csv"],
        dir.path(),
    );
    let trace = usm_sim::trace::read::read_trace(&dir.path().join("t.mcap")).expect("a trace");
    let csv = columns(&std::fs::read_to_string(dir.path().join("t.csv")).expect("the CSV"));
    assert_eq!(trace.steps.len(), csv["t"].len());
    assert_eq!(trace.controller(), Some("ismc-nn"));
    assert_eq!(trace.scenario["duration"].as_f64(), Some(0.01));
    assert!(
        trace
            .metrics
            .as_ref()
            .is_some_and(|m| m.get("e_rms").is_some())
    );
    for (k, step) in trace.steps.iter().enumerate() {
        // Both are the shortest decimal of the same f64.
        assert_eq!(step.t, csv["t"][k]);
        assert_eq!(step.x, csv["x"][k]);
        assert_eq!(step.v, csv["v"][k]);
        assert_eq!(step.u, csv["u"][k]);
        assert_eq!(step.f_nn, Some(csv["f_nn"][k]).filter(|f| !f.is_nan()));
        assert_eq!(step.w.as_ref().map(Vec::len), Some(3));
        assert_eq!(step.w.as_ref().map(|w| w[1]), Some(csv["w1"][k]));
    }
    // Not an MCAP file: named so, no panic.
    let err = usm_sim::trace::read::read_trace(&dir.path().join("t.csv")).expect_err("refused");
    assert!(
        err.to_string().contains("not a readable MCAP file"),
        "{err}"
    );
}
