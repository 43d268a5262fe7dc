//! `compensate_model_errors` of `[controller.ismc-nn.composite]`: the composite law's
//! model-error estimates fed back into the output, as a scenario setting: its validation, its
//! trace field `u_model`, and what it changes in the learned curve when the controller's model
//! is off.

use crate::support::composite::{composite_with, csv_and_steps, learned_floor_and_errors};
use crate::support::{json_stdout, text, usm};

/// The composite table's `residual` line, after which the tests add their keys.
const RESIDUAL: &str = "residual = \"velocity\"";
/// The model-error regressors with their compensation.
const COMPENSATED: &str =
    "residual = \"velocity\"\nmodel_errors = true\ncompensate_model_errors = true";
/// The model-error regressors alone.
const REGRESSORS: &str = "residual = \"velocity\"\nmodel_errors = true";

/// Resolved false when left out, true when given; `describe` gives its type, no unit and the
/// default. Without `model_errors = true` it is refused with exit 2 (`check` and `run`, from the
/// file or a `--set`), at the key's full path, saying what it needs.
#[test]
fn the_setting_resolves_and_needs_the_regressors() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let off = composite_with(d, "off.toml", &[(RESIDUAL, REGRESSORS)]);
    let on = composite_with(d, "on.toml", &[(RESIDUAL, COMPENSATED)]);
    for (file, want) in [(&off, false), (&on, true)] {
        let out = usm(&["check", file, "--json"], d);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let c = &json_stdout(&out)["controller"]["ismc-nn"]["composite"];
        assert_eq!(c["compensate_model_errors"], want, "{c}");
    }
    let out = usm(
        &[
            "describe",
            "controller.ismc-nn.composite.compensate_model_errors",
        ],
        d,
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let said = text(&out.stdout);
    for part in [
        "type: true | false",
        "unit: -",
        "default: false",
        "model_errors",
    ] {
        assert!(said.contains(part), "{part}: {said}");
    }

    let alone = composite_with(
        d,
        "alone.toml",
        &[(
            RESIDUAL,
            "residual = \"velocity\"\ncompensate_model_errors = true",
        )],
    );
    let plain = composite_with(d, "plain.toml", &[]);
    let set = "controller.ismc-nn.composite.compensate_model_errors=true";
    for args in [
        &["check", &alone][..],
        &["run", &alone, "--no-trace"],
        &["run", &plain, "--no-trace", "--set", set],
    ] {
        let out = usm(args, d);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("`controller.ismc-nn.composite.compensate_model_errors`"),
            "{err}"
        );
        assert!(err.contains("needs `model_errors = true`"), "{err}");
        assert!(
            !err.contains("panicked") && !err.contains("found 1"),
            "{err}"
        );
    }
}

/// The trace: with the compensation, `u_model` follows `db0` (CSV column, MCAP field), missing
/// at the first sample (no residual yet), finite after, and the CSV's `u` is inside what the
/// law's own output and the correction make; without it (`false`, or left out) there is no
/// such field, and the two traces are the same bytes.
#[test]
fn the_trace_carries_the_correction_only_with_the_compensation() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let short = [
        ("duration = 5.0", "duration = 0.2"),
        ("every = 1 ", "every = 10 "),
    ];
    let with = |line: &'static str| {
        let mut edits = short.to_vec();
        edits.push((RESIDUAL, line));
        edits
    };
    let on = composite_with(d, "on.toml", &with(COMPENSATED));
    let off = composite_with(
        d,
        "off.toml",
        &with("residual = \"velocity\"\nmodel_errors = true\ncompensate_model_errors = false"),
    );
    let absent = composite_with(d, "absent.toml", &with(REGRESSORS));
    let trace = |file: &str, name: &str| csv_and_steps(d, file, name);
    let (on_csv, on_steps) = trace(&on, "on.csv");
    let (off_csv, off_steps) = trace(&off, "off.csv");
    let (absent_csv, _) = trace(&absent, "absent.csv");
    assert_eq!(
        off_csv, absent_csv,
        "compensate_model_errors = false is the default"
    );
    let header = |csv: &str| -> Vec<String> {
        csv.lines()
            .next()
            .expect("a header")
            .split(',')
            .map(str::to_owned)
            .collect()
    };
    let (h_on, h_off) = (header(&on_csv), header(&off_csv));
    assert!(!h_off.iter().any(|c| c == "u_model"));
    assert_eq!(h_on.len(), h_off.len() + 1);
    let b = h_on.iter().position(|c| c == "db0").expect("db0");
    assert_eq!(h_on[b + 1..b + 3], ["u_model", "faults"]);
    let rows: Vec<Vec<&str>> = on_csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 201);
    assert_eq!(rows[0][b + 1], "", "no residual at t = 0");
    for row in &rows[1..] {
        let x: f64 = row[b + 1].parse().expect("a number");
        assert!(x.is_finite(), "{row:?}");
    }
    assert!(on_steps[0]["u_model"].is_null(), "{}", on_steps[0]);
    let last = on_steps.last().expect("a step");
    assert!(
        last["u_model"].as_f64().is_some_and(f64::is_finite),
        "{last}"
    );
    assert!(off_steps.last().expect("a step").get("u_model").is_none());
}

