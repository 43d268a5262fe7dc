//! Dormand-Prince's order of convergence: with tolerances so loose that every trial step is
//! accepted, `advance` over `[t, t + h]` is one fixed step of the RK5(4)7M tableau, whose
//! fifth-order solution is kept (local extrapolation); its global error must then fall as `h^5`.

use usm_plant::{DormandPrince, IntegratorStats};

/// The harmonic oscillator `x'' = -x` from `x = 1`, `x' = 0` integrated to `t = 1` in `n` fixed
/// steps: the largest error of `x` and `x'` against `cos t`, `-sin t`.
fn error_with_steps(n: u32) -> f64 {
    // Loose enough that no error estimate exceeds 1: no step is rejected or split.
    let mut dp = DormandPrince::new(1e300, 1e300, 1e-300);
    let mut stats = IntegratorStats::default();
    let mut f = |_t: f64, y: &[f64; 2]| [y[1], -y[0]];
    let mut y = [1.0, 0.0];
    let h = 1.0 / f64::from(n);
    let mut worst = 0.0_f64;
    for k in 0..n {
        let (t0, t1) = (f64::from(k) * h, f64::from(k + 1) * h);
        dp.advance(&mut f, t0, t1, &mut y, &mut stats);
        worst = worst
            .max((y[0] - t1.cos()).abs())
            .max((y[1] + t1.sin()).abs());
    }
    assert_eq!(stats.steps, u64::from(n), "one step per interval");
    assert_eq!(stats.rejected, 0);
    worst
}

#[test]
fn dormand_prince_is_fifth_order() {
    let errors: Vec<f64> = [5, 10, 20, 40]
        .iter()
        .map(|&n| error_with_steps(n))
        .collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        println!("errors {:e} -> {:e}: observed order {order:.3}", w[0], w[1]);
        assert!((4.7..=5.3).contains(&order), "observed order {order}");
    }
    // Far above rounding (1e-16) at the finest step, so the ratios measure the method.
    assert!(errors[3] > 1e-13, "{errors:?}");
}
