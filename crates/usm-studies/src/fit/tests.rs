//! The fit against independent solutions.

use std::f64::consts::TAU;

use nalgebra::{DMatrix, DVector};
use usm_plant::friction::sign;

use super::args::{FitArgs, VelocityRange, VsChoice, parse_nodes};
use super::lsq::{PAPER_WEIGHTS, errors, fit_ranked, fit_weights, search_vs};
use super::quadrature::{Domain, POINTS, Quadrature, gauss_legendre};
use super::run::run;

/// Eq. (2) with the paper's parameters and sign, written out here.
fn stribeck(v: f64) -> f64 {
    let s = v.abs();
    (1.0 + 1.1 * (-20.0 * s).exp() + 0.5 * (1.0 - (-1.5 * s).exp())) * sign(v)
}

/// The network of eq. (3)-(4) written out here: sum_i w_i (1 - exp(-|v|/vs))^(i-1) sign(v).
fn net(w: &[f64], vs: f64, v: f64) -> f64 {
    let q = 1.0 - (-v.abs() / vs).exp();
    w.iter().rev().fold(0.0, |acc, wi| acc * q + wi) * sign(v)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Adaptive Simpson to an absolute tolerance, independent of the fit's Gauss-Legendre rule.
fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    /// Simpson's estimate `whole` on [a, b] (with f at a, the middle and b), refined.
    fn step(
        f: &dyn Fn(f64) -> f64,
        (a, fa): (f64, f64),
        fm: f64,
        (b, fb): (f64, f64),
        whole: f64,
        tol: f64,
        depth: u32,
    ) -> f64 {
        let m = 0.5 * (a + b);
        let (flm, frm) = (f(0.5 * (a + m)), f(0.5 * (m + b)));
        let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
        let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
        let delta = left + right - whole;
        if depth == 0 || delta.abs() <= 15.0 * tol {
            return left + right + delta / 15.0;
        }
        step(f, (a, fa), flm, (m, fm), left, tol / 2.0, depth - 1)
            + step(f, (m, fm), frm, (b, fb), right, tol / 2.0, depth - 1)
    }
    let (fa, fm, fb) = (f(a), f(0.5 * (a + b)), f(b));
    let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    step(f, (a, fa), fm, (b, fb), whole, tol, 50)
}

#[test]
fn gauss_legendre_integrates_polynomials_of_degree_15_exactly() {
    let (x, w) = gauss_legendre(POINTS);
    assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-14);
    for degree in 0..=15 {
        let exact = if degree % 2 == 1 {
            0.0
        } else {
            2.0 / (degree as f64 + 1.0)
        };
        let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(degree)).sum();
        assert!(
            (got - exact).abs() < 1e-14,
            "degree {degree}: {got} vs {exact}"
        );
    }
}

#[test]
fn weights_sum_to_one_and_the_curve_covers_the_domain() {
    let q = Quadrature::new(&Domain::Sine, 1).expect("rule");
    assert!((q.w.iter().sum::<f64>() - 1.0).abs() < 1e-13);
    assert_eq!(q.curve_s.first(), Some(&0.0));
    assert_eq!(q.curve_s.last(), Some(&1.0));
    assert!(q.curve_s.windows(2).all(|p| p[1] > p[0]));
    let q = Quadrature::new(
        &Domain::Range {
            vmin: -2.0,
            vmax: 3.0,
        },
        1,
    )
    .expect("rule");
    assert!((q.w.iter().sum::<f64>() - 1.0).abs() < 1e-13);
    // the mean of v over [-2, 3] is 0.5, of v^2 is (8 + 27) / 15
    let mean: f64 = q.v.iter().zip(&q.w).map(|(v, w)| v * w).sum();
    let square: f64 = q.v.iter().zip(&q.w).map(|(v, w)| v * v * w).sum();
    assert!((mean - 0.5).abs() < 1e-13 && (square - 35.0 / 15.0).abs() < 1e-13);
}

