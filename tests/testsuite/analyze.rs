//! `usm-cli analyze` end to end: the sampled loop's poles against closed forms derived here
//! from the controllers' equations, its margins against a closed form and against the
//! closed loop's own poles with the gains scaled, the JSON's shape, unstable loops and bad
//! input.

use std::process::{Command, Output};

use crate::support::{BIN, configs, json_stdout, text};

/// `usm-cli ARGS...` run in `configs/`.
fn usm(args: &[&str]) -> Output {
    crate::support::usm(args, &configs())
}

/// `usm-cli analyze FILE --json ARGS...`, which must succeed.
fn analyze(file: &str, args: &[&str]) -> serde_json::Value {
    let mut all = vec!["analyze", file, "--json"];
    all.extend_from_slice(args);
    let out = usm(&all);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    json_stdout(&out)
}

/// A complex number.
#[derive(Clone, Copy, Debug, PartialEq)]
struct C(f64, f64);

impl C {
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
}

fn pair(v: &serde_json::Value) -> C {
    C(
        v[0].as_f64().expect("a number"),
        v[1].as_f64().expect("a number"),
    )
}

/// The s-plane poles of a JSON analysis.
fn s_poles(a: &serde_json::Value) -> Vec<C> {
    a["poles"]
        .as_array()
        .expect("poles")
        .iter()
        .map(|p| pair(&p["s"]))
        .collect()
}

/// The paper's gains (configs/paper-ismc.toml, section IV-B) and model (26).
const K1: f64 = 10.0;
const K2: f64 = 2000.0;
const XI1: f64 = 800.0;
const XI2: f64 = 700.0;
const A1: f64 = 202.0;
const A0: f64 = 248.4;
const B0: f64 = 4940.0;

/// With exact state and the model term cancelling the nominal plant, eq. (22) with km = 0 gives
/// `k1 e'' = -[(1 + xi1 xi2) sigma1 + (xi1 + xi2) sigma2 + k2 e']`, `z' = e`, whose
/// characteristic polynomial is `(k1 s + k2)(s^2 + (xi1 + xi2) s + xi1 xi2 + 1)`: the poles
/// -k2/k1 = -200 and -750 -/+ sqrt(2499) = -799.99, -700.01 rad/s. The sampled loop's
/// s-equivalents approach them with an error proportional to Ts (the hold's half-sample lag):
/// halving Ts halves it.
#[test]
fn ismc_poles_approach_the_continuous_ones_as_ts_shrinks() {
    let half_gap = (((XI1 - XI2) / 2.0).powi(2) - 1.0).sqrt();
    let exact = [
        -K2 / K1,
        -(XI1 + XI2) / 2.0 + half_gap,
        -(XI1 + XI2) / 2.0 - half_gap,
    ];
    assert!((exact[1] + 700.01).abs() < 1e-3 && (exact[2] + 799.99).abs() < 1e-3);
    let mut errors: Vec<[f64; 3]> = Vec::new();
    let steps = [4e-6, 2e-6, 1e-6, 5e-7];
    for ts in steps {
        let a = analyze(
            "paper-ismc.toml",
            &["--set", &format!("controller.ismc-nn.ts={ts:e}")],
        );
        assert_eq!(a["controller"], "ismc");
        assert_eq!(a["stable"], true);
        let s = s_poles(&a);
        assert_eq!(s.len(), 3, "{a}");
        // each pole is real; z = e^(s Ts)
        for (p, s) in a["poles"].as_array().expect("poles").iter().zip(&s) {
            assert!(s.1.abs() < 1e-9, "{s:?}");
            let z = pair(&p["z"]);
            assert!((z.0 - (s.0 * ts).exp()).abs() < 1e-12 && z.1.abs() < 1e-15);
        }
        let mut re: Vec<f64> = s.iter().map(|s| s.0).collect();
        re.sort_by(|a, b| b.total_cmp(a));
        errors.push([0, 1, 2].map(|i| (re[i] - exact[i]).abs()));
    }
    for (ts, e) in steps.iter().zip(&errors) {
        // the integral pole is nearly exact; the others within 0.02 % per us of Ts
        assert!(e[0] < 1e-3, "Ts = {ts}: {e:?}");
        assert!(
            e[1] < 2.5 * ts * 1e6 && e[2] < 3.5 * ts * 1e6,
            "Ts = {ts}: {e:?}"
        );
    }
    for w in errors.windows(2) {
        for i in [1, 2] {
            let ratio = w[0][i] / w[1][i];
            assert!((1.85..2.15).contains(&ratio), "{errors:?}");
        }
    }
}

