//! `[controller.ismc-nn.composite]`: the composite adaptation law as a scenario setting, its
//! errors, its trace fields, and the friction curve it learns against the paper's law's.

use std::path::Path;

use crate::support::{configs, json_stdout, mcap_messages, text, usm};

/// The paper scenario (configs/paper.toml) with `v_s = 0.19` and this composite table, written
/// into `dir` as `name`, with `extra` lines appended to the file.
fn scenario_with(dir: &Path, name: &str, composite: Option<&str>, extra: &[&str]) -> String {
    let paper = crate::support::shipped("paper.toml");
    let mut file = paper.replace(
        "km0 = 0.0               # km(0) = 0\n",
        "km0 = 0.0\nv_s = 0.19\n",
    );
    assert!(
        file.contains("v_s = 0.19"),
        "paper.toml changed its km0 line"
    );
    if let Some(table) = composite {
        // the composite table right after [controller.ismc-nn]'s keys, before [sim]
        file = file.replace(
            "[sim]",
            &format!("[controller.ismc-nn.composite]\n{table}\n\n[sim]"),
        );
    }
    for line in extra {
        file.push_str(line);
        file.push('\n');
    }
    let path = dir.join(name);
    std::fs::write(&path, file).expect("write the scenario");
    path.to_str().expect("UTF-8").to_owned()
}

