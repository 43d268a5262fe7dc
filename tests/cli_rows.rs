//! `usm-cli` checked against its own trace rows, recomputed independently: the paper run's
//! metrics from the CSV rows as the README's Python recipe reads them (e = x - x_ref,
//! x_ref = sin(2 pi t) at each row's t, no output limits so u = u_cmd), and a seeded random
//! scenario that gives the same bytes twice and other bytes under another seed.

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

/// The CSV's rows as numbers, by column name.
fn rows(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse().expect("a number in every cell"))
                .collect()
        })
        .collect();
    (header, rows)
}

/// `configs/paper.toml` over 2 s: every row has x_ref = sin(2 pi t), e = x - x_ref and u = u_cmd
/// (no limits, no faults), and the report's e_ss, e_max, e_rms, iae, u_rms, u_max and sample
/// count are those of the rows: e_ss = max |e| over t >= 1 s, e_rms = sqrt(mean e^2),
/// iae = sum |e| Ts.
#[test]
fn the_paper_metrics_are_those_of_the_trace_rows() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let out = usm(
        &[
            "run",
            paper.to_str().expect("utf-8"),
            "--set",
            "duration=2",
            "--no-trace",
            "--csv",
            "p.csv",
            "--json",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let m = &report["metrics"];
    let csv = std::fs::read_to_string(dir.path().join("p.csv")).expect("the CSV");
    let (header, rows) = rows(&csv);
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let (t, x_ref, x, e, u, u_cmd) = (
        col("t"),
        col("x_ref"),
        col("x"),
        col("e"),
        col("u"),
        col("u_cmd"),
    );
    let ts = 1e-4;
    assert_eq!(rows.len(), 20_001, "2 s / 1e-4 s + 1 rows");
    let (mut e_ss, mut e_max, mut sum_e2, mut sum_abs_e) = (0.0_f64, 0.0_f64, 0.0, 0.0);
    let (mut sum_u2, mut u_max) = (0.0, 0.0_f64);
    for (k, r) in rows.iter().enumerate() {
        assert!(
            (r[t] - k as f64 * ts).abs() < 1e-12,
            "row {k}: t = {}",
            r[t]
        );
        let sine = (2.0 * std::f64::consts::PI * r[t]).sin();
        assert!(
            (r[x_ref] - sine).abs() < 1e-12,
            "row {k}: x_ref {}",
            r[x_ref]
        );
        assert_eq!(r[e], r[x] - r[x_ref], "row {k}: e = x - x_ref");
        assert_eq!(r[u], r[u_cmd], "row {k}: no limits, u = u_cmd");
        let abs_e = r[e].abs();
        if r[t] >= 1.0 {
            e_ss = e_ss.max(abs_e);
        }
        e_max = e_max.max(abs_e);
        sum_e2 += r[e] * r[e];
        sum_abs_e += abs_e;
        sum_u2 += r[u] * r[u];
        u_max = u_max.max(r[u].abs());
    }
    let n = rows.len() as f64;
    let close = |key: &str, ours: f64| {
        let theirs = m[key].as_f64().expect(key);
        assert!(
            (theirs - ours).abs() <= 1e-12 * ours.abs(),
            "{key}: report {theirs}, rows {ours}"
        );
    };
    assert_eq!(m["samples"], 20_001);
    close("e_ss", e_ss);
    close("e_max", e_max);
    close("e_rms", (sum_e2 / n).sqrt());
    close("iae", sum_abs_e * ts);
    close("u_rms", (sum_u2 / n).sqrt());
    close("u_max", u_max);
    // The paper's band, reached within its first second (a 1e-3 mm band is a loose bound).
    assert!(e_ss > 0.0 && e_ss < 1e-3, "e_ss = {e_ss}");
}

/// `configs/realistic.toml` (sensor noise and a noisy disturbance drawn from `seed`): two runs
/// give byte-identical MCAP and CSV traces; `seed = 1` gives another CSV, whose measured
/// positions differ at many rows.
#[test]
fn a_seeded_random_scenario_repeats_and_another_seed_differs() {
    let dir = tempfile::tempdir().expect("temp dir");
    let realistic = configs().join("realistic.toml");
    let run = |name: &str, seed: &str| {
        let (mcap, csv) = (format!("{name}.mcap"), format!("{name}.csv"));
        let seed = format!("seed={seed}");
        let out = usm(
            &[
                "run",
                realistic.to_str().expect("utf-8"),
                "--set",
                "duration=0.2",
                "--set",
                &seed,
                "-o",
                &mcap,
                "--csv",
                &csv,
            ],
            dir.path(),
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (
            std::fs::read(dir.path().join(mcap)).expect("the MCAP"),
            std::fs::read_to_string(dir.path().join(csv)).expect("the CSV"),
        )
    };
    let (mcap_a, csv_a) = run("a", "0");
    let (mcap_b, csv_b) = run("b", "0");
    let (_, csv_c) = run("c", "1");
    assert!(mcap_a == mcap_b, "the MCAP traces of one seed differ");
    assert!(csv_a == csv_b, "the CSV traces of one seed differ");
    let (header, a) = rows(&csv_a);
    let (_, c) = rows(&csv_c);
    let x_meas = header.iter().position(|h| h == "x_meas").expect("x_meas");
    assert_eq!(a.len(), c.len());
    let differing = a
        .iter()
        .zip(&c)
        .filter(|(a, c)| a[x_meas] != c[x_meas])
        .count();
    // The encoder's 0.1 um steps hide part of the noise: a third of the rows differ here.
    assert!(
        differing > a.len() / 10,
        "{differing} of {} rows differ",
        a.len()
    );
}