/// configs/paper-pid.toml places the PID's three poles at -500 rad/s on the nominal plant:
/// `s^3 + (a1 + b0 kd) s^2 + (a0 + b0 kp) s + b0 ki = (s + 500)^3`. A triple pole splits under
/// any perturbation (by its cube root), so the poles themselves are compared loosely; the
/// polynomial's coefficients, the poles' symmetric functions, approach the design's
/// 1500, 750000 and 1.25e8 in proportion to Ts, to the rounding of the file's gains.
#[test]
fn pid_poles_approach_the_design() {
    let (kp, ki, kd) = (151.77, 25304.0, 0.26275);
    let design = [A1 + B0 * kd, A0 + B0 * kp, B0 * ki];
    for (d, placed) in design.iter().zip([1500.0, 750_000.0, 1.25e8]) {
        assert!((d / placed - 1.0).abs() < 2e-5, "{d} vs {placed}");
    }
    // the file's Ts: three damped poles around 500 rad/s
    let a = analyze("paper-pid.toml", &[]);
    assert_eq!(a["controller"], "pid");
    for p in a["poles"].as_array().expect("poles") {
        let (wn, zeta) = (
            p["wn"].as_f64().expect("wn"),
            p["zeta"].as_f64().expect("zeta"),
        );
        assert!((350.0..650.0).contains(&wn) && zeta > 0.99, "{p}");
    }
    let mut previous: Option<[f64; 3]> = None;
    for ts in [1e-5, 5e-6, 2.5e-6] {
        let a = analyze(
            "paper-pid.toml",
            &["--set", &format!("controller.pid.ts={ts:e}")],
        );
        let s = s_poles(&a);
        assert_eq!(s.len(), 3);
        let neg = |c: C| C(-c.0, -c.1);
        let e1 = neg(s[0].add(s[1]).add(s[2]));
        let e2 = s[0].mul(s[1]).add(s[0].mul(s[2])).add(s[1].mul(s[2]));
        let e3 = neg(s[0].mul(s[1]).mul(s[2]));
        let rel = [e1, e2, e3]
            .iter()
            .zip(design)
            .map(|(e, d)| {
                assert!(e.1.abs() < 1e-6 * d, "{e:?}");
                (e.0 / d - 1.0).abs()
            })
            .collect::<Vec<_>>();
        let rel = [rel[0], rel[1], rel[2]];
        for r in rel {
            assert!(r < 800.0 * ts, "Ts = {ts}: {rel:?}");
        }
        if let Some(p) = previous {
            for i in 0..3 {
                assert!((1.8..2.2).contains(&(p[i] / rel[i])), "{p:?} then {rel:?}");
            }
        }
        previous = Some(rel);
    }
}

/// With `km = 0` and W frozen, ISMC is a PID plus feed-forward (the rustdoc of
/// `ismc_nn::BacksteppingLaw`): the PID with
///
/// ```text
/// kp = ((1 + xi1 xi2) k1 + (xi1 + xi2) k2) / (b0 k1) - a0 / b0
/// ki = (1 + xi1 xi2) k2 / (b0 k1)
/// kd = ((xi1 + xi2) k1 + k2) / (b0 k1) - a1 / b0
/// ```
///
/// has the same closed-loop poles but for the integral rule (trapezoid against backward
/// Euler), a difference that shrinks with Ts: within 0.3 % at Ts = 1 us, 0.03 % at 0.1 us.
#[test]
fn ismc_is_a_pid_plus_feedforward() {
    let kp = ((1.0 + XI1 * XI2) * K1 + (XI1 + XI2) * K2) / (B0 * K1) - A0 / B0;
    let ki = (1.0 + XI1 * XI2) * K2 / (B0 * K1);
    let kd = ((XI1 + XI2) * K1 + K2) / (B0 * K1) - A1 / B0;
    for (ts, tolerance) in [(1e-6, 3e-3), (1e-7, 3e-4)] {
        let pid = format!(
            "controller.pid={{ ts = {ts:e}, kp = {kp}, ki = {ki}, kd = {kd}, \
             derivative_setpoint_weight = 1.0, \
             feedforward = {{ a1 = {A1}, a0 = {A0}, b0 = {B0} }} }}"
        );
        let p = analyze("paper-ismc.toml", &["--set", &pid, "--controller", "pid"]);
        assert_eq!(p["plant"]["source"], "controller.pid.feedforward");
        let ts_set = format!("controller.ismc-nn.ts={ts:e}");
        let i = analyze("paper-ismc.toml", &["--set", &ts_set]);
        let (sp, si) = (s_poles(&p), s_poles(&i));
        assert_eq!(sp.len(), 3);
        for (a, b) in sp.iter().zip(&si) {
            let d = C(a.0 - b.0, a.1 - b.1).abs();
            assert!(d < tolerance * b.abs(), "Ts = {ts}: {sp:?} vs {si:?}");
        }
    }
}

