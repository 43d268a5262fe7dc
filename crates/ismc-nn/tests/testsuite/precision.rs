//! f32 against f64: the same inputs give the same u within a forward error bound.

use ismc_nn::{Controller, IsmcNnConfig, Measurement, Reference, SVector};
use proptest::prelude::*;

/// The unit roundoff of f32, u = 2^-24.
const U32: f64 = 5.960_464_477_539_063e-8;

/// The bound on |u_f32 - u_f64| for one step, with the same (f32-representable) inputs.
///
/// Both precisions see exactly the same numbers (the f32 inputs widen to f64 exactly), and the
/// f64 result is accurate to ~1e-16, so the difference is the f32 rounding error. By the
/// standard forward error analysis of a sum-and-product expression (Higham, "Accuracy and
/// Stability of Numerical Algorithms", §3.1), if every path from an input to the result passes at
/// most n roundings, |fl(y) - y| <= gamma_n * Y_abs with gamma_n = n u / (1 - n u), where Y_abs is
/// the same expression evaluated on the absolute values of every operand. The longest path in
/// eq. (22) as coded: e = x - x_d (1), sigma1 = k1 e + k2 z (2), sigma2d = -xi1 sigma1 (1),
/// theta (1), xi2 theta (1), the four-term bracket (3), times 1/(b0 k1) (1, plus 2 for that
/// constant), the sum of the four parts (3): 15. The network adds exp (libm's expf is faithfully
/// rounded: < 1 ulp), two products for Phi and a three-term dot product (3). n = 24 covers it
/// with room for the f32 rounding of the constants (248.4, 0.1, ...), so the tolerance is
/// gamma_24 * Y_abs ~ 1.4e-6 Y_abs.
fn bound(x: f64, v: f64, r: &Reference<f64>, z: f64, w: &[f64; 3], km: f64) -> (f64, f64) {
    let (k1, k2, xi1, xi2) = (10.0, 2000.0, 800.0, 700.0);
    let (a1, a0, b0) = (202.0, 248.4, 4940.0);
    let e_abs = x.abs() + r.x.abs();
    let ed_abs = v.abs() + r.v.abs();
    let s1_abs = k1 * e_abs + k2 * z.abs();
    let s2_abs = k1 * ed_abs + k2 * e_abs;
    let theta_abs = s2_abs + xi1 * s1_abs;
    let w_abs: f64 = w.iter().map(|w| w.abs()).sum();
    let y_abs = (a1 * v.abs() + a0 * x.abs() + r.a.abs() + w_abs + km) / b0
        + (s1_abs + k2 * ed_abs + xi1 * s2_abs + xi2 * theta_abs) / (b0 * k1);
    let n = 24.0;
    let gamma = n * U32 / (1.0 - n * U32);
    (gamma * y_abs, gamma * theta_abs)
}

/// `cases` cases from a fixed seed, so that every run of the suite tries the same inputs and a
/// failure is reproduced by running the test again; `PROPTEST_RNG_SEED=N` tries other inputs.
fn seeded(cases: u32) -> ProptestConfig {
    let mut config = ProptestConfig::with_cases(cases);
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        config.rng_seed = proptest::test_runner::RngSeed::Fixed(0x5eed_2026);
    }
    config
}

proptest! {
    #![proptest_config(seeded(2000))]

    #[test]
    fn f32_and_f64_agree_within_the_forward_error_bound(
        x in -10.0f32..10.0, v in -100.0f32..100.0,
        xd in -10.0f32..10.0, vd in -100.0f32..100.0, ad in -1e4f32..1e4,
        z in -1e-2f32..1e-2, e_prev in -1.0f32..1.0,
        w in proptest::array::uniform3(-5.0f32..5.0), km in 0.0f32..10.0,
    ) {
        let c32 = IsmcNnConfig::<f32, 3>::paper().build().expect("valid");
        let c64 = IsmcNnConfig::<f64, 3>::paper().build().expect("valid");
        let mut s32 = c32.initial_state();
        let mut s64 = c64.initial_state();
        s32.started = true;
        s64.started = true;
        s32.z = z;
        s64.z = z as f64;
        s32.e_prev = e_prev;
        s64.e_prev = e_prev as f64;
        s32.w = SVector::from(w);
        s64.w = SVector::from(w.map(f64::from));
        s32.km = km;
        s64.km = km as f64;
        let r32 = Reference { x: xd, v: vd, a: ad };
        let r64 = Reference { x: xd as f64, v: vd as f64, a: ad as f64 };
        let o32 = c32.step(&mut s32, &r32, &Measurement::full(x, v));
        let o64 = c64.step(&mut s64, &r64, &Measurement::full(x as f64, v as f64));

        // The integral enters the law after the trapezoid update; bound with the updated z.
        let z_abs = s64.z.abs() + 1e-4 * (e_prev.abs() as f64 + (x.abs() + xd.abs()) as f64);
        let (tol_u, tol_theta) = bound(
            x as f64, v as f64, &r64, z_abs, &w.map(f64::from), km as f64,
        );
        // sign(theta) jumps at 0: where f32 cannot resolve the sign of theta, the robust terms
        // may differ by 2 km / b0, which is not a rounding error.
        prop_assume!(o64.sliding.theta.abs() > tol_theta);
        let diff = (o32.u as f64 - o64.u).abs();
        prop_assert!(diff <= tol_u, "u32 = {}, u64 = {}, diff = {diff:e}, bound = {tol_u:e}", o32.u, o64.u);
    }
}
