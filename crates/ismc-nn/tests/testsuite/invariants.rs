//! Invariants over long runs with arbitrary valid settings and inputs: the projection keeps
//! `km` in `[0, km_max]`, leakage keeps `W` inside the bound it implies, `reset()` gives back
//! the initial behaviour to the bit, and anti-windup never moves the integral or the adaptation
//! further into the limit, whichever the sign of `b0`.

use ismc_nn::{
    Controller, Flags, IsmcNnConfig, Measurement, NominalModel, PidConfig, Reference, SVector,
    SurfaceGains,
};
use proptest::prelude::*;

/// A finite input: mostly of the size a stage sees, sometimes huge.
fn input() -> impl Strategy<Value = f64> {
    prop_oneof![8 => -10.0..10.0f64, 1 => -1e6..1e6f64, 1 => Just(0.0)]
}

/// An input that is sometimes not a number, or missing (the velocity).
fn faulty() -> impl Strategy<Value = (f64, Option<f64>)> {
    prop_oneof![
        8 => (input(), input().prop_map(Some)),
        1 => (input(), Just(None)),
        1 => (Just(f64::NAN), input().prop_map(Some)),
        1 => (input(), Just(Some(f64::INFINITY))),
    ]
}

type Sample = (f64, f64, f64, f64, Option<f64>);

fn samples(len: std::ops::Range<usize>) -> impl Strategy<Value = Vec<Sample>> {
    proptest::collection::vec(
        (input(), input(), input(), faulty()).prop_map(|(xd, vd, ad, (x, v))| (xd, vd, ad, x, v)),
        len,
    )
}

fn reference((xd, vd, ad, _, _): Sample) -> Reference<f64> {
    Reference {
        x: xd,
        v: vd,
        a: ad,
    }
}

fn measurement((_, _, _, x, v): Sample) -> Measurement<f64> {
    Measurement { x, v }
}