/// A proportional controller `u = -K x` on the ZOH of `b0 / ((s - p1)(s - p2))` (the paper's
/// plant: p1, p2 = -1.24, -200.76): `G(z) = (n1 z + n2) / ((z - e1)(z - e2))` with
/// `ei = e^(pi Ts)`, `ci = (ei - 1) / pi`, `n1 = b0 (c1 - c2) / (p1 - p2)`,
/// `n2 = b0 (c2 e1 - c1 e2) / (p1 - p2)`. The closed loop is `z^2 + alpha z + beta` with
/// `alpha = K n1 - e1 - e2`, `beta = e1 e2 + K n2`; by Jury's test it stays stable while
/// `beta < 1` and `1 - alpha + beta > 0`, so the gain margin is the smaller of
/// `(1 - e1 e2) / n2` and `(1 + e1 + e2 + e1 e2) / (n1 - n2)` over K.
#[test]
fn margins_of_a_proportional_loop_against_the_closed_form() {
    let ts = 1e-3;
    let k = 1.0;
    let disc = (A1 * A1 - 4.0 * A0).sqrt();
    let (p1, p2) = ((-A1 + disc) / 2.0, (-A1 - disc) / 2.0);
    let (e1, e2) = ((p1 * ts).exp(), (p2 * ts).exp());
    let (c1, c2) = ((e1 - 1.0) / p1, (e2 - 1.0) / p2);
    let n1 = B0 * (c1 - c2) / (p1 - p2);
    let n2 = B0 * (c2 * e1 - c1 * e2) / (p1 - p2);
    let k_crit = ((1.0 - e1 * e2) / n2).min((1.0 + e1 + e2 + e1 * e2) / (n1 - n2));
    let g = |z: C| {
        let num = C(n1 * z.0 + n2, n1 * z.1);
        let den = C(z.0 - e1, z.1).mul(C(z.0 - e2, z.1));
        num.div(den)
    };
    let set = format!(
        "controller.pid={{ ts = {ts}, kp = {k}, ki = 0.0, kd = 0.0, \
         derivative_setpoint_weight = 1.0, velocity = \"measured\" }}"
    );
    let a = analyze("paper-pid.toml", &["--set", &set]);
    assert_eq!(a["stable"], true);
    // the poles: the roots of z^2 + alpha z + beta
    let (alpha, beta) = (k * n1 - e1 - e2, e1 * e2 + k * n2);
    let d = alpha * alpha - 4.0 * beta;
    let roots = if d >= 0.0 {
        vec![
            C((-alpha - d.sqrt()) / 2.0, 0.0),
            C((-alpha + d.sqrt()) / 2.0, 0.0),
        ]
    } else {
        vec![
            C(-alpha / 2.0, -(-d).sqrt() / 2.0),
            C(-alpha / 2.0, (-d).sqrt() / 2.0),
        ]
    };
    let zs: Vec<C> = a["poles"]
        .as_array()
        .expect("poles")
        .iter()
        .map(|p| pair(&p["z"]))
        .collect();
    assert_eq!(zs.len(), 2, "{a}");
    for r in &roots {
        let nearest = zs
            .iter()
            .map(|z| C(z.0 - r.0, z.1 - r.1).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-9, "{r:?} not among {zs:?}");
    }
    let gm = a["gain_margin_db"].as_f64().expect("a finite gain margin");
    let gm_exact = 20.0 * (k_crit / k).log10();
    assert!((gm - gm_exact).abs() < 1e-6, "{gm} dB vs {gm_exact} dB");
    assert!(a["gain_reduction_margin_db"].is_null(), "{a}");
    // the phase margin's crossover: |K G| = 1 there, and the margin is 180 deg + arg(K G)
    let wc = a["phase_margin_w"].as_f64().expect("a crossover");
    let l = g(C((wc * ts).cos(), (wc * ts).sin()));
    assert!((k * l.abs() - 1.0).abs() < 1e-7, "|L| = {}", k * l.abs());
    let pm = a["phase_margin_deg"].as_f64().expect("a phase margin");
    let pm_exact = 180.0 + l.1.atan2(l.0).to_degrees();
    assert!((pm - pm_exact).abs() < 1e-6, "{pm} vs {pm_exact}");
    // the sensitivity peak, by brute force on a fine linear grid up to Nyquist
    let points = 200_000;
    let ms = (0..=points)
        .map(|i| {
            let theta = std::f64::consts::PI * f64::from(i) / f64::from(points);
            let l = g(C(theta.cos(), theta.sin()));
            1.0 / C(1.0 + k * l.0, k * l.1).abs()
        })
        .fold(0.0, f64::max);
    let reported = a["sensitivity_peak"].as_f64().expect("Ms");
    assert!(
        reported >= ms * (1.0 - 1e-9) && reported < ms * (1.0 + 1e-6),
        "{reported} vs {ms}"
    );
}

