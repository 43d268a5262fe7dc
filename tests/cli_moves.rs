//! `usm-cli` on moves end to end: the move metrics of a point-to-point run (table, `--json`,
//! the trace's `/usm/metrics`) against the ones recomputed from its CSV rows and the S-curve's
//! closed form; the progress bar's absence off a terminal; `compare -o DIR`.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_usm-cli");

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

fn usm(args: &[&str], dir: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn json(output: &Output) -> serde_json::Value {
    assert!(output.status.success(), "{}", text(&output.stderr));
    serde_json::from_slice(&output.stdout).expect("JSON on stdout")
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
/// none in `--json`, no rows in the table.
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
        &["run", "sine.toml", "--no-trace", "--set", "duration=0.05"],
        dir.path(),
    );
    assert!(!text(&table.stdout).contains("settling_time"));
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