/// configs/composite.toml with the controller's b0 1 % high (4989.4 mm/(V s^2), the plant's
/// 4940), traced every 10th sample, with the model-error regressors: fed back, the estimates
/// bring the learned curve within 3 times the least-squares floor (measured: 2.1 x), where
/// reported only it stays more than 5 times the floor (measured: 10 x); e_ss is no larger
/// (measured: 1.5e-7 mm against 7.9e-7 mm), and
/// the correction at 5 s is what the estimates give by hand,
/// `(b0 u + da1 x' + da0 x) / (b0 + db0) - u` from the trace's last row (the gate open).
#[test]
fn fed_back_the_estimates_bring_the_curve_to_the_floor() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let model = "# model = { a1 = 202.0, a0 = 248.4, b0 = 4940.0 } is the default: the plant's own";
    let every = ("every = 1 ", "every = 10 ");
    let off_model = (model, "model = { a1 = 202.0, a0 = 248.4, b0 = 4989.4 }");
    let run = |name: &str, edits: &[(&str, &str)]| {
        let file = composite_with(d, &format!("{name}.toml"), edits);
        let csv = d.join(format!("{name}.csv"));
        let out = usm(
            &[
                "run",
                &file,
                "--no-trace",
                "--json",
                "--csv",
                csv.to_str().expect("UTF-8"),
            ],
            d,
        );
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let e_ss = json_stdout(&out)["metrics"]["e_ss"].as_f64().expect("e_ss");
        let csv = std::fs::read_to_string(&csv).expect("CSV");
        (learned_floor_and_errors(&csv, 0.19), e_ss, csv)
    };
    let ((reported, floor, _), e_reported, _) =
        run("reported", &[every, off_model, (RESIDUAL, REGRESSORS)]);
    let ((fed, fed_floor, errors), e_fed, csv) =
        run("fed", &[every, off_model, (RESIDUAL, COMPENSATED)]);
    eprintln!(
        "RMS error: reported {reported:.4}, fed back {fed:.4}; floor {floor:.4} mm/s^2; \
         e_ss {e_reported:e} against {e_fed:e}"
    );
    assert!(
        (fed_floor - floor).abs() <= 1e-2 * floor,
        "{fed_floor} vs {floor}"
    );
    assert!(
        reported > 5.0 * floor,
        "reported only: {reported} vs {floor}"
    );
    assert!(fed < 3.0 * floor, "fed back: {fed} vs {floor}");
    assert!(e_fed <= e_reported, "e_ss {e_fed:e} against {e_reported:e}");
    // the last row's correction from its own estimates, x, v and u
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let last: Vec<f64> = lines
        .last()
        .expect("a row")
        .split(',')
        .map(|c| c.parse().unwrap_or(f64::NAN))
        .collect();
    let col = |name: &str| last[header.iter().position(|c| *c == name).expect(name)];
    let [da1, da0, db0] = errors.expect("model errors");
    assert_eq!(col("gate"), 1.0, "the gate is open at 5 s");
    let (b0, u_model) = (4989.4, col("u_model"));
    // the law's own u is the applied u less the correction (no limits in this scenario)
    let u = col("u") - u_model;
    let want = (b0 * u + da1 * col("v") + da0 * col("x_meas")) / (b0 + db0) - u;
    assert!(
        (u_model - want).abs() <= 1e-9 * want.abs().max(1e-6),
        "u_model = {u_model:e}, by hand {want:e}"
    );
}
