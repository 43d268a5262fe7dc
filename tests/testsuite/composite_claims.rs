//! What composite learning claims (docs/design.md §9, "Measuring the learned curve"), each
//! against values computed here from a run's CSV trace, independently of `usm-cli fit`: the
//! learned curve's RMS error over |v| uniform in [0, vmax] (vmax the largest |v| visited up
//! to the time scored) against the least-squares floor on that range, by composite Simpson
//! and Gaussian elimination where `fit` uses graded Gauss-Legendre and an SVD; `fit --from
//! --at --after` is cross-checked against them to 1e-6 relative.

use std::path::{Path, PathBuf};

use crate::support::{configs, json_stdout, text, usm};

/// Simpson intervals over [0, vmax]: with the Stribeck scale 1 / beta1 = 0.05 mm/s and vmax
/// about 7.4 mm/s, h = 3.7e-4 mm/s, and the rule's error on the mean square is below 1e-10.
const SIMPSON: usize = 20_000;

/// One sample of a CSV trace: the columns the claims use.
#[derive(Clone, Debug)]
struct Sample {
    t: f64,
    v: f64,
    v_ref: f64,
    u: f64,
    friction: f64,
    w: [f64; 3],
}

fn parse_csv(text: &str) -> Vec<Sample> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    let (t, v, v_ref, u, f) = (col("t"), col("v"), col("v_ref"), col("u"), col("friction"));
    let w = [col("w0"), col("w1"), col("w2")];
    lines
        .map(|line| {
            let cells: Vec<&str> = line.split(',').collect();
            let x = |i: usize| -> f64 { cells[i].parse().expect("a number") };
            Sample {
                t: x(t),
                v: x(v),
                v_ref: x(v_ref),
                u: x(u),
                friction: x(f),
                w: [x(w[0]), x(w[1]), x(w[2])],
            }
        })
        .collect()
}

/// The friction of configs/composite.toml for v > 0, eq. (2) written out (mm/s^2):
/// `direction (1 + 1.1 exp(-20 v) + 0.5 (1 - exp(-1.5 v)))`, direction +1 for the paper's
/// sign, -1 for the opposing one.
fn friction(direction: f64, v: f64) -> f64 {
    direction * (1.0 + 1.1 * (-20.0 * v).exp() + 0.5 * (1.0 - (-1.5 * v).exp()))
}

/// The basis of eq. (3) for v > 0: [1, q, q^2], q = 1 - exp(-v / v_s).
fn phi(vs: f64, v: f64) -> [f64; 3] {
    let q = 1.0 - (-v / vs).exp();
    [1.0, q, q * q]
}

/// The moments over v uniform in [0, vmax] by composite Simpson: `G = mean phi phi^T`,
/// `b = mean F phi`, `c = mean F^2`, and the floor `min_W sqrt(mean (F - W.phi)^2)` with its
/// weights, from the normal equations solved by Gaussian elimination with partial pivoting,
/// the residual integrated directly.
struct Moments {
    g: [[f64; 3]; 3],
    b: [f64; 3],
    c: f64,
    floor: f64,
    best: [f64; 3],
}

fn simpson_mean(vmax: f64, f: &dyn Fn(f64) -> f64) -> f64 {
    let h = vmax / SIMPSON as f64;
    let mut sum = f(0.0) + f(vmax);
    for i in 1..SIMPSON {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
    }
    sum * h / 3.0 / vmax
}

fn moments(direction: f64, vs: f64, vmax: f64) -> Moments {
    // one pass of Simpson for all ten moments
    let h = vmax / SIMPSON as f64;
    let (mut g, mut b, mut c) = ([[0.0; 3]; 3], [0.0; 3], 0.0);
    for i in 0..=SIMPSON {
        let weight = if i == 0 || i == SIMPSON {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        } * h
            / 3.0
            / vmax;
        let v = i as f64 * h;
        let (p, f) = (phi(vs, v), friction(direction, v));
        for r in 0..3 {
            b[r] += weight * f * p[r];
            for k in 0..3 {
                g[r][k] += weight * p[r] * p[k];
            }
        }
        c += weight * f * f;
    }
    let best = solve(g, b);
    let floor = simpson_mean(vmax, &|v| {
        let p = phi(vs, v);
        (friction(direction, v) - (0..3).map(|i| best[i] * p[i]).sum::<f64>()).powi(2)
    })
    .sqrt();
    Moments {
        g,
        b,
        c,
        floor,
        best,
    }
}