prop_compose! {
    /// Valid ISMC-NN settings, either sign of `b0`, output limits always set.
    fn config()(
        k1 in 0.1..100.0f64, k2 in 1.0..1e4f64, xi1 in 1.0..1e3f64, xi2 in 1.0..1e3f64,
        a1 in 0.0..1e3f64, a0 in 0.0..1e3f64,
        b0 in prop_oneof![100.0..1e4f64, -1e4..-100.0f64],
        l in proptest::array::uniform3(0.0..1e3f64),
        gamma in 1e-3..10.0f64,
        km_max in 1e-2..10.0f64,
        lo in -5.0..0.0f64, width in 0.1..10.0f64,
        boundary_layer in proptest::option::of(1e-3..10.0f64),
    ) -> IsmcNnConfig<f64, 3> {
        let gains = SurfaceGains { k1, k2, xi1, xi2 };
        let mut c = IsmcNnConfig::new(gains, NominalModel { a1, a0, b0 }, SVector::from(l), gamma);
        c.km_max = Some(km_max);
        c.u_min = Some(lo);
        c.u_max = Some(lo + width);
        c.boundary_layer = boundary_layer;
        c
    }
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
    #![proptest_config(seeded(256))]

    /// Eq. (21) with the projection: km_(k+1) = proj_[0, km_max](...), whatever theta, over
    /// runs long enough for km to reach the bound.
    #[test]
    fn km_stays_inside_its_projection(config in config(), run in samples(50..300)) {
        let km_max = config.km_max.expect("set");
        let ctl = config.build().expect("valid");
        let mut state = ctl.initial_state();
        for s in run {
            let out = ctl.step(&mut state, &reference(s), &measurement(s));
            prop_assert!((0.0..=km_max).contains(&state.km), "km = {} outside [0, {km_max}]", state.km);
            prop_assert!((0.0..=km_max).contains(&out.km));
        }
    }

    /// With leakage lambda_i > 0, eq. (25) in Euler form is
    /// W_(k+1) = (1 - Ts lambda) W_k + Ts l phi sign(v) theta, and 0 <= phi <= 1, so
    /// |W_(k+1)| <= (1 - Ts lambda) |W_k| + Ts l |theta|: by induction |W_k| stays at most
    /// B = max(|W_0|, l Theta / lambda), Theta the largest |theta| the adaptation has seen.
    #[test]
    fn leakage_keeps_w_inside_its_bound(
        mut config in config(),
        lambda in proptest::array::uniform3(1.0..1e3f64),
        w0 in proptest::array::uniform3(-10.0..10.0f64),
        run in samples(50..300),
    ) {
        config.lambda = SVector::from(lambda);
        config.w0 = SVector::from(w0);
        let ctl = config.build().expect("valid");
        let mut state = ctl.initial_state();
        let mut theta_max: f64 = 0.0;
        for s in run {
            let out = ctl.step(&mut state, &reference(s), &measurement(s));
            if !out.flags.is_fault() {
                theta_max = theta_max.max(out.sliding.theta.abs());
            }
            for i in 0..3 {
                let bound = w0[i].abs().max(config.l[i] * theta_max / lambda[i]);
                prop_assert!(
                    state.w[i].abs() <= bound * (1.0 + 1e-12) + 1e-300,
                    "|W_{i}| = {} above {bound}", state.w[i].abs()
                );
            }
        }
    }

    /// Step a run, reset, step the same run again: the same outputs and states to the bit, for
    /// ISMC-NN (f64 and f32), ISMC and PID.
    #[test]
    fn reset_restores_the_initial_behaviour_bit_for_bit(
        config in config(),
        pid in (0.0..100.0f64, 0.0..1e4f64, 0.0..1.0f64),
        run in samples(1..100),
    ) {
        fn replay<C: Controller<T>, T: ismc_nn::Real>(ctl: &C, run: &[(Reference<T>, Measurement<T>)])
        where C::Output: std::fmt::Debug, C::State: std::fmt::Debug {
            let mut state = ctl.initial_state();
            let first: Vec<String> = run.iter().map(|(r, m)| format!("{:?} {:?}", ctl.step(&mut state, r, m), state)).collect();
            ctl.reset(&mut state);
            assert_eq!(format!("{state:?}"), format!("{:?}", ctl.initial_state()));
            let second: Vec<String> = run.iter().map(|(r, m)| format!("{:?} {:?}", ctl.step(&mut state, r, m), state)).collect();
            assert_eq!(first, second);
        }
        let inputs: Vec<_> = run.iter().map(|s| (reference(*s), measurement(*s))).collect();
        replay(&config.build().expect("valid"), &inputs);
        replay(&config.without_network().build().expect("valid"), &inputs);
        let mut pid_config = PidConfig::new(pid.0, pid.1, pid.2);
        pid_config.u_min = config.u_min;
        pid_config.u_max = config.u_max;
        replay(&pid_config.build().expect("valid"), &inputs);
        let single: Vec<_> = inputs.iter().map(|(r, m)| (
            Reference { x: r.x as f32, v: r.v as f32, a: r.a as f32 },
            Measurement { x: m.x as f32, v: m.v.map(|v| v as f32) },
        )).collect();
        let mut c32 = IsmcNnConfig::<f32, 3>::paper();
        c32.u_min = config.u_min.map(|u| u as f32);
        c32.u_max = config.u_max.map(|u| u as f32);
        c32.km_max = config.km_max.map(|k| k as f32);
        replay(&c32.build().expect("valid"), &single);
    }

    /// Anti-windup's direction, derived from eq. (22) rather than taken from the code:
    /// u = ... - (1/(b0 k1)) (sigma1 + xi2 theta) - (1/b0) km s(theta) - (1/b0) W.Phi sign(v),
    /// with sigma1 = k1 e + k2 z and theta = sigma2 + xi1 sigma1, so
    /// du/dz = -(k2 / (b0 k1)) (1 + xi1 xi2) (the robust term adds the same sign),
    /// du/dW_i = -phi_i sign(v) / b0 and du/dkm = -s(theta) / b0.
    /// At the upper limit neither the integral nor the adaptation may move u up, at the lower
    /// limit neither may move it down, whatever the sign of b0.
    #[test]
    fn anti_windup_never_winds_further_into_the_limit(config in config(), run in samples(20..200)) {
        let ctl = config.build().expect("valid");
        let b0 = config.model.expect("set").b0;
        let du_dz = -(config.k2 / (b0 * config.k1)) * (1.0 + config.xi1 * config.xi2);
        let mut state = ctl.initial_state();
        for s in run {
            let before = state;
            let out = ctl.step(&mut state, &reference(s), &measurement(s));
            if out.flags.is_fault() {
                continue;
            }
            // The change of u that the updates of z, W and km make, to first order.
            let du_integral = du_dz * (state.z - before.z);
            let phi = ctl.basis().eval::<3>(out.v);
            let sign_v = ismc_nn::sign(out.v);
            let theta = out.sliding.theta;
            let s_theta = match config.boundary_layer {
                Some(width) => (theta / width).clamp(-1.0, 1.0),
                None => ismc_nn::sign(theta),
            };
            let du_w: f64 = (0..3).map(|i| -(state.w[i] - before.w[i]) * phi[i] * sign_v / b0).sum();
            let du_km = -(state.km - before.km) * s_theta / b0;
            let du_adaptation = du_w + du_km;
            let scale = 1e-9 * (state.w.norm() + before.w.norm() + state.km + 1.0) / b0.abs();
            if out.flags.contains(Flags::SATURATED_HIGH) {
                prop_assert!(du_integral <= 0.0, "integral moved u up at u_max: {du_integral}");
                prop_assert!(du_adaptation <= scale, "adaptation moved u up at u_max: {du_adaptation}");
            }
            if out.flags.contains(Flags::SATURATED_LOW) {
                prop_assert!(du_integral >= 0.0, "integral moved u down at u_min: {du_integral}");
                prop_assert!(du_adaptation >= -scale, "adaptation moved u down at u_min: {du_adaptation}");
            }
        }
    }
}
