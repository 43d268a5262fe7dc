//! The composite law's weights against the best 3-node fit of the friction over the velocities
//! a run visited (`usm-cli fit --from`), on the staircase of configs/composite-staircase.toml
//! and on 50 s of configs/composite.toml's sine; the staircase reference's settings as a
//! scenario reads them; and docs/composite.md's figures of the learned curve, redrawn by their
//! documented commands.

use std::path::Path;

use crate::support::{configs, doc, json_stdout, mcap_messages, root, text, usm};

/// v_s of both shipped composite scenarios (mm/s).
const VS: f64 = 0.19;

/// The MCAP step records of `scenario` run in `dir` with `set` overrides, the trace written as
/// `out`.
fn steps_of(dir: &Path, scenario: &Path, out: &str, set: &[&str]) -> Vec<serde_json::Value> {
    let mut args = vec!["run", scenario.to_str().expect("UTF-8 path"), "-o", out];
    for s in set {
        args.extend_from_slice(&["--set", s]);
    }
    let run = usm(&args, dir);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    mcap_messages(&std::fs::read(dir.join(out)).expect("trace"), "/usm/step")
}

/// `usm-cli fit --from TRACE --json`.
fn fit_from(dir: &Path, trace: &str) -> serde_json::Value {
    let out = usm(&["fit", "--from", trace, "--json"], dir);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    json_stdout(&out)
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("a list")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

fn number(step: &serde_json::Value, key: &str) -> f64 {
    step[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} in {step}"))
}

/// The weights W of the last step record.
fn final_w(steps: &[serde_json::Value]) -> Vec<f64> {
    numbers(&steps.last().expect("a step")["w"])
}

/// The best 3-node fit of the trace's friction, computed here: the least squares of
/// `F(v_k) = W . sign(v_k) [1, q, q^2]`, `q = 1 - exp(-|v_k| / v_s)` (eq. (3)), each sample
/// weighted by the time it stands for (half of each neighbouring interval, the trapezoid
/// rule), from the normal equations solved by Gaussian elimination with partial pivoting.
/// Samples at v = 0 have a zero row and add nothing.
fn least_squares(steps: &[serde_json::Value], vs: f64) -> [f64; 3] {
    let t: Vec<f64> = steps.iter().map(|s| number(s, "t")).collect();
    let n = t.len();
    let mut weight = vec![0.0; n];
    for k in 0..n - 1 {
        weight[k] += 0.5 * (t[k + 1] - t[k]);
        weight[k + 1] += 0.5 * (t[k + 1] - t[k]);
    }
    let mut a = [[0.0; 4]; 3]; // [G | b]
    for (s, w) in steps.iter().zip(&weight) {
        let (v, f) = (number(s, "v"), number(s, "friction"));
        if v == 0.0 {
            continue;
        }
        let q = 1.0 - (-v.abs() / vs).exp();
        let row = [v.signum(), v.signum() * q, v.signum() * q * q];
        for i in 0..3 {
            a[i][3] += w * row[i] * f;
            for j in 0..3 {
                a[i][j] += w * row[i] * row[j];
            }
        }
    }
    for col in 0..3 {
        let pivot = (col..3)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .expect("a row");
        a.swap(col, pivot);
        for r in col + 1..3 {
            let m = a[r][col] / a[col][col];
            let top = a[col];
            for (c, x) in top.iter().enumerate().skip(col) {
                a[r][c] -= m * x;
            }
        }
    }
    let mut x = [0.0; 3];
    for r in (0..3).rev() {
        x[r] = (a[r][3] - (r + 1..3).map(|c| a[r][c] * x[c]).sum::<f64>()) / a[r][r];
    }
    x
}

/// `fit --from`'s least-squares weights are those computed here from the same samples, to
/// 1e-6 relative; returned: the fit's weights.
fn best_fit(dir: &Path, trace: &str, steps: &[serde_json::Value]) -> Vec<f64> {
    let fit = fit_from(dir, trace);
    assert_eq!(fit["vs"], VS, "{fit}");
    let best = numbers(&fit["weights"]);
    let own = least_squares(steps, VS);
    for i in 0..3 {
        assert!(
            (best[i] - own[i]).abs() <= 1e-6 * own[i].abs().max(1.0),
            "fit --from {best:?}, least squares here {own:?}"
        );
    }
    // and the learned W it reports is the trace's last
    assert_eq!(numbers(&fit["learned"]["weights"]), final_w(steps));
    best
}

fn max_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// configs/composite-staircase.toml (10 s of round trips at 0.02 to 4 mm/s, the composite law,
/// W(0) = 0): the run holds each of the eight speeds, and its final W is within 0.10 of the
/// best fit over the velocities it visited, in each component. The paper's law on the same
/// staircase (the data term off, kappa = 0) ends far from it: the bound could fail.
#[test]
fn on_the_staircase_the_weights_reach_the_best_fit() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let scenario = configs().join("composite-staircase.toml");
    let every = "trace.every=10";
    let steps = steps_of(d, &scenario, "staircase.mcap", &[every]);
    assert_eq!(steps.len(), 10_001);
    // every speed of the file is held, out and back, and the stage follows it within 5 %
    for speed in [0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0] {
        for sign in [1.0, -1.0] {
            let held: Vec<f64> = steps
                .iter()
                .filter(|s| (number(s, "v_ref") - sign * speed).abs() < 1e-9)
                .map(|s| number(s, "v"))
                .collect();
            assert!(held.len() >= 20, "{speed}: {} samples", held.len());
            assert!(
                held.iter().all(|v| (v - sign * speed).abs() < 0.05 * speed),
                "{speed}: {held:?}"
            );
        }
    }
    let best = best_fit(d, "staircase.mcap", &steps);
    let w = final_w(&steps);
    let off = max_distance(&w, &best);
    eprintln!("staircase: W(10 s) = {w:?}, best fit {best:?}, largest difference {off:.4}");
    assert!(off <= 0.10, "W {w:?} vs the best fit {best:?}");

    let paper = steps_of(
        d,
        &scenario,
        "paper.mcap",
        &[every, "controller.ismc-nn.composite.kappa=0"],
    );
    let paper_best = best_fit(d, "paper.mcap", &paper);
    let paper_off = max_distance(&final_w(&paper), &paper_best);
    eprintln!("staircase, the paper's law: largest difference {paper_off:.4}");
    assert!(paper_off > 1.0, "{:?} vs {paper_best:?}", final_w(&paper));
}