fn solve(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> [f64; 3] {
    for col in 0..3 {
        let pivot = (col..3)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .expect("a row");
        a.swap(col, pivot);
        b.swap(col, pivot);
        for r in col + 1..3 {
            let m = a[r][col] / a[col][col];
            let row = a[col];
            for (c, x) in row.iter().enumerate().skip(col) {
                a[r][c] -= m * x;
            }
            b[r] -= m * b[col];
        }
    }
    let mut x = [0.0; 3];
    for r in (0..3).rev() {
        x[r] = (b[r] - (r + 1..3).map(|c| a[r][c] * x[c]).sum::<f64>()) / a[r][r];
    }
    x
}

impl Moments {
    /// The RMS error of `w` over the range, from the moments: sqrt(c - 2 w.b + w^T G w).
    fn rms(&self, w: &[f64; 3]) -> f64 {
        let mut s = self.c;
        for i in 0..3 {
            s -= 2.0 * w[i] * self.b[i];
            for k in 0..3 {
                s += w[i] * w[k] * self.g[i][k];
            }
        }
        s.max(0.0).sqrt()
    }
}

/// The range measure at the trace's last sample: (learned RMS, floor, vmax).
fn at_end(samples: &[Sample], direction: f64, vs: f64) -> (f64, f64, f64) {
    let vmax = samples.iter().fold(0.0_f64, |m, s| m.max(s.v.abs()));
    let m = moments(direction, vs, vmax);
    let w = samples.last().expect("a sample").w;
    // the learned error integrated directly, beside the moments' form
    let direct = simpson_mean(vmax, &|v| {
        let p = phi(vs, v);
        (friction(direction, v) - (0..3).map(|i| w[i] * p[i]).sum::<f64>()).powi(2)
    })
    .sqrt();
    assert!(
        (direct - m.rms(&w)).abs() <= 1e-9 * direct,
        "{direct} vs {}",
        m.rms(&w)
    );
    (direct, m.floor, vmax)
}

/// The worst learned / floor over the samples from `after` on: (ratio, its time, samples).
fn worst_from(samples: &[Sample], direction: f64, vs: f64, after: f64) -> (f64, f64, usize) {
    let mut vmax = 0.0_f64;
    let mut m: Option<(f64, Moments)> = None;
    let (mut worst, mut when, mut n) = (f64::NEG_INFINITY, 0.0, 0);
    for s in samples {
        vmax = vmax.max(s.v.abs());
        if s.t < after {
            continue;
        }
        if m.as_ref().is_none_or(|(at, _)| vmax > *at) {
            m = Some((vmax, moments(direction, vs, vmax)));
        }
        let (_, mom) = m.as_ref().expect("moments");
        let ratio = mom.rms(&s.w) / mom.floor;
        n += 1;
        if ratio > worst {
            (worst, when) = (ratio, s.t);
        }
    }
    (worst, when, n)
}

/// `a` and `b` agree to `rel` relative.
fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// configs/composite.toml, or it without its `[controller.ismc-nn.composite]` table (eq. (20)
/// alone, everything else the same), written into `dir`.
fn scenario(dir: &Path, composite: bool) -> PathBuf {
    let path = configs().join("composite.toml");
    if composite {
        return path;
    }
    let file = std::fs::read_to_string(&path).expect("composite.toml");
    let start = file
        .find("\n[controller.ismc-nn.composite]")
        .expect("the composite table");
    let end = file[start..].find("\n[sim]").expect("[sim] after it") + start;
    let plain = format!("{}{}", &file[..start], &file[end..]);
    assert!(!plain.contains("kappa"), "{plain}");
    let out = dir.join("paper-law.toml");
    std::fs::write(&out, plain).expect("write the scenario");
    out
}

/// A run of `file` with `set` overrides: its CSV samples, its metrics (`run --json`), and
/// `fit --from` of its MCAP trace with `fit_args`, as JSON.
struct Run {
    samples: Vec<Sample>,
    metrics: serde_json::Value,
    fit: Option<serde_json::Value>,
}

fn run(dir: &Path, name: &str, file: &Path, set: &[&str], fit_args: Option<&[&str]>) -> Run {
    let (mcap, csv) = (
        dir.join(format!("{name}.mcap")),
        dir.join(format!("{name}.csv")),
    );
    let mut args = vec![
        "run",
        file.to_str().expect("UTF-8 path"),
        "--json",
        "--csv",
        csv.to_str().expect("UTF-8 path"),
    ];
    if fit_args.is_some() {
        args.extend(["-o", mcap.to_str().expect("UTF-8 path")]);
    } else {
        args.push("--no-trace");
    }
    for s in set {
        args.extend(["--set", s]);
    }
    let out = usm(&args, dir);
    assert_eq!(out.status.code(), Some(0), "{name}: {}", text(&out.stderr));
    let metrics = json_stdout(&out)["metrics"].clone();
    let samples = parse_csv(&std::fs::read_to_string(&csv).expect("the CSV trace"));
    let fit = fit_args.map(|extra| {
        let mut args = vec![
            "fit",
            "--from",
            mcap.to_str().expect("UTF-8 path"),
            "--json",
        ];
        args.extend_from_slice(extra);
        let out = usm(&args, dir);
        assert_eq!(out.status.code(), Some(0), "{name}: {}", text(&out.stderr));
        json_stdout(&out)
    });
    Run {
        samples,
        metrics,
        fit,
    }
}

/// The range measure at 5 s and the worst ratio from 1 s on, here and by `fit --from --at 5
/// --after 1`, which must agree to 1e-6: (ratio at 5 s, worst ratio from 1 s, its time).
fn claims_of(name: &str, r: &Run, direction: f64, vs: f64) -> (f64, f64, f64) {
    // the friction written out here is the trace's
    for s in r.samples.iter().filter(|s| s.v > 0.0) {
        assert!(
            (s.friction - friction(direction, s.v)).abs() < 1e-12,
            "{name}: F({}) = {} in the trace",
            s.v,
            s.friction
        );
    }
    assert_eq!(r.samples.last().expect("a sample").t, 5.0);
    let (learned, floor, vmax) = at_end(&r.samples, direction, vs);
    let (worst, when, n) = worst_from(&r.samples, direction, vs, 1.0);
    let fit = r.fit.as_ref().expect("fit --from");
    let range = &fit["range"];
    let got = |v: &serde_json::Value| v.as_f64().expect("a number");
    assert_eq!(got(&fit["at"]["t"]), 5.0, "{name}");
    assert_eq!(got(&range["vmax"]), vmax, "{name}");
    for (what, mine, theirs) in [
        ("learned", learned, got(&range["learned"]["rms_error"])),
        ("floor", floor, got(&range["floor"]["rms_error"])),
        ("ratio", learned / floor, got(&range["ratio"])),
        ("worst", worst, got(&fit["after"]["ratio"])),
    ] {
        assert!(
            close(mine, theirs, 1e-6),
            "{name}: {what} {mine} vs fit's {theirs}"
        );
    }
    assert_eq!(got(&fit["after"]["t"]), when, "{name}");
    assert_eq!(fit["after"]["samples"], n, "{name}");
    (learned / floor, worst, when)
}

/// `rms u` and the total variation `sum |u_k - u_(k-1)|` (V) of a trace's applied control.
fn rms_and_tv(samples: &[Sample]) -> (f64, f64) {
    let n = samples.len() as f64;
    let rms = (samples.iter().map(|s| s.u * s.u).sum::<f64>() / n).sqrt();
    let tv = samples.windows(2).map(|p| (p[1].u - p[0].u).abs()).sum();
    (rms, tv)
}

/// configs/composite.toml as shipped, with the opposing friction sign and with v_s = 1: at
/// 5 s the learned curve is within 1.10 x the floor on the range measure, and within 2 x at
/// every traced sample from t = 1 s on; eq. (20) alone on the same scenarios stays above 3 x.
/// The shipped pair is traced at every sample, so that rms u and the total variation of u
/// come from the trace: the composite law tracks no worse than eq. (20) alone (e_ss and e_rms
/// of the runs' metrics), its rms u within 0.1 %, its total variation at most 1 % higher.
#[test]
fn the_learned_curve_is_near_the_floor_and_tracking_is_kept() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let fit_args: &[&str] = &["--at", "5", "--after", "1"];
    let (with, without) = (scenario(d, true), scenario(d, false));
    let every = "trace.every=10";
    let opposing = "plant.friction.sign=\"opposing\"";
    let vs1 = "controller.ismc-nn.v_s=1.0";
    let cases: [(&str, &[&str], f64, f64); 3] = [
        ("shipped", &[], 1.0, 0.19),
        ("opposing", &[every, opposing], -1.0, 0.19),
        ("v_s = 1", &[every, vs1], 1.0, 1.0),
    ];
    let mut shipped = None;
    for (name, set, direction, vs) in cases {
        let c = run(d, "c", &with, set, Some(fit_args));
        let p = run(d, "p", &without, set, Some(fit_args));
        let (at5, worst, when) = claims_of(name, &c, direction, vs);
        let (paper5, _, _) = claims_of(name, &p, direction, vs);
        eprintln!(
            "{name}: composite {at5:.4} x the floor at 5 s, at worst {worst:.4} x (t = {when} \
             s) from 1 s on; eq. (20) alone {paper5:.4} x at 5 s"
        );
        assert!(at5 <= 1.10, "{name}: {at5} x the floor at 5 s");
        assert!(worst <= 2.0, "{name}: {worst} x the floor at t = {when} s");
        assert!(paper5 > 3.0, "{name}: eq. (20) alone {paper5} x the floor");
        if set.is_empty() {
            shipped = Some((c, p));
        }
    }
    let (c, p) = shipped.expect("the shipped case");
    assert_eq!(c.samples.len(), 50_001, "every sample traced");
    let m = |r: &Run, key: &str| r.metrics[key].as_f64().expect(key);
    for key in ["e_ss", "e_rms"] {
        eprintln!(
            "{key}: composite {:e}, eq. (20) alone {:e} mm",
            m(&c, key),
            m(&p, key)
        );
        assert!(m(&c, key) <= m(&p, key), "{key}");
    }
    let ((c_rms, c_tv), (p_rms, p_tv)) = (rms_and_tv(&c.samples), rms_and_tv(&p.samples));
    eprintln!(
        "rms u {c_rms} vs {p_rms} V ({:+.4} %), total variation {c_tv} vs {p_tv} V ({:+.3} %)",
        100.0 * (c_rms / p_rms - 1.0),
        100.0 * (c_tv / p_tv - 1.0)
    );
    assert!((c_rms / p_rms - 1.0).abs() <= 1e-3);
    assert!(c_tv <= 1.01 * p_tv);
}

