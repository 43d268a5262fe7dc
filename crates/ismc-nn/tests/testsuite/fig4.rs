//! Fig. 4 of the paper: the jump-basis network with the paper's weights against the friction
//! model of eq. (2) on v = sin(2 pi t).

use ismc_nn::{JumpBasis, SVector, sign};

/// Eq. (2) with the paper's parameters (IV): alpha0 = 1, alpha1 = 1.1, alpha2 = 0.5,
/// beta1 = 20, beta2 = 1.5, in the paper's sign convention `F = Fmag(v) sign(v)`.
fn friction_eq2(v: f64) -> f64 {
    let a = v.abs();
    (1.0 + 1.1 * (-20.0 * a).exp() + 0.5 * (1.0 - (-1.5 * a).exp())) * sign(v)
}

/// The error `W.Phi(v) sign(v) - F(v)` over one period of v = sin(2 pi t), sampled at
/// t_k = k * 1e-4 s, k = 0..=10000.
///
/// The expected numbers were computed independently, with Python's `math` module in double
/// precision over the same 10001 samples:
/// max |err| = 0.5456731546807458 (at |v| = 0.10536, near t = 0.9832 s),
/// rms = 0.25940986776955627. A dense scan of |v| in (0, 1] puts the maximum of
/// |NN - Fmag| at |v| = 0.10518 with 0.54567396, so the sampled maximum is within 1e-6 of the
/// true one. The fit is coarse at low speed: eq. (2)'s exp(-20 |v|) falls much faster than the
/// basis' exp(-|v|), which the three nodes at v_s = 1 cannot follow.
#[test]
fn fig4_paper_weights_against_eq2() {
    let basis = JumpBasis::new(1.0).expect("v_s = 1 is valid");
    let w = SVector::from([2.0, -2.68, 2.05]);
    let (mut max, mut sum_sq, mut n) = (0.0_f64, 0.0_f64, 0usize);
    for k in 0..=10_000 {
        let t = k as f64 * 1e-4;
        let v = (2.0 * core::f64::consts::PI * t).sin();
        let err = basis.output(&w, v) * sign(v) - friction_eq2(v);
        max = max.max(err.abs());
        sum_sq += err * err;
        n += 1;
    }
    let rms = (sum_sq / n as f64).sqrt();
    assert!((max - 0.5456731546807458).abs() < 1e-12, "max = {max}");
    assert!((rms - 0.25940986776955627).abs() < 1e-12, "rms = {rms}");
}

/// Where the network is exact: at rest from either side it gives the jump W1 = 2 against
/// eq. (2)'s alpha0 + alpha1 = 2.1, and at high speed both approach constants:
/// W1 + W2 + W3 = 1.37 against alpha0 + alpha2 = 1.5.
#[test]
fn fig4_limits_by_hand() {
    let basis = JumpBasis::new(1.0).expect("v_s = 1 is valid");
    let w = SVector::from([2.0, -2.68, 2.05]);
    let tiny = 1e-12_f64;
    assert!((basis.output(&w, tiny) - 2.0).abs() < 1e-9);
    assert!((friction_eq2(tiny) - 2.1).abs() < 1e-9);
    assert!((basis.output(&w, 40.0) - 1.37).abs() < 1e-12);
    assert!((friction_eq2(40.0) - 1.5).abs() < 1e-12);
    // The compensation changes sign with v and is 0 at v = 0.
    assert_eq!(basis.output(&w, 0.3) * sign(-0.3), -basis.output(&w, 0.3));
    assert_eq!(basis.output(&w, 0.0) * sign(0.0), 0.0);
}