/// The 50 s run of configs/composite.toml, traced every 10th sample, and the best fit over it.
fn fifty_seconds_of_the_sine(dir: &Path) -> (Vec<serde_json::Value>, Vec<f64>) {
    let scenario = configs().join("composite.toml");
    let steps = steps_of(
        dir,
        &scenario,
        "sine.mcap",
        &["duration=50", "trace.every=10"],
    );
    assert_eq!(steps.len(), 50_001);
    let best = best_fit(dir, "sine.mcap", &steps);
    (steps, best)
}

/// configs/composite.toml for 50 s: the weights settle (they move by less than 0.01 over the
/// last 25 s), within 0.25 of the best fit's weights, on a curve within 1.10 times the
/// least-squares floor.
#[test]
fn on_the_50_s_sine_the_weights_settle_near_the_best_fit() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (steps, best) = fifty_seconds_of_the_sine(dir.path());
    let w = final_w(&steps);
    let half = numbers(&steps[25_000]["w"]);
    assert!((number(&steps[25_000], "t") - 25.0).abs() < 1e-9);
    let moved = max_distance(&w, &half);
    assert!(moved < 0.01, "W(25 s) {half:?}, W(50 s) {w:?}");
    let fit = fit_from(dir.path(), "sine.mcap");
    let (floor, learned) = (
        fit["rms_error"].as_f64().expect("rms"),
        fit["learned"]["rms_error"].as_f64().expect("rms"),
    );
    let off = max_distance(&w, &best);
    eprintln!(
        "sine, 50 s: W = {w:?}, best fit {best:?}, largest difference {off:.4}; RMS error \
         {learned:.4} against the floor {floor:.4} mm/s^2"
    );
    assert!(learned <= 1.10 * floor, "{learned} vs {floor}");
    assert!(off <= 0.25, "W {w:?} vs the best fit {best:?}");
}