/// With Gaussian noise of 1e-5 mm on the measured position (the velocity measured exactly,
/// as shipped), the learned curve at 5 s stays within 1.2 x the floor.
#[test]
fn position_noise_keeps_the_curve_near_the_floor() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let set = ["trace.every=10", "sensor.noise_std=1e-5"];
    let c = run(
        d,
        "noisy",
        &scenario(d, true),
        &set,
        Some(&["--at", "5", "--after", "1"]),
    );
    let (at5, worst, when) = claims_of("noise", &c, 1.0, 0.19);
    eprintln!("noise: {at5:.4} x the floor at 5 s, at worst {worst:.4} x (t = {when} s) from 1 s");
    assert!(at5 <= 1.2, "{at5} x the floor at 5 s");
}

/// `--at T` scores the sample at or before T: its W, and vmax and the floor over the samples
/// up to it, as computed here from the CSV trace at t = 2 s.
#[test]
fn at_scores_the_sample_at_or_before_the_time() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let r = run(
        d,
        "at",
        &scenario(d, true),
        &["trace.every=10", "duration=2.5"],
        Some(&["--at", "2.0005"]),
    );
    let fit = r.fit.as_ref().expect("fit");
    assert_eq!(fit["at"]["asked"], 2.0005);
    assert_eq!(fit["at"]["t"], 2.0);
    let upto: Vec<Sample> = r.samples.iter().filter(|s| s.t <= 2.0).cloned().collect();
    let w: Vec<f64> = fit["learned"]["weights"]
        .as_array()
        .expect("W")
        .iter()
        .map(|x| x.as_f64().expect("a weight"))
        .collect();
    assert_eq!(w, upto.last().expect("a sample").w);
    let (learned, floor, vmax) = at_end(&upto, 1.0, 0.19);
    let range = &fit["range"];
    assert_eq!(range["vmax"].as_f64(), Some(vmax));
    assert!(close(
        range["learned"]["rms_error"].as_f64().expect("rms"),
        learned,
        1e-6
    ));
    assert!(close(
        range["floor"]["rms_error"].as_f64().expect("rms"),
        floor,
        1e-6
    ));
    let best = moments(1.0, 0.19, vmax).best;
    let theirs = range["floor"]["weights"].as_array().expect("weights");
    for i in 0..3 {
        assert!(
            (theirs[i].as_f64().expect("a weight") - best[i]).abs() < 1e-5,
            "{theirs:?} vs {best:?}"
        );
    }
    // the time-weighted floor is over the samples up to 2 s: 2001 rows
    assert_eq!(fit["rows"], 2001);
    // the text report says the same, and --after's worst up to --at
    let mcap = d.join("at.mcap");
    let args = [
        "fit",
        "--from",
        mcap.to_str().expect("UTF-8 path"),
        "--at",
        "2.0005",
    ];
    let out = usm(&[&args[..], &["--after", "1"]].concat(), d);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let report = text(&out.stdout);
    let (worst, when, n) = worst_from(&upto, 1.0, 0.19, 1.0);
    for line in [
        format!("{:.4} x the floor (the range measure)", learned / floor),
        format!("from t = 1.000 s to 2.000 s ({n} samples)"),
        format!("at worst {worst:.4} x the floor"),
        format!("at t = {when:.3} s"),
        "(the weights W of the sample at t = 2.000 s, --at 2.0005,".to_owned(),
    ] {
        assert!(report.contains(&line), "{line}: {report}");
    }
}

