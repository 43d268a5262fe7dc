//! Model-error compensation of the composite law (`CompositeConfig::compensate_model_errors`):
//! the correction against its closed form, the closed loop on a plant whose `a1`, `a0`, `b0`
//! differ from the controller's nominal model and whose friction is exactly a network's
//! (simulated here by RK4), output limits that bind, and the setting's validation.

use crate::common::{Plant, TS, multisine};

use ismc_nn::{
    CompositeConfig, CompositeIsmcNn, Controller, Flags, IsmcNnConfig, Measurement, SVector,
    Telemetry,
};

/// The paper's nominal model (26), the controller's `a1`, `a0`, `b0`.
const NOMINAL: [f64; 3] = [202.0, 248.4, 4940.0];
/// The plant's errors, plant less model: `a1` 5 % high, `a0` 5 % low, `b0` 1 % low.
const ERRORS: [f64; 3] = [10.1, -12.42, -49.4];
const W_STAR: [f64; 3] = [1.0, 1.5, -0.8];
/// Persistently exciting for three nodes and for the model: three sines (0.4, 1.3, 2.9 Hz).
const EXCITING: [(f64, f64); 3] = [(0.3, 0.4), (0.15, 1.3), (0.06, 2.9)];

fn mismatched_plant() -> Plant {
    Plant::new([0, 1, 2].map(|i| NOMINAL[i] + ERRORS[i]), W_STAR)
}

fn settings(compensate: bool) -> CompositeConfig<f64> {
    CompositeConfig {
        model_errors: true,
        compensate_model_errors: compensate,
        ..CompositeConfig::recommended()
    }
}

#[derive(Debug)]
struct Run {
    /// The largest `|W_i - W*_i|` over `t >= settle`.
    worst_w: f64,
    /// The largest `|e|` over `t >= settle` (mm).
    worst_e: f64,
    /// Samples whose output saturated.
    saturated: usize,
    /// Samples whose corrected output saturated where the law's own `u` (its terms' total)
    /// did not, or the other way round.
    flags_moved: usize,
    /// Samples at which the correction was non-zero.
    corrected: usize,
    /// Samples whose integral was held although the law's own `u` was inside the limits: held
    /// for the corrected output.
    held_for_correction: usize,
    w: SVector<f64, 3>,
}