/// A friction the network represents exactly is recovered to 1e-9, over the signal and a
/// range, whatever the node count and velocity scale.
#[test]
fn recovers_the_weights_a_friction_was_built_from() {
    for (w, vs) in [
        (vec![2.0, -2.68, 2.05], 1.0),
        (vec![1.5, -0.7, 2.2, 0.4], 0.6),
        (vec![-3.0], 2.0),
        (vec![0.5, 1.0, -1.0, 2.0, 0.25, -0.5], 3.0),
    ] {
        let f = |v: f64| net(&w, vs, v);
        for domain in [
            Domain::Sine,
            Domain::Range {
                vmin: -1.5,
                vmax: 4.0,
            },
        ] {
            let q = Quadrature::new(&domain, 1).expect("rule");
            let got = fit_weights(&f, w.len(), vs, &q).expect("fit");
            assert!(max_diff(&got, &w) < 1e-9, "{domain:?}: {got:?} vs {w:?}");
            let e = errors(&f, &got, vs, &q).expect("errors");
            assert!(e.max_error < 1e-9 && e.rms_error < 1e-9, "{e:?}");
        }
    }
}

/// The normal equations of the continuous problem, G W = r with G_ik = mean phi_i phi_k
/// and r_i = mean F sign(v) phi_i over t in [0, 1], integrated by adaptive Simpson (over a
/// quarter period: |sin(2 pi t)| repeats it) and solved by Cholesky: the fit matches to 1e-6.
#[test]
fn matches_an_independent_least_squares_solution_for_eq_2() {
    for nodes in [1, 2, 3, 4] {
        let phi = |i: usize, t: f64| (1.0 - (-(TAU * t).sin()).exp()).powi(i as i32);
        let mut g = DMatrix::<f64>::zeros(nodes, nodes);
        let mut r = DVector::<f64>::zeros(nodes);
        for i in 0..nodes {
            for k in 0..nodes {
                g[(i, k)] = simpson(&|t| phi(i, t) * phi(k, t), 0.0, 0.25, 1e-14);
            }
            r[i] = simpson(&|t| stribeck((TAU * t).sin()) * phi(i, t), 0.0, 0.25, 1e-14);
        }
        let w = g.cholesky().expect("positive definite").solve(&r);
        let q = Quadrature::new(&Domain::Sine, 1).expect("rule");
        let got = fit_weights(&stribeck, nodes, 1.0, &q).expect("fit");
        assert!(
            max_diff(&got, w.as_slice()) < 1e-6,
            "{nodes} nodes: {got:?} vs {w}"
        );
    }
}

/// Doubling the rows moves no weight even in the ninth decimal, where 1001 plain samples of
/// the signal are off in the third: the rule solves the continuous problem.
#[test]
fn doubling_the_sampling_moves_no_weight() {
    for nodes in [3, 5] {
        let once = Quadrature::new(&Domain::Sine, 1).expect("rule");
        let twice = Quadrature::new(&Domain::Sine, 2).expect("rule");
        assert_eq!(twice.v.len(), 2 * once.v.len());
        let a = fit_weights(&stribeck, nodes, 1.0, &once).expect("fit");
        let b = fit_weights(&stribeck, nodes, 1.0, &twice).expect("fit");
        assert!(max_diff(&a, &b) < 1e-9, "{a:?} vs {b:?}");
        let t: Vec<f64> = (0..1001).map(|k| k as f64 / 1000.0).collect();
        let plain = Quadrature {
            v: t.iter().map(|t| (TAU * t).sin()).collect(),
            w: vec![1.0 / 1001.0; 1001],
            curve_s: t.clone(),
            curve_v: t.iter().map(|t| (TAU * t).sin()).collect(),
            timed: true,
            map: None,
        };
        let c = fit_weights(&stribeck, nodes, 1.0, &plain).expect("fit");
        assert!(max_diff(&a, &c) > 1e-3, "{a:?} vs {c:?}");
    }
}