/// A staircase reference that stops: round trips at 0.1 to 6 mm/s (jerk-limited moves, as a
/// positioning stage makes them), once, then held still for the rest of the run.
const MOVES_THEN_HOLD: &str = "reference={ kind = \"staircase\", speeds = [0.1, 0.5, 1.0, \
    2.0, 4.0, 6.0], cruise = 0.2, hold = 0.05, repeat = false }";

/// max over the samples with t in [from, from + 1] of |W(t) - W(from)| (mm/s^2, the largest
/// component), and the largest |v_ref| there (mm/s).
fn drift(samples: &[Sample], from: f64) -> (f64, f64) {
    let window: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.t >= from - 1e-9 && s.t <= from + 1.0 + 1e-9)
        .collect();
    let w0 = window[0].w;
    let dw = window
        .iter()
        .flat_map(|s| (0..3).map(move |i| (s.w[i] - w0[i]).abs()))
        .fold(0.0, f64::max);
    let v_ref = window.iter().map(|s| s.v_ref.abs()).fold(0.0, f64::max);
    (dw, v_ref)
}

/// Motion at every speed of a staircase, then the reference holds still for more than a
/// second: from the sample at which it stops, the composite law's weights move by at most
/// 0.01 mm/s^2 over the next second, where eq. (20) alone drifts by more than 0.1.
#[test]
fn the_weights_hold_still_while_the_reference_does() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let set = ["duration=5", MOVES_THEN_HOLD];
    let c = run(d, "hold-c", &scenario(d, true), &set, None);
    let p = run(d, "hold-p", &scenario(d, false), &set, None);
    // the first sample of the hold: the reference is still from it to the end
    let last_moving = c
        .samples
        .iter()
        .rposition(|s| s.v_ref != 0.0)
        .expect("the reference moves");
    let stop = c.samples[last_moving + 1].t;
    assert!(
        stop > 1.0 && stop + 1.0 < 5.0,
        "the staircase stops at {stop} s"
    );
    for r in [&c, &p] {
        let (_, v_ref) = drift(&r.samples, stop);
        assert_eq!(v_ref, 0.0, "the reference moves in the hold");
    }
    let (c_dw, _) = drift(&c.samples, stop);
    let (p_dw, _) = drift(&p.samples, stop);
    eprintln!(
        "max |dW| over the second from the stop at {stop} s: composite {c_dw:.3e}, eq. (20) \
         alone {p_dw:.3} mm/s^2"
    );
    assert!(c_dw <= 0.01, "composite: {c_dw}");
    assert!(p_dw > 0.1, "eq. (20) alone: {p_dw}");
}