/// The gain margins by the closed loop's poles: with every gain of the controller scaled by
/// the reported factor a little inside, the loop is stable; a little outside, unstable. For
/// the PID, scaling kp, ki, kd scales its output (its feed-forward is outside the loop); the
/// realistic PID (estimated velocity) also has a gain reduction margin.
#[test]
fn gain_margins_against_the_poles_of_the_scaled_loop() {
    let cases: [(&str, [f64; 3], &[&str]); 2] = [
        ("paper-pid.toml", [151.77, 25304.0, 0.26275], &[]),
        (
            "realistic.toml",
            [341.55, 85400.0, 0.41457],
            &["--controller", "pid"],
        ),
    ];
    for (file, [kp, ki, kd], extra) in cases {
        let a = analyze(file, extra);
        let mut factors = vec![(
            10f64.powf(a["gain_margin_db"].as_f64().expect("finite") / 20.0),
            true,
        )];
        if let Some(db) = a["gain_reduction_margin_db"].as_f64() {
            factors.push((10f64.powf(db / 20.0), false));
        }
        if file == "realistic.toml" {
            assert_eq!(factors.len(), 2, "{a}");
        }
        for (g, upper) in factors {
            for (scale, stable) in [(0.999, upper), (1.001, !upper)] {
                let f = g * scale;
                let sets = [
                    format!("controller.pid.kp={}", kp * f),
                    format!("controller.pid.ki={}", ki * f),
                    format!("controller.pid.kd={}", kd * f),
                ];
                let mut args = extra.to_vec();
                for s in &sets {
                    args.extend_from_slice(&["--set", s]);
                }
                let scaled = analyze(file, &args);
                assert_eq!(scaled["stable"], stable, "{file} x {f}: {scaled}");
            }
        }
    }
}

