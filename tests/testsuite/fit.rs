//! `usm-cli fit`: the least-squares weights of the jump-basis network (Fig. 4), its JSON,
//! `--from` a run's trace against an independent solution over the same samples, scenarios
//! with `--set`, and bad input refused with exit status 2.

use std::path::Path;

use crate::support::{configs, json_stdout, mcap_messages, text, usm};
use serde_json::Value;

/// Eq. (2) with the paper's parameters and sign, written out here.
fn stribeck(v: f64) -> f64 {
    let s = v.abs();
    let sign = if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    };
    (1.0 + 1.1 * (-20.0 * s).exp() + 0.5 * (1.0 - (-1.5 * s).exp())) * sign
}

/// phi_i(v) = (1 - exp(-|v| / vs))^(i - 1), i = 1..=n (eq. (3)).
fn phi(n: usize, vs: f64, v: f64) -> Vec<f64> {
    let q = 1.0 - (-v.abs() / vs).exp();
    (0..n).map(|i| q.powi(i as i32)).collect()
}

fn numbers(value: &serde_json::Value) -> Vec<f64> {
    value
        .as_array()
        .expect("a list")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

#[test]
fn json_has_the_fit_and_the_papers_figures() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = usm(&["fit", "--json"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let j = json_stdout(&out);
    for key in [
        "weights",
        "vs",
        "max_error",
        "rms_error",
        "paper",
        "nodes",
        "rows",
        "friction",
    ] {
        assert!(j.get(key).is_some(), "no {key} in {j}");
    }
    assert_eq!(numbers(&j["weights"]).len(), 3);
    assert_eq!(j["vs"], 1.0);
    assert_eq!(numbers(&j["paper"]["weights"]), [2.0, -2.68, 2.05]);
    assert_eq!(j["paper"]["negated"], false);
    // least squares beats the paper's printed weights in the RMS it minimises
    let (rms, paper_rms) = (
        j["rms_error"].as_f64().expect("rms"),
        j["paper"]["rms_error"].as_f64().expect("rms"),
    );
    assert!(rms > 0.0 && rms < paper_rms, "{rms} vs {paper_rms}");
    assert!(j["vs_search"].is_null() && j["learned"].is_null());
    assert_eq!(j["friction"]["sign"], "paper");

    let out = usm(
        &["fit", "--json", "--nodes", "5", "--vs", "auto"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let auto = json_stdout(&out);
    assert_eq!(numbers(&auto["weights"]).len(), 5);
    assert_eq!(auto["vs_search"]["from"], 1e-3);
    assert_eq!(auto["vs_search"]["to"], 100.0);
    let out = usm(&["fit", "--json", "--nodes", "5"], dir.path());
    let fixed = json_stdout(&out);
    assert!(auto["rms_error"].as_f64() <= fixed["rms_error"].as_f64());
}

#[test]
fn text_puts_the_fit_beside_the_papers_weights() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = usm(&["fit"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let t = text(&out.stdout);
    assert!(
        t.contains("least squares") && t.contains("paper's W"),
        "{t}"
    );
    let w2 = t.lines().find(|l| l.starts_with("W2")).expect("a W2 row");
    assert!(w2.contains("-2.6800") && w2.ends_with("mm/s^2"), "{w2}");
    assert!(t.lines().any(|l| l.starts_with("rms error")), "{t}");
}

/// Over a velocity range, eq. (2) of a scenario's opposing friction: the paper's W is negated,
/// and `--set` changes the friction fitted (alpha0 = 3 raises every level by 2).
#[test]
fn a_scenarios_friction_with_set() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = configs().join("paper.toml");
    let scenario = scenario.to_str().expect("utf-8");
    let base = |sets: &[&str]| {
        let mut args = vec!["fit", scenario, "--json", "--range", "-2,2"];
        for s in sets {
            args.extend(["--set", s]);
        }
        let out = usm(&args, dir.path());
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        json_stdout(&out)
    };
    let paper = base(&[]);
    let raised = base(&["plant.friction.alpha0=3.0"]);
    // phi_1 = 1: a constant added to the magnitude is W1's alone
    let (a, b) = (numbers(&paper["weights"]), numbers(&raised["weights"]));
    assert!(
        (b[0] - a[0] - 2.0).abs() < 1e-9 && (b[1] - a[1]).abs() < 1e-9,
        "{a:?} {b:?}"
    );
    let opposing = base(&["plant.friction.sign=opposing"]);
    let c = numbers(&opposing["weights"]);
    assert!(
        a.iter().zip(&c).all(|(x, y)| (x + y).abs() < 1e-12),
        "{a:?} {c:?}"
    );
    assert_eq!(opposing["paper"]["negated"], true);
    assert_eq!(numbers(&opposing["paper"]["weights"]), [-2.0, 2.68, -2.05]);
}

/// `--from` a short ISMC-NN run: the weights are those of the least-squares problem over the
/// trace's samples weighted by the time each stands for, solved here by Cholesky from the
/// trace's own messages; the learned W's RMS error is recomputed from the trace, and the
/// floor is below it.
#[test]
fn from_a_trace_fits_the_velocities_the_run_visited() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = configs().join("paper.toml");
    let run = usm(
        &[
            "run",
            scenario.to_str().expect("utf-8"),
            "--set",
            "duration=0.3",
            "-o",
            "p.mcap",
        ],
        dir.path(),
    );
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    let out = usm(&["fit", "--from", "p.mcap", "--json"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let j = json_stdout(&out);

    let steps = mcap_messages(
        &std::fs::read(dir.path().join("p.mcap")).expect("trace"),
        "/usm/step",
    );
    let t: Vec<f64> = steps.iter().map(|s| s["t"].as_f64().expect("t")).collect();
    let v: Vec<f64> = steps.iter().map(|s| s["v"].as_f64().expect("v")).collect();
    let n = t.len();
    let mut w = vec![0.0; n];
    for k in 0..n - 1 {
        w[k] += 0.5 * (t[k + 1] - t[k]);
        w[k + 1] += 0.5 * (t[k + 1] - t[k]);
    }
    let mut g = nalgebra::DMatrix::<f64>::zeros(3, 3);
    let mut r = nalgebra::DVector::<f64>::zeros(3);
    for k in 0..n {
        if v[k] == 0.0 {
            continue; // sign(0) = 0: the row is zero
        }
        let p = phi(3, 1.0, v[k]);
        for i in 0..3 {
            r[i] += w[k] * stribeck(v[k]).abs() * p[i];
            for l in 0..3 {
                g[(i, l)] += w[k] * p[i] * p[l];
            }
        }
    }
    let expected = g.cholesky().expect("positive definite").solve(&r);
    let got = numbers(&j["weights"]);
    for i in 0..3 {
        assert!((got[i] - expected[i]).abs() < 1e-6, "{got:?} vs {expected}");
    }

    let learned = numbers(steps.last().expect("a sample").get("w").expect("W"));
    assert_eq!(numbers(&j["learned"]["weights"]), learned);
    assert_eq!(j["learned"]["controller"], "ismc-nn");
    let total = t[n - 1] - t[0];
    let mean_square: f64 = (0..n)
        .map(|k| {
            let net: f64 = phi(3, 1.0, v[k])
                .iter()
                .zip(&learned)
                .map(|(p, w)| p * w)
                .sum();
            let sign = if v[k] > 0.0 {
                1.0
            } else if v[k] < 0.0 {
                -1.0
            } else {
                0.0
            };
            w[k] * (stribeck(v[k]) - net * sign).powi(2) / total
        })
        .sum();
    let learned_rms = j["learned"]["rms_error"].as_f64().expect("rms");
    assert!(
        (learned_rms - mean_square.sqrt()).abs() < 1e-9,
        "{learned_rms} vs {}",
        mean_square.sqrt()
    );
    assert!(j["rms_error"].as_f64().expect("rms") <= learned_rms);

    let out = usm(&["fit", "--from", "p.mcap"], dir.path());
    let t = text(&out.stdout);
    assert!(
        t.contains("learned (ismc-nn)") && t.contains("least-squares floor"),
        "{t}"
    );
}

fn refused(args: &[&str], dir: &Path, code: i32, words: &[&str]) {
    let out = usm(args, dir);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    for w in words {
        assert!(err.contains(w), "{args:?}: {w:?} not in {err}");
    }
    assert!(
        out.stdout.is_empty(),
        "{args:?} printed {}",
        text(&out.stdout)
    );
}

#[test]
fn bad_input_is_refused_with_what_would_be_right() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    refused(&["fit", "--nodes", "0"], d, 2, &["--nodes", "1 to 8"]);
    refused(&["fit", "--nodes", "9"], d, 2, &["--nodes", "1 to 8"]);
    refused(&["fit", "--vs", "-1"], d, 2, &["--vs", "> 0", "auto"]);
    refused(&["fit", "--vs", "fast"], d, 2, &["--vs", "> 0"]);
    refused(
        &["fit", "--range", "2,1"],
        d,
        2,
        &["--range", "VMIN < VMAX"],
    );
    refused(&["fit", "--range", "2"], d, 2, &["--range", "VMIN,VMAX"]);
    // a range narrower than f64 resolves its panels (it ran out of memory), or wider than
    // f64 holds (its width overflowed, and the fit came out as 0 with an RMS error of 0)
    refused(
        &["fit", "--range", "0,1e-320"],
        d,
        2,
        &["--range", "at least 1e-6 mm/s wide"],
    );
    refused(
        &["fit", "--range", "-1e308,1e308"],
        d,
        2,
        &["--range", "within +/-1e6 mm/s"],
    );
    refused(
        &["fit", "--set", "plant.a1=1"],
        d,
        2,
        &["--set", "SCENARIO"],
    );
    std::fs::write(d.join("notes.mcap"), "not a trace").expect("write");
    refused(
        &["fit", "--from", "notes.mcap"],
        d,
        2,
        &["notes.mcap", "not a readable MCAP"],
    );
    refused(
        &["fit", "--from", "missing.mcap"],
        d,
        1,
        &["missing.mcap", "cannot read"],
    );
    let pid = configs().join("paper-pid.toml");
    let run = usm(
        &[
            "run",
            pid.to_str().expect("utf-8"),
            "--set",
            "duration=0.01",
            "-o",
            "pid.mcap",
        ],
        d,
    );
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    refused(
        &["fit", "--from", "pid.mcap"],
        d,
        2,
        &["pid.mcap", "no network weights W", "pid"],
    );
    let paper = configs().join("paper.toml");
    let paper = paper.to_str().expect("utf-8");
    refused(
        &["fit", paper, "--set", "plant.friction.beta1=-1"],
        d,
        2,
        &["plant.friction.beta1", "-1"],
    );
}

/// Numbers far from 1 keep their digits and the table its width: eight nodes fit eq. (2) to
/// an RMS error below 1e-4 mm/s^2 (the table printed 0.0000), and a velocity scale of
/// 1e300 mm/s is written in exponent form (it was written out in 301 digits).
#[test]
fn the_table_prints_small_and_huge_numbers_in_exponent_form() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = usm(
        &["fit", "--nodes", "8", "--vs", "0.4235", "--json"],
        dir.path(),
    );
    let j = json_stdout(&out);
    let rms = j["rms_error"].as_f64().expect("rms_error");
    assert!(rms > 0.0 && rms < 1e-4, "{rms}");
    let out = usm(&["fit", "--nodes", "8", "--vs", "0.4235"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let t = text(&out.stdout);
    let row = t
        .lines()
        .find(|l| l.starts_with("rms error"))
        .expect("rms row");
    let shown: f64 = row
        .split_whitespace()
        .nth(2)
        .expect("a cell")
        .parse()
        .expect("a number");
    assert!((shown - rms).abs() <= 1e-3 * rms, "{row} against {rms}");
    let out = usm(&["fit", "--vs", "1e300"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let t = text(&out.stdout);
    assert!(t.lines().all(|l| l.len() < 120), "{t}");
    assert!(t.contains("1.000e300"), "{t}");
}

/// With a scenario, the fit runs over the speeds its reference visits. A sine of amplitude
/// 1/(2 pi) mm at 1 Hz over one period has `v = cos(2 pi t)` mm/s, whose values over time are
/// those of Fig. 4's `v = sin(2 pi t)`: the fit of configs/paper.toml so cut is the fit without
/// a scenario (the paper's friction), to the quadratures' difference. The weights are printed
/// ready to paste, and pasted back they are the scenario's `w0` to the bit.
#[test]
fn a_scenarios_fit_runs_over_its_references_speeds_and_pastes_back() {
    let dir = tempfile::tempdir().expect("temp dir");
    crate::support::copy_shipped("paper.toml", dir.path(), "p.toml");
    let amplitude = format!("reference.amplitude={}", 1.0 / (2.0 * std::f64::consts::PI));
    let weights = |args: &[&str]| -> Vec<f64> {
        let out = usm(args, dir.path());
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let json: Value = serde_json::from_slice(&out.stdout).expect("json");
        json["weights"]
            .as_array()
            .unwrap_or_else(|| panic!("{json}"))
            .iter()
            .map(|w| w.as_f64().expect("a number"))
            .collect()
    };
    let paper = weights(&["fit", "--json"]);
    let cut = weights(&[
        "fit",
        "p.toml",
        "--json",
        "--set",
        &amplitude,
        "--set",
        "duration=1",
    ]);
    for (a, b) in paper.iter().zip(&cut) {
        assert!((a - b).abs() < 1e-3, "{paper:?} against {cut:?}");
    }
    let out = usm(&["fit", "p.toml"], dir.path());
    let report = text(&out.stdout);
    assert!(
        report.contains("over the velocities x_d' of the scenario's reference, t in [0, 5.000] s (|v| up to 6.283 mm/s)"),
        "{report}"
    );
    let set = report
        .lines()
        .find_map(|l| l.strip_prefix("or: "))
        .unwrap_or_else(|| panic!("{report}"));
    // --set A --set 'B': the two values, as a shell would pass them
    let parts: Vec<String> = set
        .split("--set ")
        .filter(|p| !p.trim().is_empty())
        .map(|p| p.trim().trim_matches('\'').to_owned())
        .collect();
    assert_eq!(parts.len(), 2, "{set}");
    let out = usm(
        &[
            "check", "p.toml", "--json", "--set", &parts[0], "--set", &parts[1],
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: Value = serde_json::from_slice(&out.stdout).expect("json");
    let w0: Vec<f64> = json["controller"]["ismc-nn"]["w0"]
        .as_array()
        .expect("w0")
        .iter()
        .map(|w| w.as_f64().expect("a number"))
        .collect();
    assert_eq!(w0, weights(&["fit", "p.toml", "--json"]));
}