/// Bad --at and --after are refused with exit 2, saying what is wrong and what is expected.
#[test]
fn bad_times_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let r = run(
        d,
        "short",
        &scenario(d, true),
        &["trace.every=10", "duration=0.3"],
        Some(&[]),
    );
    assert!(r.fit.is_some());
    let mcap = d.join("short.mcap");
    let mcap = mcap.to_str().expect("UTF-8 path");
    for (args, says) in [
        (
            vec!["--from", mcap, "--at", "0.5"],
            "runs from t = 0 s to t = 0.3 s",
        ),
        (
            vec!["--from", mcap, "--at", "-1"],
            "expected a time in that span",
        ),
        (
            vec!["--from", mcap, "--after", "0.4"],
            "last sample is at t = 0.3 s",
        ),
        (
            vec!["--from", mcap, "--at", "0.1", "--after", "0.2"],
            "expected --after <= --at",
        ),
        (vec!["--from", mcap, "--after", "0"], "had not moved"),
        (vec!["--at", "1"], "no trace is given"),
        (vec!["--after", "1"], "fit --from TRACE.mcap --after 1"),
        (
            vec!["--from", mcap, "--at", "soon"],
            "expected a time of the traced run in s",
        ),
        (vec!["--from", mcap, "--at", "inf"], "found inf"),
    ] {
        let mut all = vec!["fit"];
        all.extend_from_slice(&args);
        let out = usm(&all, d);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!err.contains("panicked") && out.stdout.is_empty(), "{err}");
    }
}
