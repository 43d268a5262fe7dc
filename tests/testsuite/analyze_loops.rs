//! `usm-cli analyze` beyond the nominal loop: the law on the scenario's own plant when the
//! controller's model differs, the robust term's gain inside its boundary layer at `km_max`,
//! and margins at zero frequency, each against closed forms or the closed loop's own poles.

use crate::support::{configs, json_stdout, text};

fn analyze(file: &str, args: &[&str]) -> serde_json::Value {
    let mut all = vec!["analyze", file, "--json"];
    all.extend_from_slice(args);
    let out = crate::support::usm(&all, &configs());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    json_stdout(&out)
}

fn poles(figures: &serde_json::Value) -> Vec<(f64, f64)> {
    let mut z: Vec<(f64, f64)> = figures["poles"]
        .as_array()
        .expect("poles")
        .iter()
        .map(|p| {
            (
                p["z"][0].as_f64().expect("re"),
                p["z"][1].as_f64().expect("im"),
            )
        })
        .collect();
    z.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    z
}

/// The closed-loop poles of `u = -k x` on `x'' = -a1 x' - a0 x + b0 u` held over `ts`: the
/// roots of `z^2 + alpha z + beta` with the ZOH numerator `n1 z + n2` (derived by hand from
/// the two modes `e^(p_i ts)`).
fn p_loop_poles(a1: f64, a0: f64, b0: f64, k: f64, ts: f64) -> Vec<(f64, f64)> {
    let disc = (a1 * a1 - 4.0 * a0).sqrt();
    let (p1, p2) = ((-a1 + disc) / 2.0, (-a1 - disc) / 2.0);
    let (e1, e2) = ((p1 * ts).exp(), (p2 * ts).exp());
    let (c1, c2) = ((e1 - 1.0) / p1, (e2 - 1.0) / p2);
    let n1 = b0 * (c1 - c2) / (p1 - p2);
    let n2 = b0 * (c2 * e1 - c1 * e2) / (p1 - p2);
    let (alpha, beta) = (k * n1 - e1 - e2, e1 * e2 + k * n2);
    let d = alpha * alpha - 4.0 * beta;
    let mut roots = if d >= 0.0 {
        vec![
            ((-alpha - d.sqrt()) / 2.0, 0.0),
            ((-alpha + d.sqrt()) / 2.0, 0.0),
        ]
    } else {
        vec![
            (-alpha / 2.0, -(-d).sqrt() / 2.0),
            (-alpha / 2.0, (-d).sqrt() / 2.0),
        ]
    };
    roots.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    roots
}

fn close(a: &[(f64, f64)], b: &[(f64, f64)], tol: f64) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x.0 - y.0).hypot(x.1 - y.1) < tol)
}

/// A P controller with a feed-forward model that is not the plant: the nominal loop is closed
/// around the model, `actual_plant` around the plant, each as its closed form says; with the
/// model equal to the plant there is no `actual_plant`.
#[test]
fn the_law_on_the_scenarios_plant_against_the_closed_form() {
    let ts = 1e-3;
    let k = 1.0;
    let pid = format!(
        "controller.pid={{ ts = {ts}, kp = {k}, ki = 0.0, kd = 0.0, \
         derivative_setpoint_weight = 1.0, velocity = \"measured\", \
         feedforward = {{ a1 = 150.0, a0 = 300.0, b0 = 4000.0 }} }}"
    );
    let a = analyze("paper-pid.toml", &["--set", &pid]);
    assert_eq!(a["plant"]["b0"], 4000.0);
    assert!(
        close(&poles(&a), &p_loop_poles(150.0, 300.0, 4000.0, k, ts), 1e-9),
        "{a}"
    );
    let actual = &a["actual_plant"];
    assert_eq!(actual["b0"], 4940.0, "{a}");
    assert!(
        close(
            &poles(actual),
            &p_loop_poles(202.0, 248.4, 4940.0, k, ts),
            1e-9
        ),
        "{actual}"
    );
    for key in [
        "stable",
        "gain_margin_db",
        "phase_margin_deg",
        "sensitivity_peak",
    ] {
        assert!(actual.get(key).is_some(), "{key} in {actual}");
    }
    // the model is the plant: nothing more
    let same = pid.replace(
        "a1 = 150.0, a0 = 300.0, b0 = 4000.0",
        "a1 = 202.0, a0 = 248.4, b0 = 4940.0",
    );
    assert!(
        analyze("paper-pid.toml", &["--set", &same])
            .get("actual_plant")
            .is_none()
    );
}

