//! Dormand-Prince 5(4) on x'' = -x (x = cos t, v = -sin t, a closed-form solution).
//!
//! The simulator uses it adaptively: each controller sample is one `advance` from t_k to
//! t_k + Ts, with steps chosen by the error estimate. So two properties: the fifth-order
//! solution it keeps converges at order 5 (one step per `advance` with tolerances it always
//! meets: halving the step divides the error at a fixed time by 2^5 = 32), and under error
//! control the steps follow the tolerance as an order-5 method's must (h ~ tol^(1/5), so
//! tightening the tolerance 10^5-fold takes about 10 times the steps) while the error falls
//! with the tolerance.

use usm_plant::{DormandPrince, IntegratorStats};

fn oscillator(_t: f64, y: &[f64; 2]) -> [f64; 2] {
    [y[1], -y[0]]
}

fn error_at(t: f64, y: &[f64; 2]) -> f64 {
    (y[0] - t.cos()).abs().max((y[1] + t.sin()).abs())
}

/// `n` steps of size `t_end / n`, one per `advance`, each accepted whatever its error.
fn fixed_steps(n: u32, t_end: f64) -> f64 {
    let h = t_end / f64::from(n);
    let mut dp = DormandPrince::new(1e300, 1e300, h);
    let mut y = [1.0, 0.0];
    let mut stats = IntegratorStats::default();
    for k in 0..n {
        let t0 = f64::from(k) * h;
        dp.advance(&mut oscillator, t0, t0 + h, &mut y, &mut stats);
    }
    assert_eq!(stats.steps, u64::from(n), "one step per advance");
    error_at(t_end, &y)
}

#[test]
fn the_fixed_step_solution_converges_at_order_five() {
    let t_end = 2.0;
    let errors: Vec<f64> = [8, 16, 32, 64].map(|n| fixed_steps(n, t_end)).to_vec();
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(
            (4.7..5.4).contains(&order),
            "errors {errors:?}: observed order {order}"
        );
    }
}

/// One `advance` over [0, 10] under tolerance `tol` (rtol = atol): (steps, error at 10).
fn adaptive(tol: f64) -> (u64, f64) {
    let mut dp = DormandPrince::new(tol, tol, 1e-9);
    let mut y = [1.0, 0.0];
    let mut stats = IntegratorStats::default();
    dp.advance(&mut oscillator, 0.0, 10.0, &mut y, &mut stats);
    assert_eq!(stats.forced, 0);
    (stats.steps, error_at(10.0, &y))
}

#[test]
fn under_error_control_the_steps_follow_the_tolerance_as_order_five() {
    let (loose_steps, loose_error) = adaptive(1e-5);
    let (tight_steps, tight_error) = adaptive(1e-10);
    let ratio = tight_steps as f64 / loose_steps as f64;
    // (1e5)^(1/5) = 10
    assert!(
        (7.0..14.0).contains(&ratio),
        "steps {loose_steps} -> {tight_steps}: ratio {ratio}"
    );
    // The global error falls with the tolerance, by orders of magnitude, and stays within a
    // small multiple of it over the 10 s (1.6 periods).
    assert!(
        tight_error < loose_error * 1e-3,
        "errors {loose_error:e} -> {tight_error:e}"
    );
    assert!(loose_error < 100.0 * 1e-5 && tight_error < 100.0 * 1e-10);
}
