//! Properties for any finite inputs and any valid settings: u is finite and inside the limits,
//! and the state stays finite.

use ismc_nn::{
    Controller, FaultAction, FrictionVelocity, IsmcNnConfig, Measurement, NominalModel, PidConfig,
    Reference, SVector, SurfaceGains, VelocitySource,
};
use proptest::prelude::*;

/// Any finite f64: mostly moderate values, sometimes anything from subnormal to f64::MAX.
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -1e3..1e3,
        1 => prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO,
    ]
}

fn limits() -> impl Strategy<Value = (Option<f64>, Option<f64>)> {
    prop_oneof![
        Just((None, None)),
        (-100.0..100.0f64, 1e-3..100.0f64).prop_map(|(lo, width)| (Some(lo), Some(lo + width))),
        (-100.0..100.0f64).prop_map(|hi| (None, Some(hi))),
        (-100.0..100.0f64).prop_map(|lo| (Some(lo), None)),
    ]
}

prop_compose! {
    fn ismc_config()(
        gains in (1e-3..1e4f64, 1e-3..1e4f64, 1e-3..1e4f64, 1e-3..1e4f64),
        a1 in -1e3..1e3f64, a0 in -1e3..1e3f64,
        b0 in prop_oneof![1.0..1e5f64, -1e5..-1.0f64],
        ts in 1e-6..1e-2f64,
        l in proptest::array::uniform3(0.0..1e3f64),
        lambda_frac in 0.0..1.0f64,
        gamma in 1e-3..10.0f64,
        km_max in proptest::option::of(1e-3..1e3f64),
        boundary_layer in proptest::option::of(1e-3..1e3f64),
        dead_zone in 0.0..1.0f64,
        (u_min, u_max) in limits(),
        cutoff_frac in proptest::option::of(1e-3..0.999f64),
        reference_friction in any::<bool>(),
        hold in any::<bool>(),
    ) -> IsmcNnConfig<f64, 3> {
        let gains = SurfaceGains { k1: gains.0, k2: gains.1, xi1: gains.2, xi2: gains.3 };
        let mut c = IsmcNnConfig::new(gains, NominalModel { a1, a0, b0 }, SVector::from(l), gamma);
        c.ts = ts;
        c.lambda = SVector::repeat(lambda_frac / ts);
        c.km_max = km_max;
        c.boundary_layer = boundary_layer;
        c.dead_zone = dead_zone;
        c.u_min = u_min;
        c.u_max = u_max;
        if let Some(f) = cutoff_frac {
            c.velocity = VelocitySource::Estimated { cutoff_hz: f * 0.5 / ts };
        }
        if reference_friction {
            c.friction_velocity = FrictionVelocity::Reference;
        }
        c.fault = if hold { FaultAction::Hold } else { FaultAction::Zero };
        c
    }
}

fn inside(u: f64, lo: Option<f64>, hi: Option<f64>) -> bool {
    u.is_finite() && lo.is_none_or(|lo| u >= lo) && hi.is_none_or(|hi| u <= hi)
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
    #![proptest_config(seeded(500))]

    #[test]
    fn ismc_nn_output_is_finite_and_limited(
        config in ismc_config(),
        steps in proptest::collection::vec((finite(), finite(), finite(), finite(), finite()), 1..20),
    ) {
        let ctl = config.build().expect("the strategy makes valid settings");
        let mut state = ctl.initial_state();
        for (xd, vd, ad, x, v) in steps {
            let out = ctl.step(&mut state, &Reference { x: xd, v: vd, a: ad }, &Measurement::full(x, v));
            prop_assert!(inside(out.u, config.u_min, config.u_max), "u = {} outside [{:?}, {:?}]", out.u, config.u_min, config.u_max);
            prop_assert!(state.z.is_finite() && state.km.is_finite() && state.km >= 0.0);
            prop_assert!(state.w.iter().all(|w| w.is_finite()));
            if let Some(max) = config.km_max {
                prop_assert!(state.km <= max);
            }
        }
    }

    #[test]
    fn pid_output_is_finite_and_limited(
        kp in 0.0..1e3f64, ki in 0.0..1e5f64, kd in 0.0..10.0f64,
        (u_min, u_max) in limits(),
        cutoff_frac in proptest::option::of(1e-3..0.999f64),
        feedforward in any::<bool>(),
        steps in proptest::collection::vec((finite(), finite(), finite(), finite(), finite()), 1..20),
    ) {
        let mut config = PidConfig::new(kp, ki, kd);
        config.u_min = u_min;
        config.u_max = u_max;
        if let Some(f) = cutoff_frac {
            config.velocity = VelocitySource::Estimated { cutoff_hz: f * 0.5 / config.ts };
        }
        if feedforward {
            config.feedforward = Some(NominalModel::paper());
        }
        let ctl = config.build().expect("valid settings");
        let mut state = ctl.initial_state();
        for (xd, vd, ad, x, v) in steps {
            let out = ctl.step(&mut state, &Reference { x: xd, v: vd, a: ad }, &Measurement::full(x, v));
            prop_assert!(inside(out.u, u_min, u_max), "u = {}", out.u);
            prop_assert!(state.integral.is_finite());
        }
    }
}