/// `composite = {}` is the recommended law: `check` prints each setting resolved, with the
/// values CompositeConfig::recommended() documents (0.5 1/s, 500 Hz, 2 s, 1e-4 s, ramp,
/// 1e-3 s, Newton with delta = 1e-3, the measured velocity); a key given wins.
#[test]
fn an_empty_composite_table_is_the_recommended_law() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = scenario_with(dir.path(), "c.toml", Some("kappa = 0.25"), &[]);
    let out = usm(&["check", &path, "--json"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let c = &json_stdout(&out)["controller"]["ismc-nn"]["composite"];
    assert_eq!(c["forgetting"], 0.5, "{c}");
    assert_eq!(c["filter_hz"], 500.0, "{c}");
    assert_eq!(c["kappa"], 0.25, "{c}");
    assert_eq!(c["gate_threshold"], 1e-4, "{c}");
    assert_eq!(c["gate"], "ramp", "{c}");
    assert_eq!(c["trace_floor"], 1e-3, "{c}");
    assert_eq!(c["form"]["newton"]["delta"], 1e-3, "{c}");
    assert_eq!(c["residual"], "velocity", "{c}");
    // without the table, the resolved scenario has no composite key at all
    let plain = usm(
        &[
            "check",
            configs().join("paper.toml").to_str().expect("UTF-8 path"),
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(plain.status.code(), Some(0));
    let v = json_stdout(&plain);
    assert!(v["controller"]["ismc-nn"].get("composite").is_none(), "{v}");
}

/// A `--set` of one composite key on a file without the table adds the table, and with it
/// the law, every other key at its recommended value: stderr says so (a user tuning a key may
/// not know that the file had the law off). No note when the file has the table, when a
/// `--set` gives the whole table first, or for other keys; the same holds for JSON.
#[test]
fn a_set_that_turns_the_law_on_says_so() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let paper = configs().join("paper.toml");
    let paper = paper.to_str().expect("UTF-8 path");
    let with_table = scenario_with(d, "c.toml", Some(""), &[]);
    let check = |file: &str, sets: &[&str]| {
        let mut args = vec!["check", file, "--json"];
        for s in sets {
            args.extend(["--set", s]);
        }
        let out = usm(&args, d);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let on = json_stdout(&out)["controller"]["ismc-nn"]
            .get("composite")
            .is_some();
        (text(&out.stderr), on)
    };
    let (err, on) = check(paper, &["controller.ismc-nn.composite.kappa=3"]);
    assert!(on, "the law is on");
    assert!(
        err.contains("note: --set controller.ismc-nn.composite.kappa:")
            && err.contains("has no [controller.ismc-nn.composite] table")
            && err.contains("turns the composite law on"),
        "{err}"
    );
    for (file, sets) in [
        (
            with_table.as_str(),
            &["controller.ismc-nn.composite.kappa=3"][..],
        ),
        (
            paper,
            &[
                "controller.ismc-nn.composite={}",
                "controller.ismc-nn.composite.kappa=3",
            ][..],
        ),
        (paper, &["controller.ismc-nn.k1=6"][..]),
    ] {
        let (err, _) = check(file, sets);
        assert!(!err.contains("note: --set"), "{file} {sets:?}: {err}");
    }
    // the resolved paper scenario as JSON, without the table: the same note
    let out = usm(&["check", paper, "--json"], d);
    let json = d.join("paper.json");
    std::fs::write(&json, &out.stdout).expect("write JSON");
    let (err, on) = check(
        json.to_str().expect("UTF-8 path"),
        &["controller.ismc-nn.composite.kappa=3"],
    );
    assert!(on && err.contains("turns the composite law on"), "{err}");
}

/// A bad composite setting is refused with exit 2, at its key's full path, saying what it
/// found and what it takes.
#[test]
fn bad_composite_settings_are_named() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (table, path, says) in [
        (
            "kappa = -1.0",
            "controller.ismc-nn.composite.kappa",
            "found -1",
        ),
        // Ts kappa max(L) = 1e-4 * 100 * 200 = 2 > 1: kappa must stay <= 1 / (1e-4 * 200) = 50
        ("kappa = 100.0", "controller.ismc-nn.composite.kappa", "50"),
        (
            "forgetting = -0.1",
            "controller.ismc-nn.composite.forgetting",
            "found -0.1",
        ),
        // the Nyquist frequency at Ts = 1e-4 s is 5000 Hz
        (
            "filter_hz = 6000.0",
            "controller.ismc-nn.composite.filter_hz",
            "found 6000",
        ),
        (
            "gate_threshold = 0.0",
            "controller.ismc-nn.composite.gate_threshold",
            "found 0",
        ),
        (
            "trace_floor = -1.0",
            "controller.ismc-nn.composite.trace_floor",
            "found -1",
        ),
        (
            "form = { newton = { delta = 0.0 } }",
            "controller.ismc-nn.composite.form.newton.delta",
            "found 0",
        ),
        ("kapa = 1.0", "controller.ismc-nn.composite.kapa", "kappa"),
        (
            "gate = \"smooth\"",
            "controller.ismc-nn.composite.gate",
            "ramp",
        ),
        (
            "kappa = \"big\"",
            "controller.ismc-nn.composite.kappa",
            "big",
        ),
    ] {
        let file = scenario_with(dir.path(), "bad.toml", Some(table), &[]);
        for args in [&["check", &file][..], &["run", &file, "--no-trace"]] {
            let out = usm(args, dir.path());
            let command = args[0];
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{table}: {command}: {err}");
            assert!(
                err.contains(&format!("`{path}`")),
                "{table}: {command}: {err}"
            );
            assert!(err.contains(says), "{table}: {command}: {err}");
            assert!(!err.contains("panicked"), "{err}");
        }
    }
    // not a table
    let file = dir.path().join("scalar.toml");
    let paper = crate::support::shipped("paper.toml");
    std::fs::write(
        &file,
        paper.replace("km0 = 0.0 ", "composite = 3\nkm0 = 0.0 "),
    )
    .expect("write the scenario");
    let out = usm(&["check", file.to_str().expect("UTF-8 path")], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("controller.ismc-nn.composite"), "{err}");
    // an unknown key of the section now lists `composite` among the keys it takes
    let file = scenario_with(dir.path(), "typo.toml", None, &[]);
    let out = usm(
        &[
            "check",
            &file,
            "--set",
            "controller.ismc-nn.compsite.kappa=1",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("composite, preset"), "{err}");
}

/// The CSV trace of `file` (written into `dir`), with `args`.
fn csv_trace(dir: &Path, file: &str, out: &str, args: &[&str]) -> String {
    let csv = dir.join(out);
    let mut all = vec![
        "run",
        file,
        "--no-trace",
        "--csv",
        csv.to_str().expect("UTF-8 path"),
    ];
    all.extend_from_slice(args);
    let run = usm(&all, dir);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    std::fs::read_to_string(&csv).expect("the CSV trace")
}

/// The law is bolted on without touching the paper's: the ISMC baseline ignores the table
/// (its trace is byte for byte the one without it); with `kappa = 0` the data term is zero,
/// so the composite controller's every column but its three own is byte for byte the paper's
/// law's, and those three are there (missing at the first sample, which has no residual yet).
#[test]
fn the_law_off_or_at_zero_gain_changes_nothing_else() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let short = ["--set", "duration=0.3"];
    let plain = scenario_with(d, "plain.toml", None, &[]);
    let with = scenario_with(d, "with.toml", Some("kappa = 0.0"), &[]);
    // ISMC ignores the table
    let ismc = ["--set", "duration=0.3", "--set", "controller.kind=\"ismc\""];
    let a = csv_trace(d, &plain, "a.csv", &ismc);
    let b = csv_trace(d, &with, "b.csv", &ismc);
    assert_eq!(a, b, "ISMC with and without the composite table");
    assert!(!a.lines().next().expect("a header").contains("gate"));
    // ISMC-NN without the table: no composite columns
    let paper = csv_trace(d, &plain, "paper.csv", &short);
    let header: Vec<&str> = paper.lines().next().expect("a header").split(',').collect();
    assert!(
        !header
            .iter()
            .any(|c| ["lambda_min", "gate", "zeta"].contains(c)),
        "{header:?}"
    );
    // ISMC-NN with kappa = 0: the same columns and bytes, plus the law's three before `faults`
    let composite = csv_trace(d, &with, "zero.csv", &short);
    let mut rows = composite.lines();
    let zero_header: Vec<&str> = rows.next().expect("a header").split(',').collect();
    let n = header.len();
    assert_eq!(zero_header.len(), n + 3);
    assert_eq!(&zero_header[n - 1..n + 2], ["lambda_min", "gate", "zeta"]);
    assert_eq!(zero_header[n + 2], "faults");
    let strip = |row: &str| {
        let cells: Vec<&str> = row.split(',').collect();
        let mut kept = cells[..n - 1].to_vec();
        kept.push(cells[n + 2]);
        (kept.join(","), cells[n - 1..n + 2].join(","))
    };
    let mut samples = 0;
    for (k, (p, c)) in paper.lines().skip(1).zip(rows).enumerate() {
        let (same, own) = strip(c);
        assert_eq!(p, same, "sample {k}");
        if k == 0 {
            // no residual before the second sample: missing, an empty cell each
            assert_eq!(own, ",,", "sample 0");
        } else {
            let values: Vec<f64> = own.split(',').map(|x| x.parse().expect("number")).collect();
            // lambda_min(Q) >= 0 up to the closed form's rounding (Q is positive semi-definite, its
            // trace below 1 s here), gate in [0, 1]
            assert!(
                values[0] >= -1e-12 && (0.0..=1.0).contains(&values[1]),
                "{k}: {own}"
            );
            assert!(values[2].is_finite() && values[2] >= 0.0, "{k}: {own}");
        }
        samples += 1;
    }
    assert_eq!(samples, 3001);
}

/// The learned curve's RMS distance to the true friction over the samples of a trace:
/// `F(v_k)` (the trace's friction) against `W.Phi(v_k) sign(v_k)` with the final `W` and
/// `v_s`, `Phi_i = (1 - exp(-|v| / v_s))^(i-1)` of eq. (3); and that of the best such curve
/// (the least-squares floor), solved here from the normal equations by Gaussian elimination.
fn learned_and_floor(steps: &[serde_json::Value], v_s: f64) -> (f64, f64) {
    // the regressor row: sign(v) [1, q, q^2], q = 1 - exp(-|v| / v_s), sign(0) = 0
    let row = |v: f64| {
        let q = 1.0 - (-v.abs() / v_s).exp();
        let s = if v == 0.0 { 0.0 } else { v.signum() };
        [s, s * q, s * q * q]
    };
    let w: Vec<f64> = steps.last().expect("a step")["w"]
        .as_array()
        .expect("weights")
        .iter()
        .map(|x| x.as_f64().expect("a weight"))
        .collect();
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    let mut learned = 0.0;
    let mut bb = 0.0;
    for s in steps {
        let (v, f) = (
            s["v"].as_f64().expect("v"),
            s["friction"].as_f64().expect("friction"),
        );
        let r = row(v);
        let fitted: f64 = (0..3).map(|i| w[i] * r[i]).sum();
        learned += (f - fitted).powi(2);
        for i in 0..3 {
            atb[i] += r[i] * f;
            for j in 0..3 {
                ata[i][j] += r[i] * r[j];
            }
        }
        bb += f * f;
    }
    // solve ata x = atb
    let (mut a, mut b) = (ata, atb);
    for col in 0..3 {
        for r in col + 1..3 {
            let m = a[r][col] / a[col][col];
            let pivot = a[col];
            for (c, p) in pivot.iter().enumerate().skip(col) {
                a[r][c] -= m * p;
            }
            b[r] -= m * b[col];
        }
    }
    let mut x = [0.0; 3];
    for r in (0..3).rev() {
        x[r] = (b[r] - (r + 1..3).map(|c| a[r][c] * x[c]).sum::<f64>()) / a[r][r];
    }
    // the residual of the least-squares fit, computed directly
    let floor: f64 = steps
        .iter()
        .map(|s| {
            let (v, f) = (
                s["v"].as_f64().expect("v"),
                s["friction"].as_f64().expect("friction"),
            );
            let r = row(v);
            (f - (0..3).map(|i| x[i] * r[i]).sum::<f64>()).powi(2)
        })
        .sum();
    let n = steps.len() as f64;
    assert!(floor <= bb, "the fit is no worse than zero");
    ((learned / n).sqrt(), (floor / n).sqrt())
}

/// The MCAP trace's step records of `file` run in `dir`.
fn steps_of(dir: &Path, file: &str, out: &str) -> Vec<serde_json::Value> {
    let mcap = dir.join(out);
    let run = usm(
        &["run", file, "-o", mcap.to_str().expect("UTF-8 path")],
        dir,
    );
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    mcap_messages(&std::fs::read(&mcap).expect("trace"), "/usm/step")
}

/// configs/composite.toml as shipped (5 s of the paper's sine, W(0) = 0, v_s = 0.19): its
/// trace carries lambda_min, gate and zeta, and the curve it learns is within 1.10 times the
/// least-squares floor over the velocities visited (time-weighted; the range measure's claims
/// are in tests/testsuite/composite_claims.rs), where the paper's law on the same
/// scenario stays above 3 times it.
#[test]
fn the_composite_law_learns_the_friction_curve_the_paper_law_does_not() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let shipped = configs().join("composite.toml");
    let composite = steps_of(d, shipped.to_str().expect("UTF-8 path"), "composite.mcap");
    assert_eq!(composite.len(), 50_001);
    // the first sample has no residual yet: null; then values
    assert!(composite[0]["lambda_min"].is_null(), "{}", composite[0]);
    let last = composite.last().expect("a step");
    let lambda = last["lambda_min"].as_f64().expect("lambda_min");
    let gate = last["gate"].as_f64().expect("gate");
    let zeta = last["zeta"].as_f64().expect("zeta");
    // after 5 s of the sine the memory excites every direction: the gate is fully open
    // (lambda_min >= gate_threshold = 1e-4 s)
    assert!(
        lambda >= 1e-4 && gate == 1.0,
        "lambda_min {lambda}, gate {gate}"
    );
    assert!(zeta.is_finite() && zeta >= 0.0);
    let plain = scenario_with(d, "plain.toml", None, &[]);
    let paper = steps_of(d, &plain, "paper.mcap");
    assert!(paper[1].get("gate").is_none(), "{}", paper[1]);
    let (learned, floor) = learned_and_floor(&composite, 0.19);
    let (paper_learned, paper_floor) = learned_and_floor(&paper, 0.19);
    eprintln!(
        "RMS error: composite {learned:.4}, paper's law {paper_learned:.4}, floor {floor:.4} \
         ({paper_floor:.4}) mm/s^2"
    );
    assert!(
        learned <= 1.10 * floor,
        "composite {learned} vs floor {floor}"
    );
    assert!(
        paper_learned >= 3.0 * paper_floor,
        "paper {paper_learned} vs {paper_floor}"
    );
    assert!(learned < paper_learned / 3.0);
}