/// With the plant's gain reversed and the model kept at eq. (26), the nominal loop is stable
/// and the loop on the plant is not, as the run diverges; the text says which is which.
#[test]
fn a_plant_the_model_misses_is_analysed_unstable_as_it_runs() {
    let set = [
        "--set",
        "controller.ismc-nn.model={ a1 = 202.0, a0 = 248.4, b0 = 4940.0 }",
        "--set",
        "plant.b0=-4940",
    ];
    let a = analyze("paper.toml", &set);
    assert_eq!(a["stable"], true, "{a}");
    assert_eq!(a["actual_plant"]["stable"], false, "{a}");
    assert!(a["actual_plant"]["gain_margin_db"].is_null());
    let out = crate::support::usm(&[&["analyze", "paper.toml"][..], &set].concat(), &configs());
    let t = text(&out.stdout);
    assert!(
        t.contains("on the scenario's plant (the controller's model differs from it)"),
        "{t}"
    );
    assert!(t.contains("UNSTABLE"), "{t}");
    let run = crate::support::usm(
        &[
            &["run", "paper.toml", "--no-trace", "--set", "duration=0.1"][..],
            &set,
        ]
        .concat(),
        &configs(),
    );
    assert_eq!(run.status.code(), Some(1), "{}", text(&run.stderr));
    assert!(
        text(&run.stderr).contains("diverged"),
        "{}",
        text(&run.stderr)
    );
}

/// Inside the boundary layer the robust term is `(km/phi) theta`: the loop at `km_max` is the
/// loop at km = 0 with `xi2` raised by `k1 km_max / phi` (eq. (22): theta enters u as
/// `-(xi2 theta)/(b0 k1)` and `-(km/phi) theta / b0`). A km_max large enough destabilises it.
#[test]
fn the_loop_at_km_max_is_the_loop_with_xi2_raised_by_k1_km_max_over_phi() {
    let a = analyze("realistic.toml", &[]);
    let at = &a["at_km_max"];
    assert_eq!(at["km"], 70.0, "{a}");
    assert_eq!(at["boundary_layer"], 5.0, "{a}");
    let (k1, xi2, km_max, phi) = (10.0, 700.0, 70.0, 5.0);
    let raised = format!("controller.ismc-nn.xi2={}", xi2 + k1 * km_max / phi);
    let b = analyze(
        "realistic.toml",
        &[
            "--set",
            &raised,
            "--set",
            "controller.ismc-nn.boundary_layer=5.0",
            "--set",
            "controller.ismc-nn.km_max=0.001",
        ],
    );
    assert!(close(&poles(at), &poles(&b), 1e-9), "{at}\n{b}");
    let (pm_km0, pm_max) = (
        a["phase_margin_deg"].as_f64().expect("pm"),
        at["phase_margin_deg"].as_f64().expect("pm at km_max"),
    );
    assert!(pm_max < pm_km0, "{pm_max} vs {pm_km0}");
    // km_max = 10000: the loop at km_max is unstable
    let big = analyze(
        "realistic.toml",
        &["--set", "controller.ismc-nn.km_max=10000"],
    );
    assert_eq!(big["stable"], true);
    assert_eq!(big["at_km_max"]["stable"], false, "{big}");
    // no boundary layer: the robust term is a relay, outside the linear loop
    let relay = analyze("paper.toml", &[]);
    assert!(relay.get("at_km_max").is_none());
}

/// A PD on a plant with `a0 < 0`: the loop crosses the negative real axis at zero frequency,
/// where `L(1) = -kp b0 / |a0|` (the ZOH keeps the plant's DC gain `b0 / a0`), so the gain may
/// shrink to `|a0| / (kp b0)` times before the pole at z = 1 leaves the unit circle. Where the
/// analysis finds no reduction margin (a0 > 0), the loop with the gains scaled down stays
/// stable: a margin absent is checked, not only margins found.
#[test]
fn a_crossing_at_zero_frequency_is_a_gain_reduction_margin() {
    let (kp, kd) = (151.77, 0.26275);
    let pd = |a0: f64, g: f64| {
        vec![
            format!(
                "controller.pid={{ ts = 1e-4, kp = {}, ki = 0.0, kd = {}, \
                 derivative_setpoint_weight = 1.0, velocity = \"measured\" }}",
                kp * g,
                kd * g
            ),
            format!("plant.a0={a0}"),
        ]
    };
    let args = |set: &[String]| -> Vec<String> {
        set.iter()
            .flat_map(|s| ["--set".to_owned(), s.clone()])
            .collect()
    };
    let run = |a0: f64, g: f64| {
        let a = args(&pd(a0, g));
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        analyze("paper-pid.toml", &a)
    };
    let a = run(-2000.0, 1.0);
    assert_eq!(a["stable"], true, "{a}");
    let expected = 20.0 * (2000.0 / (kp * 4940.0)).log10();
    let found = a["gain_reduction_margin_db"]
        .as_f64()
        .expect("a reduction margin");
    assert!(
        (found - expected).abs() < 1e-6,
        "{found} dB vs {expected} dB"
    );
    assert_eq!(a["gain_reduction_margin_w"], 0.0);
    // the scaled loops either side of it
    let g = 10f64.powf(expected / 20.0);
    assert_eq!(run(-2000.0, g * 1.01)["stable"], true);
    assert_eq!(run(-2000.0, g * 0.99)["stable"], false);
    // a0 > 0: no reduction margin, and every scaled-down loop is stable
    let b = run(248.4, 1.0);
    assert!(b["gain_reduction_margin_db"].is_null(), "{b}");
    for g in [0.5, 0.1, 1e-2, 1e-3, 1e-4] {
        assert_eq!(run(248.4, g)["stable"], true, "gains x {g}");
    }
}
