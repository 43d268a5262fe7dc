//! `model_errors` of `[controller.ismc-nn.composite]`: the composite law's model-error
//! regressors as a scenario setting, its errors, its trace fields `da1`, `da0`, `db0`, and
//! what they change in the learned curve when the controller's model is off.

use crate::support::composite::{composite_with, csv_and_steps, learned_floor_and_errors};
use crate::support::{json_stdout, text, usm};

/// The composite table's `residual` line, after which the tests add `model_errors`.
const RESIDUAL: &str = "residual = \"velocity\"";

/// Resolved: false when left out, true when given; `describe` gives its type, no unit and
/// the default.
#[test]
fn the_setting_resolves_and_is_described() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let off = composite_with(d, "off.toml", &[]);
    let on = composite_with(
        d,
        "on.toml",
        &[(RESIDUAL, "residual = \"velocity\"\nmodel_errors = true")],
    );
    for (file, want) in [(&off, false), (&on, true)] {
        let out = usm(&["check", file, "--json"], d);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let c = &json_stdout(&out)["controller"]["ismc-nn"]["composite"];
        assert_eq!(c["model_errors"], want, "{c}");
    }
    let out = usm(
        &["describe", "controller.ismc-nn.composite.model_errors"],
        d,
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let said = text(&out.stdout);
    for part in [
        "type: true | false",
        "unit: -",
        "default: false",
        "a1",
        "b0",
    ] {
        assert!(said.contains(part), "{part}: {said}");
    }
    let table = usm(&["describe", "controller.ismc-nn.composite"], d);
    assert!(
        text(&table.stdout).contains("model_errors"),
        "{}",
        text(&table.stdout)
    );
}

/// A value that is not a boolean is refused with exit 2, at the key's full path, saying what
/// it found.
#[test]
fn a_bad_value_is_named() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    for (value, says) in [("1", "found 1"), ("\"yes\"", "yes")] {
        let file = composite_with(
            d,
            "bad.toml",
            &[(
                RESIDUAL,
                &format!("residual = \"velocity\"\nmodel_errors = {value}"),
            )],
        );
        for args in [&["check", &file][..], &["run", &file, "--no-trace"]] {
            let out = usm(args, d);
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{value}: {err}");
            assert!(
                err.contains("`controller.ismc-nn.composite.model_errors`"),
                "{value}: {err}"
            );
            assert!(err.contains(says), "{value}: {err}");
            assert!(err.contains("true or false"), "{value}: {err}");
            assert!(!err.contains("panicked"), "{err}");
        }
    }
    // a --set override is checked the same way
    let file = composite_with(d, "ok.toml", &[]);
    let out = usm(
        &[
            "check",
            &file,
            "--set",
            "controller.ismc-nn.composite.model_errors=2.5",
        ],
        d,
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("controller.ismc-nn.composite.model_errors"),
        "{err}"
    );
}

/// The trace: with the regressors, `da1`, `da0`, `db0` follow `zeta` (CSV columns, MCAP
/// fields), missing at the first sample (no residual yet) and finite after; without them
/// (`model_errors = false` or left out) neither is there, and the two traces are the same
/// bytes.
#[test]
fn the_trace_carries_the_estimates_only_with_the_regressors() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let short = [
        ("duration = 5.0", "duration = 0.2"),
        ("every = 1 ", "every = 10 "),
    ];
    let mut on_edits = short.to_vec();
    on_edits.push((RESIDUAL, "residual = \"velocity\"\nmodel_errors = true"));
    let mut false_edits = short.to_vec();
    false_edits.push((RESIDUAL, "residual = \"velocity\"\nmodel_errors = false"));
    let on = composite_with(d, "on.toml", &on_edits);
    let off = composite_with(d, "off.toml", &false_edits);
    let absent = composite_with(d, "absent.toml", &short);
    let csv = |file: &str, name: &str| csv_and_steps(d, file, name);
    let (on_csv, on_steps) = csv(&on, "on.csv");
    let (off_csv, off_steps) = csv(&off, "off.csv");
    let (absent_csv, _) = csv(&absent, "absent.csv");
    assert_eq!(off_csv, absent_csv, "model_errors = false is the default");
    let header = |csv: &str| -> Vec<String> {
        csv.lines()
            .next()
            .expect("a header")
            .split(',')
            .map(str::to_owned)
            .collect()
    };
    let (h_on, h_off) = (header(&on_csv), header(&off_csv));
    assert!(!h_off.iter().any(|c| c.starts_with("da") || c == "db0"));
    assert_eq!(h_on.len(), h_off.len() + 3);
    let z = h_on.iter().position(|c| c == "zeta").expect("zeta");
    assert_eq!(h_on[z + 1..z + 5], ["da1", "da0", "db0", "faults"]);
    let rows: Vec<Vec<&str>> = on_csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    // duration 0.2 s, every 10th of 2001 samples
    assert_eq!(rows.len(), 201);
    assert_eq!(rows[0][z + 1..z + 4], ["", "", ""], "no residual at t = 0");
    for row in &rows[1..] {
        for cell in &row[z + 1..z + 4] {
            let x: f64 = cell.parse().expect("a number");
            assert!(x.is_finite(), "{row:?}");
        }
    }
    assert!(on_steps[0]["da1"].is_null(), "{}", on_steps[0]);
    let last = on_steps.last().expect("a step");
    for key in ["da1", "da0", "db0"] {
        assert!(last[key].as_f64().is_some_and(f64::is_finite), "{last}");
        assert!(off_steps.last().expect("a step").get(key).is_none());
    }
}