/// A staircase's `speeds` are read as a list of numbers; a bad element is refused with exit 2,
/// at its path with its index, saying what it found and what it takes, in `check` and `run`,
/// from the file and from `--set`.
#[test]
fn staircase_speeds_errors_name_the_element() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let shipped = crate::support::shipped("composite-staircase.toml");
    let line = shipped
        .lines()
        .find(|l| l.starts_with("speeds = "))
        .expect("a speeds line");
    let ok = usm(
        &[
            "check",
            configs()
                .join("composite-staircase.toml")
                .to_str()
                .expect("UTF-8"),
            "--json",
        ],
        d,
    );
    assert_eq!(ok.status.code(), Some(0), "{}", text(&ok.stderr));
    let reference = &json_stdout(&ok)["reference"];
    assert_eq!(reference["kind"], "staircase");
    assert_eq!(
        numbers(&reference["speeds"]),
        [0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0]
    );
    for (speeds, path, says) in [
        ("[0.1, -1.0]", "reference.speeds[1]", "found -1"),
        ("[0.1, 0.2, 0.0]", "reference.speeds[2]", "a speed > 0"),
        (
            "[0.1, \"fast\"]",
            "reference.speeds[1]",
            "expected a number",
        ),
        ("[0.1, [1.0]]", "reference.speeds[1]", "expected a number"),
        ("[]", "reference.speeds", "1 to 1000 speeds"),
        ("4.0", "reference.speeds", "expected a list"),
    ] {
        let file = d.join("bad.toml");
        std::fs::write(&file, shipped.replace(line, &format!("speeds = {speeds}"))).expect("write");
        let file = file.to_str().expect("UTF-8");
        for args in [&["check", file][..], &["run", file, "--no-trace"]] {
            let out = usm(args, d);
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{speeds}: {err}");
            assert!(err.contains(&format!("`{path}`")), "{speeds}: {err}");
            assert!(err.contains(says), "{speeds}: {err}");
            assert!(!err.contains("panicked"), "{err}");
        }
    }
    let scenario = configs().join("composite-staircase.toml");
    let scenario = scenario.to_str().expect("UTF-8");
    let out = usm(&["check", scenario, "--set", "reference.speeds[3]=-2"], d);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`reference.speeds[3]`") && err.contains("found -2"),
        "{err}"
    );
    let out = usm(&["check", scenario, "--set", "reference.speeds[3]=0.3"], d);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    // a JSON scenario likewise: the resolved file with one element made negative
    let mut doc = json_stdout(&ok);
    doc["reference"]["speeds"][5] = serde_json::json!(-0.5);
    let file = d.join("bad.json");
    std::fs::write(&file, doc.to_string()).expect("write");
    let out = usm(&["check", file.to_str().expect("UTF-8")], d);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`reference.speeds[5]`") && err.contains("found -0.5"),
        "{err}"
    );
}

/// The figures of the learned curve in docs/composite.md (docs/figures/composite-*.svg),
/// redrawn by the commands that page gives, equal the committed ones byte for byte.
#[test]
fn the_composite_figures_are_those_the_documented_commands_draw() {
    let page = doc("composite.md");
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    for (scenario, set, trace, figure) in [
        (
            "composite.toml",
            None,
            "composite.mcap",
            "composite-learned.svg",
        ),
        (
            "composite.toml",
            Some("controller.ismc-nn.composite.kappa=0"),
            "paper-law.mcap",
            "composite-paper-law.svg",
        ),
        (
            "composite-staircase.toml",
            None,
            "staircase.mcap",
            "composite-staircase.svg",
        ),
    ] {
        let run = match set {
            Some(s) => {
                format!("cargo run -p usm-cli -- run configs/{scenario} --set {s} -o {trace}")
            }
            None => format!("cargo run -p usm-cli -- run configs/{scenario} -o {trace}"),
        };
        let fit =
            format!("cargo run -p usm-cli -- fit --from {trace} --plot docs/figures/{figure}");
        for command in [&run, &fit] {
            assert!(
                page.contains(command.as_str()),
                "docs/composite.md gives `{command}`"
            );
        }
        assert!(
            page.contains(&format!("](figures/{figure})")),
            "docs/composite.md shows {figure}"
        );
        let mut args = vec!["run", "", "-o", trace];
        let path = configs().join(scenario);
        args[1] = path.to_str().expect("UTF-8");
        if let Some(s) = set {
            args.extend_from_slice(&["--set", s]);
        }
        let out = usm(&args, d);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let out = usm(&["fit", "--from", trace, "--plot", figure], d);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let fresh = std::fs::read(d.join(figure)).expect("the figure");
        let committed = std::fs::read(root().join("docs/figures").join(figure))
            .unwrap_or_else(|e| panic!("docs/figures/{figure}: {e}"));
        assert!(
            fresh == committed,
            "docs/figures/{figure} is stale: regenerate it with `{run}` and `{fit}`"
        );
        assert!(fresh.len() < 300_000, "{figure}: {} bytes", fresh.len());
    }
}