/// The JSON has the documented keys; a loop without feedback has infinite margins (null) and
/// Ms = 1; the text says "inf" with a word.
#[test]
fn json_shape_and_infinite_margins() {
    let a = analyze("paper.toml", &[]);
    for key in [
        "poles",
        "gain_margin_db",
        "phase_margin_deg",
        "sensitivity_peak",
        "stable",
        "ts",
        "plant",
    ] {
        assert!(a.get(key).is_some(), "no {key} in {a}");
    }
    assert_eq!(a["controller"], "ismc-nn");
    assert_eq!(a["ts"], 1e-4);
    for p in a["poles"].as_array().expect("poles") {
        assert_eq!(p["z"].as_array().map(Vec::len), Some(2), "{p}");
        assert_eq!(p["s"].as_array().map(Vec::len), Some(2), "{p}");
        assert!(p["wn"].is_f64() && p["zeta"].is_f64(), "{p}");
    }
    assert!(a["gain_margin_db"].as_f64().is_some_and(|g| g > 0.0));
    assert!(a["phase_margin_deg"].as_f64().is_some_and(|p| p > 0.0));
    assert!(a["sensitivity_peak"].as_f64().is_some_and(|m| m >= 1.0));
    assert_eq!(a["plant"]["source"], "plant");
    // the controller's nominal model, not the plant, where they differ
    let m = analyze("mismatch.toml", &[]);
    assert_eq!(m["plant"]["source"], "controller.ismc-nn.model");
    assert_eq!(
        (m["plant"]["a1"].as_f64(), m["plant"]["b0"].as_f64()),
        (Some(A1), Some(B0))
    );
    assert_eq!(s_poles(&m), s_poles(&a));

    let none = "controller.pid={ kp = 0.0, ki = 0.0, kd = 0.0, derivative_setpoint_weight = 1.0 }";
    let a = analyze("paper-pid.toml", &["--set", none]);
    assert_eq!(a["stable"], true);
    assert!(
        a["gain_margin_db"].is_null() && a["phase_margin_deg"].is_null(),
        "{a}"
    );
    assert!((a["sensitivity_peak"].as_f64().expect("Ms") - 1.0).abs() < 1e-12);
    let out = usm(&["analyze", "paper-pid.toml", "--set", none]);
    assert_eq!(out.status.code(), Some(0));
    let t = text(&out.stdout);
    assert!(
        t.contains("gain margin            inf (no gain increase"),
        "{t}"
    );
    assert!(
        t.contains("phase margin           inf (|L| never crosses 1)"),
        "{t}"
    );
}

/// A delay of n samples (sensor or actuator: in this scalar loop both delay the plant's
/// input) adds n closed-loop poles, each a mode with an s-plane equivalent, and costs phase
/// margin: about w_c n Ts in radians at the crossover w_c.
#[test]
fn delays_add_poles_and_cost_phase() {
    let plain = analyze("paper.toml", &[]);
    let delayed = analyze(
        "paper.toml",
        &["--set", "sensor.delay=2", "--set", "actuator.delay=1"],
    );
    let poles = delayed["poles"].as_array().expect("poles");
    assert_eq!(poles.len(), 3 + 3, "{delayed}");
    for p in poles {
        assert!(p["s"].is_array() && pair(&p["z"]).abs() < 1.0, "{p}");
    }
    let sensor_only = analyze("paper.toml", &["--set", "sensor.delay=3"]);
    assert_eq!(s_poles(&sensor_only).len(), 6);
    for (a, b) in s_poles(&sensor_only).iter().zip(&s_poles(&delayed)) {
        assert!(
            C(a.0 - b.0, a.1 - b.1).abs() < 1e-6 * b.abs(),
            "{a:?} vs {b:?}"
        );
    }
    let pm = |a: &serde_json::Value| a["phase_margin_deg"].as_f64().unwrap_or(f64::NAN);
    let wc = plain["phase_margin_w"].as_f64().expect("a crossover");
    let lost = pm(&plain) - pm(&delayed);
    let expected = (wc * 3.0 * 1e-4).to_degrees();
    // the crossover itself moves a little with the delay
    assert!(
        (lost - expected).abs() < 0.25 * expected,
        "{lost} deg vs {expected} deg"
    );
}