/// `seconds` of the multisine on the mismatched plant under `config` and `composite`; every
/// step's output checked against the limits and its flags.
fn closed_loop(
    config: &IsmcNnConfig<f64, 3>,
    composite: &CompositeConfig<f64>,
    seconds: f64,
    settle: f64,
) -> Run {
    let controller = CompositeIsmcNn::new(config, Some(composite)).expect("valid");
    let mut state = controller.initial_state();
    let mut plant = mismatched_plant();
    let w_star = SVector::from(W_STAR);
    let (lo, hi) = (
        config.u_min.unwrap_or(f64::NEG_INFINITY),
        config.u_max.unwrap_or(f64::INFINITY),
    );
    let mut run = Run {
        worst_w: 0.0,
        worst_e: 0.0,
        saturated: 0,
        flags_moved: 0,
        corrected: 0,
        held_for_correction: 0,
        w: SVector::zeros(),
    };
    for k in 0..(seconds / TS).round() as usize {
        let t = k as f64 * TS;
        let (z_before, km_before) = (state.base.z, state.base.km);
        let out = controller.step(
            &mut state,
            &multisine(t, &EXCITING),
            &Measurement::full(plant.x, plant.v),
        );
        let b = &out.base;
        // anti-windup on the corrected output (b0 > 0: z and theta raise u): saturated high,
        // z does not fall and W, km do not adapt on theta < 0; low, the mirror image
        let dz = state.base.z - z_before;
        let theta = b.sliding.theta;
        let adapting = !b.flags.intersects(Flags::DEAD_ZONE | Flags::AT_REST);
        if b.flags.contains(Flags::SATURATED_HIGH) {
            assert!(dz >= 0.0, "t = {t}: dz = {dz:e} with u at u_max");
            if adapting && theta < 0.0 {
                assert!(b.flags.contains(Flags::ADAPTATION_HELD), "t = {t}");
                assert_eq!(state.base.km, km_before, "t = {t}");
            }
        }
        if b.flags.contains(Flags::SATURATED_LOW) {
            assert!(dz <= 0.0, "t = {t}: dz = {dz:e} with u at u_min");
            if adapting && theta > 0.0 {
                assert!(b.flags.contains(Flags::ADAPTATION_HELD), "t = {t}");
                assert_eq!(state.base.km, km_before, "t = {t}");
            }
        }
        assert!(!b.flags.is_fault(), "t = {t}: {:?}", b.flags);
        // the output inside the limits, the flags those of the corrected u
        assert!(lo <= b.u && b.u <= hi, "t = {t}: u = {}", b.u);
        let correction = out.composite.and_then(|c| c.compensation);
        if composite.compensate_model_errors && out.composite.is_some() {
            let correction = correction.expect("reported when on");
            assert_eq!(b.u_unlimited, b.terms.total() + correction, "t = {t}");
            if correction != 0.0 {
                run.corrected += 1;
            }
        } else {
            assert_eq!(correction, None, "t = {t}");
        }
        assert_eq!(b.flags.contains(Flags::SATURATED_HIGH), b.u_unlimited > hi);
        assert_eq!(b.flags.contains(Flags::SATURATED_LOW), b.u_unlimited < lo);
        assert_eq!(b.u, b.u_unlimited.clamp(lo, hi), "t = {t}");
        let nominal_saturates = !(lo..=hi).contains(&b.terms.total());
        if b.flags.is_saturated() {
            run.saturated += 1;
        }
        if b.flags.is_saturated() != nominal_saturates {
            run.flags_moved += 1;
        }
        if b.flags.contains(Flags::INTEGRAL_HELD) && !nominal_saturates {
            run.held_for_correction += 1;
        }
        if t >= settle {
            run.worst_w = run.worst_w.max((b.w - w_star).amax());
            run.worst_e = run.worst_e.max(b.e.abs());
        }
        plant.advance(b.u);
    }
    run.w = state.base.w;
    run
}

/// The correction against its closed form `g_c ((b0 u + da1 v + da0 x) / (b0 + db0) - u)`:
/// computed by hand for one sample, half of it at half the gate threshold, none below an
/// empty memory, and with estimates beyond half the nominal coefficients bounded to it (a
/// `db0` of `-b0` would divide by 0).
#[test]
fn correction_is_the_closed_form() {
    let config = IsmcNnConfig::<f64, 3>::paper();
    let law = settings(true).build(&config).expect("valid");
    let threshold = settings(true).gate_threshold;
    let [a1, a0, b0] = NOMINAL;
    let (u, x, v) = (0.12, 0.3, -2.0);
    let [da1, da0, db0] = ERRORS;
    let want = (b0 * u + da1 * v + da0 * x) / (b0 + db0) - u;
    let got = law.compensation(ERRORS, threshold, u, x, v);
    assert!((got - want).abs() <= 1e-15, "{got} against {want}");
    let half = law.compensation(ERRORS, 0.5 * threshold, u, x, v);
    assert!((half - 0.5 * want).abs() <= 1e-15, "{half}");
    assert_eq!(law.compensation(ERRORS, 0.0, u, x, v), 0.0);
    // far beyond the bound: da1 = 2 a1, da0 = -3 a0, db0 = -b0, taken as a1/2, -a0/2, -b0/2
    let bounded = law.compensation([2.0 * a1, -3.0 * a0, -b0], 10.0 * threshold, u, x, v);
    let want = (b0 * u + 0.5 * a1 * v - 0.5 * a0 * x) / (0.5 * b0) - u;
    assert!((bounded - want).abs() <= 1e-14, "{bounded} against {want}");
}