/// The paper's W against a brute-force evaluation on 2 000 001 uniform times (the maximum
/// over them, the RMS by the trapezoidal rule), and the error at v = 1 (t = 0.25) by hand.
#[test]
fn the_paper_weights_errors_against_brute_force() {
    let q = Quadrature::new(&Domain::Sine, 1).expect("rule");
    let e = errors(&stribeck, &PAPER_WEIGHTS, 1.0, &q).expect("errors");
    let n = 2_000_000;
    let (mut max, mut sum) = (0.0_f64, 0.0);
    for k in 0..=n {
        let v = (TAU * k as f64 / n as f64).sin();
        let r = stribeck(v) - net(&PAPER_WEIGHTS, 1.0, v);
        max = max.max(r.abs());
        let w = if k == 0 || k == n { 0.5 } else { 1.0 };
        sum += w * r * r / n as f64;
    }
    assert!((e.max_error - max).abs() < 1e-6, "{} vs {max}", e.max_error);
    assert!(
        (e.rms_error - sum.sqrt()).abs() < 1e-6,
        "{} vs {}",
        e.rms_error,
        sum.sqrt()
    );
    // at v = 1: F = 1 + 1.1 e^-20 + 0.5 (1 - e^-1.5); F_NN = 2 - 2.68 p + 2.05 p^2, p = 1 - e^-1
    let p = 1.0 - (-1.0f64).exp();
    let at_one = 1.0 + 1.1 * (-20.0f64).exp() + 0.5 * (1.0 - (-1.5f64).exp())
        - (2.0 - 2.68 * p + 2.05 * p * p);
    assert!((at_one - 0.2634).abs() < 1e-4, "{at_one}");
    assert!(e.max_error >= at_one);
}

/// On a friction built with v_s = 0.3 the search finds it; on eq. (2) it does at least as
/// well as v_s = 1.
#[test]
fn vs_auto_finds_the_scale_a_friction_was_built_from() {
    let w = [1.0, -1.5, 2.0];
    let f = |v: f64| net(&w, 0.3, v);
    let q = Quadrature::new(&Domain::Sine, 1).expect("rule");
    let s = search_vs(&f, 3, &q).expect("search");
    assert!((s.vs - 0.3).abs() < 1e-5, "{s:?}");
    assert!(!s.at_edge && s.from == 1e-3 && s.to == 100.0);
    let fit = fit_weights(&f, 3, s.vs, &q).expect("fit");
    assert!(max_diff(&fit, &w) < 1e-3, "{fit:?}");
    for nodes in [2, 3, 4] {
        let s = search_vs(&stribeck, nodes, &q).expect("search");
        let rms = |vs| {
            let w = fit_weights(&stribeck, nodes, vs, &q).expect("fit");
            errors(&stribeck, &w, vs, &q).expect("errors").rms_error
        };
        assert!(
            rms(s.vs) <= rms(1.0),
            "{nodes}: {} at {} vs {}",
            rms(s.vs),
            s.vs,
            rms(1.0)
        );
    }
}

/// Over a run's samples the weights are the trapezoidal mean: samples of v = sin(2 pi t)
/// at 1e-5 s recover a friction the network represents to 1e-9.
#[test]
fn samples_are_weighted_by_the_time_they_stand_for() {
    let t: Vec<f64> = (0..=1000).map(|k| k as f64 / 1000.0).collect();
    let v: Vec<f64> = t.iter().map(|t| 0.7 * (TAU * t).sin()).collect();
    let q = Quadrature::new(&Domain::Samples { t, v }, 1).expect("rule");
    assert!((q.w.iter().sum::<f64>() - 1.0).abs() < 1e-13);
    assert!((q.w[0] - 0.0005).abs() < 1e-15 && (q.w[1] - 0.001).abs() < 1e-15);
    let w = [0.5, 1.0, -0.5];
    let got = fit_weights(&|v| net(&w, 1.0, v), 3, 1.0, &q).expect("fit");
    assert!(max_diff(&got, &w) < 1e-9);
    let bad = Domain::Samples {
        t: vec![0.0, 1.0, 0.5],
        v: vec![0.0; 3],
    };
    assert_eq!(Quadrature::new(&bad, 1).expect_err("refused").code, 2);
}

/// The curves for a plot: each point's friction is eq. (2) at its velocity, each network's
/// value its weights through eq. (3)-(4), and the velocity that of the signal at its time.
#[test]
fn the_report_holds_the_curves_point_by_point() {
    let o = run(&FitArgs::default()).expect("fit");
    let r = &o.report;
    let times = r.times.as_ref().expect("a signal has times");
    let n = r.velocities.len();
    assert!(n > 1000);
    assert!(times.len() == n && r.friction.len() == n && r.network.len() == n);
    let paper = r.paper_network.as_ref().expect("the paper's network");
    assert!(r.learned_network.is_none());
    for k in 0..n {
        let v = r.velocities[k];
        assert!((v - (TAU * times[k]).sin()).abs() < 1e-15);
        assert!((r.friction[k] - stribeck(v)).abs() < 1e-14);
        assert!((r.network[k] - net(&o.fit.weights, 1.0, v)).abs() < 1e-12);
        assert!((paper[k] - net(&PAPER_WEIGHTS, 1.0, v)).abs() < 1e-12);
    }
    let args = FitArgs {
        range: Some(VelocityRange {
            vmin: -1.0,
            vmax: 2.0,
        }),
        ..FitArgs::default()
    };
    let o = run(&args).expect("fit");
    assert!(o.report.times.is_none());
    assert_eq!(o.report.velocities.first(), Some(&-1.0));
    assert_eq!(o.report.velocities.last(), Some(&2.0));
}