/// An unstable loop is a result: exit 0, said in words, its poles outside the unit circle
/// marked, margins null; and it is the loop the simulation runs: at Ts = 1.5 ms the paper's
/// loop diverges, at 1 ms it does not.
#[test]
fn an_unstable_loop_is_reported_and_is_what_the_simulation_does() {
    let set = ["--set", "controller.ismc-nn.ts=1.5e-3"];
    let a = analyze("paper.toml", &set);
    assert_eq!(a["stable"], false);
    assert!(a["gain_margin_db"].is_null() && a["sensitivity_peak"].is_null());
    assert!(
        a["poles"]
            .as_array()
            .expect("poles")
            .iter()
            .any(|p| pair(&p["z"]).abs() > 1.0)
    );
    let out = usm(&["analyze", "paper.toml", set[0], set[1]]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let t = text(&out.stdout);
    assert!(
        t.contains("UNSTABLE, 1 on or outside the unit circle"),
        "{t}"
    );
    assert!(
        t.contains("not defined, the closed loop is unstable"),
        "{t}"
    );

    let run = usm(&["run", "paper.toml", "--no-trace", set[0], set[1]]);
    assert_eq!(run.status.code(), Some(1), "{}", text(&run.stderr));
    assert!(
        text(&run.stderr).contains("diverged"),
        "{}",
        text(&run.stderr)
    );
    let stable = ["--set", "controller.ismc-nn.ts=1e-3"];
    assert_eq!(analyze("paper.toml", &stable)["stable"], true);
    let run = usm(&["run", "paper.toml", "--no-trace", stable[0], stable[1]]);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
}

/// Where the loop has no linearisation, or the scenario cannot run, exit 2 with the key.
#[test]
fn bad_input_exits_2_with_the_key() {
    let out = usm(&[
        "analyze",
        "paper.toml",
        "--set",
        "controller.ismc-nn.w0=[1.0, 0.0, 0.0]",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let e = text(&out.stderr);
    assert!(
        e.contains("`controller.ismc-nn.w0`") && e.contains("no linearisation"),
        "{e}"
    );
    assert!(e.contains("friction_velocity = \"reference\""), "{e}");
    // the same weights fed the reference velocity are a feed-forward: fine
    let a = analyze(
        "paper.toml",
        &[
            "--set",
            "controller.ismc-nn.w0=[1.0, 0.0, 0.0]",
            "--set",
            "controller.ismc-nn.friction_velocity=\"reference\"",
        ],
    );
    assert_eq!(a["stable"], true);
    // ISMC has no network: W(0) does not matter
    let out = usm(&[
        "analyze",
        "paper.toml",
        "--controller",
        "ismc",
        "--set",
        "controller.ismc-nn.w0=[1.0, 0.0, 0.0]",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));

    let out = usm(&["analyze", "paper.toml", "--controller", "pid"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("controller.pid"),
        "{}",
        text(&out.stderr)
    );

    let out = usm(&["analyze", "paper.toml", "--set", "sensor.delay=500"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("`sensor.delay`"),
        "{}",
        text(&out.stderr)
    );
}

/// A stdout whose reader has gone ends analyze quietly with 141, as every command.
#[test]
fn a_closed_stdout_ends_analyze_quietly() {
    for json in [false, true] {
        let mut args = vec!["analyze", "paper.toml"];
        if json {
            args.push("--json");
        }
        let mut child = Command::new(BIN)
            .args(&args)
            .current_dir(configs())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("the binary runs");
        // the reader goes before the program writes anything
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("it ends");
        assert_eq!(
            out.status.code(),
            Some(141),
            "{args:?}: {}",
            text(&out.stderr)
        );
        assert!(out.stderr.is_empty(), "{args:?}: {}", text(&out.stderr));
    }
}

/// configs/realistic.toml's ISMC-NN loop (k1 = 10, k2 = 2000, xi1 = 1000, xi2 = 700, the
/// position differentiated at 800 Hz, Ts = 1e-4 s) against an independent derivation: the
/// 5-state sampled loop `[x_k, x'_k, v_(k-1), x_(k-1), z_(k-1)]` with the plant (26) held by
/// ZOH, `v_k = p v_(k-1) + (1 - p)/Ts (x_k - x_(k-1))`, `p = e^(-2 pi 800 Ts)`, the trapezoidal
/// `z_k`, and eq. (22) with km = 0, its eigenvalues taken by numpy: s = -208.4, -445.8 and
/// -1991.0 -/+ 1861.1i rad/s (zeta 0.731), plus one at z = 0, which has no s-equivalent. These
/// are the figures the config's comments state.
#[test]
fn realistic_ismc_nn_poles_against_an_independent_derivation() {
    let a = analyze("realistic.toml", &[]);
    let mut s = s_poles(&a);
    s.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.total_cmp(&b.1)));
    let expected = [
        C(-208.4, 0.0),
        C(-445.8, 0.0),
        C(-1991.0, -1861.1),
        C(-1991.0, 1861.1),
    ];
    assert_eq!(s.len(), expected.len(), "{a}");
    for (s, e) in s.iter().zip(&expected) {
        assert!(C(s.0 - e.0, s.1 - e.1).abs() < 0.1, "{s:?} vs {e:?}");
    }
    let zeta = a["poles"]
        .as_array()
        .expect("poles")
        .iter()
        .map(|p| p["zeta"].as_f64().expect("zeta"))
        .fold(f64::INFINITY, f64::min);
    assert!((zeta - 0.731).abs() < 1e-3, "{zeta}");
}