/// docs/composite.md's claim on one mismatch case: configs/composite.toml with the controller's b0
/// 1 % high (4989.4 mm/(V s^2), the plant's 4940: db0 = -49.4), traced every 10th sample.
/// Without the regressors the law learns the model error as friction: its curve is more than
/// 100 times the least-squares floor off the friction (measured on every sample: 262 x).
/// With them, the estimated db0 is within 1 % of -49.4 and da1, da0 (both 0) within 0.1, and
/// the curve is more than 5 times closer to the friction (10 x the floor); with kappa = 10 s,
/// which holds W closer to the data's fit against eq. (20)'s own term, within 5 times the floor
/// (3.6 x).
#[test]
fn the_regressors_keep_a_b0_error_out_of_the_learned_curve() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let model = "# model = { a1 = 202.0, a0 = 248.4, b0 = 4940.0 } is the default: the plant's own";
    let every = ("every = 1 ", "every = 10 ");
    let off_model = (model, "model = { a1 = 202.0, a0 = 248.4, b0 = 4989.4 }");
    let regressors = (RESIDUAL, "residual = \"velocity\"\nmodel_errors = true");
    let stiff = ("kappa = 2.0 ", "kappa = 10.0 ");
    let run = |name: &str, edits: &[(&str, &str)]| {
        let file = composite_with(d, &format!("{name}.toml"), edits);
        let csv = d.join(format!("{name}.csv"));
        let out = usm(
            &[
                "run",
                &file,
                "--no-trace",
                "--csv",
                csv.to_str().expect("UTF-8"),
            ],
            d,
        );
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        learned_floor_and_errors(&std::fs::read_to_string(&csv).expect("CSV"), 0.19)
    };
    let (alone, floor, none) = run("alone", &[every, off_model]);
    let (joint, joint_floor, errors) = run("joint", &[every, off_model, regressors]);
    let (held, held_floor, _) = run("held", &[every, off_model, regressors, stiff]);
    eprintln!(
        "RMS error: W alone {alone:.4}, with the regressors {joint:.4}, kappa = 10 {held:.4}; \
         floor {floor:.4} mm/s^2; model errors {errors:?}"
    );
    assert!(none.is_none(), "no model errors without the regressors");
    // the same velocities visited to within the tracking error: the same floor
    assert!(
        (joint_floor - floor).abs() <= 1e-3 * floor && (held_floor - floor).abs() <= 1e-3 * floor
    );
    assert!(alone > 100.0 * floor, "W alone: {alone} vs {floor}");
    assert!(
        joint < alone / 5.0,
        "with the regressors {joint}, alone {alone}"
    );
    assert!(held < 5.0 * floor, "kappa = 10: {held} vs {floor}");
    let [da1, da0, db0] = errors.expect("model errors");
    assert!((db0 + 49.4).abs() <= 0.01 * 49.4, "db0 = {db0}");
    assert!(
        da1.abs() <= 0.1 && da0.abs() <= 0.1,
        "da1 = {da1}, da0 = {da0}"
    );
}