/// On the plant with `a1` 5 % high, `a0` 5 % low and `b0` 1 % low, the recommended law with
/// the model-error regressors: with the compensation the weights come within 1e-2 of the
/// friction's `W*` from 3 s on (measured: 2.3e-3), where without it (the estimates reported,
/// not fed back) they stay more than 0.1 off (measured: 0.23; eq. (20)'s own term holds them
/// about `|theta| / kappa` from the data's fit), and the tracking error from 3 s on is no
/// larger (measured: 7.6e-8 mm against 3.4e-6 mm).
#[test]
fn compensation_brings_the_weights_to_the_friction() {
    let config = IsmcNnConfig::<f64, 3>::paper();
    let on = closed_loop(&config, &settings(true), 6.0, 3.0);
    let off = closed_loop(&config, &settings(false), 6.0, 3.0);
    println!("on: {on:?}\noff: {off:?}");
    assert!(on.corrected > 50_000, "{on:?}");
    assert!(on.worst_w <= 1e-2, "|W - W*| reaches {:e}", on.worst_w);
    assert!(off.worst_w > 0.1, "{off:?}");
    assert!(
        on.worst_e <= off.worst_e,
        "e: {:e} against {:e}",
        on.worst_e,
        off.worst_e
    );
}

/// With output limits that bind (`|u| <= 0.08` V; the multisine needs about 0.1 V at its
/// peaks), the corrected output never leaves them, the saturation flags are the corrected
/// output's (checked at every step, and they differ from the law's own `u`'s on some samples:
/// measured 78 of 30000), the integral and the adaptation never move the saturated output
/// further out (the integral held on samples where only the corrected output saturated:
/// measured 66), no step faults, and the weights still end within 1e-2 of `W*` (measured:
/// 1.7e-3 after 3 s).
#[test]
fn corrected_output_respects_binding_limits() {
    let config = IsmcNnConfig::<f64, 3> {
        u_min: Some(-0.08),
        u_max: Some(0.08),
        ..IsmcNnConfig::paper()
    };
    let run = closed_loop(&config, &settings(true), 3.0, 2.0);
    println!("{run:?}");
    assert!(run.saturated > 100, "the limits bind: {run:?}");
    assert!(run.flags_moved > 0, "{run:?}");
    assert!(run.held_for_correction > 0, "{run:?}");
    let w_star = SVector::from(W_STAR);
    assert!((run.w - w_star).amax() <= 1e-2, "W = {}", run.w);
}

/// The setting needs the model-error regressors: without them, `build` names it and says what
/// it needs.
#[test]
fn compensation_needs_the_model_errors() {
    let cc = CompositeConfig::<f64> {
        compensate_model_errors: true,
        residual_limit: None,
        ..CompositeConfig::recommended()
    };
    let err = CompositeIsmcNn::<f64, 3>::new(&IsmcNnConfig::paper(), Some(&cc))
        .expect_err("compensation without model errors");
    assert_eq!(err.parameter, "compensate_model_errors");
    let text = err.to_string();
    assert!(text.contains("needs `model_errors = true`"), "{text}");
    assert!(!CompositeConfig::<f64>::recommended().compensate_model_errors);
}

/// Off (the default), with the model-error regressors on: at every step of 2 s of the
/// mismatched loop the output is, to the bit, the plain ISMC-NN step from the same state (the
/// data term moves only the next `W`), and no correction is reported.
#[test]
fn compensation_off_leaves_the_law_s_output() {
    let config = IsmcNnConfig::<f64, 3>::paper();
    let controller = CompositeIsmcNn::new(&config, Some(&settings(false))).expect("valid");
    let plain = config.build().expect("valid");
    let mut state = controller.initial_state();
    let mut plant = mismatched_plant();
    for k in 0..20_000 {
        let r = multisine(k as f64 * TS, &EXCITING);
        let m = Measurement::full(plant.x, plant.v);
        let mut base = state.base;
        let b = plain.step(&mut base, &r, &m);
        let out = controller.step(&mut state, &r, &m);
        assert_eq!(out.base, b, "output at k = {k}");
        assert_eq!(out.model_compensation(), None);
        assert_eq!(
            (state.base.z, state.base.km, state.base.u_prev),
            (base.z, base.km, base.u_prev)
        );
        plant.advance(out.base.u);
    }
}