#[test]
fn bad_settings_are_refused() {
    let q = Quadrature::new(&Domain::Sine, 1).expect("rule");
    assert_eq!(
        fit_weights(&stribeck, 0, 1.0, &q)
            .expect_err("0 nodes")
            .code,
        2
    );
    assert_eq!(
        fit_weights(&stribeck, 9, 1.0, &q)
            .expect_err("9 nodes")
            .code,
        2
    );
    assert_eq!(
        fit_weights(&stribeck, 3, -1.0, &q)
            .expect_err("vs < 0")
            .code,
        2
    );
    assert!("-1".parse::<VsChoice>().is_err() && "0".parse::<VsChoice>().is_err());
    assert_eq!("auto".parse::<VsChoice>(), Ok(VsChoice::Auto));
    assert!("2,1".parse::<VelocityRange>().is_err() && "1".parse::<VelocityRange>().is_err());
    assert!(parse_nodes("0").is_err() && parse_nodes("9").is_err());
    let r = Domain::Range {
        vmin: 1.0,
        vmax: 1.0,
    };
    assert_eq!(Quadrature::new(&r, 1).expect_err("empty").code, 2);
}

/// A `v_s` far below the speeds fitted makes every node 1 (far above: every node but the first
/// 0): the columns are dependent, the rank is 1, and the fit is the one-node fit, never worse.
/// With identical columns the least-norm weights are equal and sum to the one-node weight, which
/// is `<F sign> / <1>` over the rule, computed here from the rule's rows directly.
#[test]
fn dependent_columns_give_the_rank_and_the_one_node_fit() {
    let q = Quadrature::new(
        &Domain::Range {
            vmin: -1.0,
            vmax: 1.0,
        },
        1,
    )
    .expect("rule");
    let (mut num, mut den) = (0.0, 0.0);
    for (&v, &w) in q.v.iter().zip(&q.w) {
        num += w * stribeck(v) * sign(v);
        den += w * sign(v) * sign(v);
    }
    let one_node = num / den;
    for vs in [1e-20, 1e-15] {
        for nodes in [1, 2, 3, 5, 8] {
            let fit = fit_ranked(&stribeck, nodes, vs, &q).expect("fit");
            assert_eq!(fit.rank, 1, "v_s {vs}, {nodes} nodes");
            let each = one_node / nodes as f64;
            assert!(
                max_diff(&fit.weights, &vec![each; nodes]) < 1e-9,
                "v_s {vs}, {nodes} nodes: {:?}, expected {each} each",
                fit.weights
            );
        }
    }
    // far above: only the first node is nonzero
    let fit = fit_ranked(&stribeck, 3, 1e20, &q).expect("fit");
    assert_eq!(fit.rank, 1);
    assert!(
        max_diff(&fit.weights, &[one_node, 0.0, 0.0]) < 1e-9,
        "{:?}",
        fit.weights
    );
    // more nodes are never worse, at any v_s
    for vs in [1e-20, 1e-12, 1e-6, 1e-3, 0.1, 1.0, 10.0, 1e6, 1e20] {
        let rms = |nodes: usize| {
            let w = fit_weights(&stribeck, nodes, vs, &q).expect("fit");
            errors(&stribeck, &w, vs, &q).expect("errors").rms_error
        };
        let one = rms(1);
        for nodes in 2..=8 {
            assert!(
                rms(nodes) <= one * (1.0 + 1e-9),
                "v_s {vs}: {nodes} nodes worse than one"
            );
        }
    }
    // a basis within the speeds fitted has full rank
    assert_eq!(fit_ranked(&stribeck, 3, 1.0, &q).expect("fit").rank, 3);
}
