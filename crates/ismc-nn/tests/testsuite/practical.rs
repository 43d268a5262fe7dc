//! The practical parts of docs/design.md §2: limits and anti-windup, boundary layer, km bound,
//! dead zone, rest freeze, velocity estimation, and the non-finite path.

use ismc_nn::{
    Controller, Differentiator, DifferentiatorState, FaultAction, Flags, FrictionVelocity,
    IsmcNnConfig, IsmcNnState, Measurement, Reference, SVector, VelocitySource,
};

fn paper() -> IsmcNnConfig<f64, 3> {
    IsmcNnConfig::paper()
}

fn at(x: f64, v: f64, a: f64) -> Reference<f64> {
    Reference { x, v, a }
}

/// A reference 1 mm ahead of the mover drives u far above +1 V. With limits +/-1 V:
/// u = 1 exactly, the flag says so, and the integral stops: e < 0 keeps adding negative dz,
/// which raises u (du/dz = -k2 (1 + xi1 xi2) / (b0 k1) < 0), so z must stay at 0. Without
/// limits the same steps wind z down to 9 Ts (-1) = -9e-4 mm s after ten samples.
#[test]
fn anti_windup_holds_the_integral_and_adaptation_at_the_limit() {
    let mut limited = paper();
    limited.u_min = Some(-1.0);
    limited.u_max = Some(1.0);
    let limited = limited.build().expect("valid settings");
    let free = paper().build().expect("valid settings");
    let (mut s_lim, mut s_free) = (limited.initial_state(), free.initial_state());
    let r = at(1.0, 1.0, 0.0);
    let m = Measurement::full(0.0, 0.5);
    for _ in 0..10 {
        let out = limited.step(&mut s_lim, &r, &m);
        assert_eq!(out.u, 1.0);
        assert!(out.u_unlimited > 1.0);
        assert!(out.flags.contains(Flags::SATURATED_HIGH));
        // theta < 0 with b0 > 0: adaptation would raise u further, so it is held.
        assert!(out.sliding.theta < 0.0);
        assert!(out.flags.contains(Flags::ADAPTATION_HELD));
        free.step(&mut s_free, &r, &m);
    }
    assert_eq!(s_lim.z, 0.0);
    assert_eq!(s_lim.km, 0.0);
    assert_eq!(s_lim.w, SVector::<f64, 3>::zeros());
    assert!((s_free.z - (-9e-4)).abs() < 1e-15, "z = {}", s_free.z);
    assert!(s_free.km > 0.0);

    // Saturated high by a large x_d'' (model term 1e5 / 4940 ~ 20 V) while the mover is ahead
    // (e = +1e-3 at two samples, so dz = Ts (1e-3 + 1e-3) / 2 = 1e-7 > 0): integrating lowers u,
    // back towards the inside, so it is not held although u is at the limit.
    let ahead = Measurement::full(1e-3, 0.0);
    let push = at(0.0, 0.0, 1e5);
    let mut s = limited.initial_state();
    limited.step(&mut s, &push, &ahead);
    let back = limited.step(&mut s, &push, &ahead);
    assert!(back.flags.contains(Flags::SATURATED_HIGH));
    assert!(!back.flags.contains(Flags::INTEGRAL_HELD));
    assert!((s.z - 1e-7).abs() < 1e-20, "z = {}", s.z);
}

/// The same at the lower limit, and an integral that would pull u back inside is not held.
#[test]
fn anti_windup_at_the_lower_limit() {
    let mut config = paper();
    config.u_min = Some(-0.5);
    config.u_max = Some(2.0);
    let ctl = config.build().expect("valid settings");
    let mut state = ctl.initial_state();
    let m = Measurement::full(1.0, 0.0);
    for k in 0..5 {
        let out = ctl.step(&mut state, &at(0.0, 0.0, 0.0), &m);
        assert_eq!(out.u, -0.5);
        assert!(out.flags.contains(Flags::SATURATED_LOW));
        // The first sample starts the integral at 0: there is nothing to hold.
        assert_eq!(out.flags.contains(Flags::INTEGRAL_HELD), k > 0);
    }
    assert_eq!(state.z, 0.0);
}

/// Boundary layer: the robust term is -km sat(theta / phi) / b0. With km = 5, phi = 1e4 mm/s
/// and theta = -500 (the state of `rest_velocity_zero...` in equations.rs), sat = -0.05, so the
/// term is 5 * 0.05 / 4940 = 5.060_728_744_939_271e-5 V, against 5 / 4940 with sign().
#[test]
fn boundary_layer_replaces_sign_inside_the_layer() {
    let mut config = paper();
    config.km0 = 5.0;
    let r = at(0.05, 0.0, 0.0);
    let m = Measurement::full(0.0, 0.0);

    let sign_ctl = config.build().expect("valid settings");
    let out = sign_ctl.step(&mut sign_ctl.initial_state(), &r, &m);
    assert!((out.terms.robust - 5.0 / 4940.0).abs() < 1e-18);

    config.boundary_layer = Some(1e4);
    let layer = config.build().expect("valid settings");
    let out = layer.step(&mut layer.initial_state(), &r, &m);
    assert!((out.sliding.theta + 500.0).abs() < 1e-12);
    assert!((out.terms.robust - 5.060_728_744_939_271e-5).abs() < 1e-18);

    // Outside the layer (phi = 100 < |theta|) it saturates to the sign value.
    config.boundary_layer = Some(100.0);
    let narrow = config.build().expect("valid settings");
    let out = narrow.step(&mut narrow.initial_state(), &r, &m);
    assert!((out.terms.robust - 5.0 / 4940.0).abs() < 1e-18);
}

/// km is projected onto [0, km_max]: on a constant error it climbs by Ts gamma |theta| per
/// sample exactly like the unbounded one, until it reaches km_max and stays there.
#[test]
fn km_is_bounded_by_its_projection() {
    let mut bounded = paper();
    bounded.gamma = 1000.0;
    bounded.km_max = Some(0.5);
    let mut free = bounded;
    free.km_max = None;
    let (bounded, free) = (
        bounded.build().expect("valid"),
        free.build().expect("valid"),
    );
    let (mut sb, mut sf) = (bounded.initial_state(), free.initial_state());
    let (r, m) = (at(0.01, 0.2, 0.0), Measurement::full(0.0, 0.2));
    let mut reached = false;
    for _ in 0..200 {
        bounded.step(&mut sb, &r, &m);
        free.step(&mut sf, &r, &m);
        assert!(sb.km <= 0.5);
        if sf.km <= 0.5 {
            assert_eq!(sb.km, sf.km);
        } else {
            assert_eq!(sb.km, 0.5);
            reached = true;
        }
    }
    assert!(reached, "the unbounded km should pass 0.5: {}", sf.km);
}

#[test]
fn dead_zone_and_rest_freeze_stop_adaptation() {
    let (r, m) = (at(0.01, 0.2, 0.0), Measurement::full(0.0, 0.2));
    let mut config = paper();
    config.dead_zone = 1e6;
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    for _ in 0..10 {
        let out = ctl.step(&mut state, &r, &m);
        assert!(out.flags.contains(Flags::DEAD_ZONE));
    }
    assert_eq!((state.km, state.w), (0.0, SVector::zeros()));

    // A dead zone below |theta| (here |theta| = 80: 10 * 0 + 2000 * -0.01 = -20 plus 800 * -0.1,
    // and growing) does not freeze.
    config.dead_zone = 1.0;
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    ctl.step(&mut state, &r, &m);
    assert!(state.km > 0.0 && state.w[0] != 0.0);

    let mut config = paper();
    config.rest_velocity = 0.5;
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    let out = ctl.step(&mut state, &r, &m);
    assert!(out.flags.contains(Flags::AT_REST));
    assert_eq!(state.km, 0.0);
    let out = ctl.step(&mut state, &at(0.01, 0.6, 0.0), &m);
    assert!(!out.flags.contains(Flags::AT_REST));
    assert!(state.km > 0.0);
}

/// The differentiator on a ramp x_k = c k Ts: primed at k = 0 with v_0 = 0, then
/// v_k = p v_(k-1) + (1 - p) c, whose solution is v_k = c (1 - p^k).
#[test]
fn differentiator_on_a_ramp_matches_its_closed_form() {
    let (ts, c) = (1e-4, 3.7);
    let d = Differentiator::new(200.0, ts).expect("valid");
    let p = (-2.0 * core::f64::consts::PI * 200.0 * ts).exp();
    assert!((d.pole() - p).abs() < 1e-15);
    let mut s = DifferentiatorState::default();
    for k in 0..3000 {
        let v = d.update(&mut s, c * k as f64 * ts);
        let want = c * (1.0 - p.powi(k));
        assert!((v - want).abs() < 1e-10, "k = {k}: {v} vs {want}");
    }
}

/// The differentiator on x = sin(w t): in steady state the output is a sine of amplitude
/// |H(e^{jW})|, with W = w Ts and H(z) = (1 - p)(1 - z^-1) / (Ts (1 - p z^-1)), evaluated here by
/// hand in complex arithmetic. At low frequency |H| -> w, the exact derivative's amplitude.
#[test]
fn differentiator_on_a_sine_matches_its_frequency_response() {
    let (ts, fc, f) = (1e-4, 100.0, 20.0);
    let d = Differentiator::new(fc, ts).expect("valid");
    let p = d.pole();
    let big_w = 2.0 * core::f64::consts::PI * f * ts;
    // (1 - e^{-jW}) = (1 - cos W) + j sin W;  (1 - p e^{-jW}) = (1 - p cos W) + j p sin W
    let num = ((1.0 - big_w.cos()).powi(2) + big_w.sin().powi(2)).sqrt();
    let den = ((1.0 - p * big_w.cos()).powi(2) + (p * big_w.sin()).powi(2)).sqrt();
    let gain = (1.0 - p) / ts * num / den;
    let omega = 2.0 * core::f64::consts::PI * f;
    // The filter passes 20 Hz with a little loss at a 100 Hz cutoff: 1/sqrt(1 + 0.2^2) ~ 0.98.
    assert!(gain < omega && gain > 0.97 * omega);

    let mut s = DifferentiatorState::default();
    let mut peak = 0.0_f64;
    let n = (1.0 / ts) as usize; // 1 s: 20 periods; the transient decays like p^k
    for k in 0..=n {
        let v = d.update(&mut s, (omega * k as f64 * ts).sin());
        if k > n / 2 {
            peak = peak.max(v.abs());
        }
    }
    // The sampled peak misses the crest by at most half a sample: 1 - cos(W / 2) ~ 2e-5.
    assert!((peak - gain).abs() < 2e-3 * gain, "peak {peak}, |H| {gain}");
}

#[test]
fn estimated_velocity_feeds_the_law() {
    let mut config = paper();
    config.velocity = VelocitySource::Estimated { cutoff_hz: 500.0 };
    let ctl = config.build().expect("valid");
    let d = Differentiator::new(500.0, 1e-4).expect("valid");
    let (mut state, mut ds) = (ctl.initial_state(), DifferentiatorState::default());
    for k in 0..50 {
        let x = 0.002 * k as f64;
        // A measured velocity, if given, is ignored.
        let out = ctl.step(&mut state, &at(0.0, 0.0, 0.0), &Measurement::full(x, 1e9));
        assert_eq!(out.v, d.update(&mut ds, x));
        assert!(out.v_estimated);
    }
    // Position only works too.
    let out = ctl.step(&mut state, &at(0.0, 0.0, 0.0), &Measurement::position(0.1));
    assert!(!out.flags.is_fault());
}

#[test]
fn reference_velocity_can_feed_the_compensation() {
    let mut config = paper();
    config.w0 = SVector::from([1.0, 0.0, 0.0]);
    config.friction_velocity = FrictionVelocity::Reference;
    let ctl = config.build().expect("valid");
    // Feedback velocity +1, reference velocity -2: the compensation follows sign(x_d') = -1,
    // so nn = -W.Phi sign / b0 = +1 / 4940.
    let out = ctl.step(
        &mut ctl.initial_state(),
        &at(0.0, -2.0, 0.0),
        &Measurement::full(0.0, 1.0),
    );
    assert!((out.terms.nn - 1.0 / 4940.0).abs() < 1e-18);
}

/// A non-finite or missing input: a flagged safe output (0 by default, or the last good u with
/// `Hold`), never NaN, and the state exactly as it was.
#[test]
fn non_finite_input_gives_a_safe_output_and_keeps_the_state() {
    for action in [FaultAction::Zero, FaultAction::Hold] {
        let mut config = paper();
        config.fault = action;
        let ctl = config.build().expect("valid");
        let mut state = ctl.initial_state();
        let good = ctl.step(&mut state, &at(0.1, 0.5, 0.0), &Measurement::full(0.0, 0.0));
        assert!(!good.flags.is_fault());
        let before = state;
        let bad_inputs = [
            (at(f64::NAN, 0.5, 0.0), Measurement::full(0.0, 0.0)),
            (at(0.1, f64::INFINITY, 0.0), Measurement::full(0.0, 0.0)),
            (at(0.1, 0.5, f64::NEG_INFINITY), Measurement::full(0.0, 0.0)),
            (at(0.1, 0.5, 0.0), Measurement::full(f64::NAN, 0.0)),
            (at(0.1, 0.5, 0.0), Measurement::full(0.0, f64::NAN)),
            (at(0.1, 0.5, 0.0), Measurement::position(0.0)),
        ];
        for (missed, (r, m)) in bad_inputs.into_iter().enumerate() {
            let out = ctl.step(&mut state, &r, &m);
            assert!(out.flags.contains(Flags::FAULT_INPUT), "{r:?} {m:?}");
            let want = match action {
                FaultAction::Zero => 0.0,
                FaultAction::Hold => good.u,
            };
            assert_eq!(out.u, want);
            // Nothing moves but the count of missed samples.
            assert_eq!(state.missed as usize, missed + 1);
            assert_eq!(
                IsmcNnState { missed: 0, ..state },
                before,
                "the state must not move on a fault"
            );
        }
    }
}

/// Zero outside the limits is clamped into them; an overflow inside the law is a numeric fault.
#[test]
fn safe_output_respects_limits_and_overflow_is_caught() {
    let mut config = paper();
    config.u_min = Some(1.0);
    config.u_max = Some(5.0);
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    let out = ctl.step(
        &mut state,
        &at(f64::NAN, 0.0, 0.0),
        &Measurement::full(0.0, 0.0),
    );
    assert_eq!(out.u, 1.0);

    let ctl = IsmcNnConfig::<f32, 3>::paper().build().expect("valid");
    let mut state = ctl.initial_state();
    let before = state;
    // 3e38 mm is finite in f32, but the law's products overflow to infinity.
    let out = ctl.step(
        &mut state,
        &Reference {
            x: -3e38,
            v: 0.0,
            a: 0.0,
        },
        &Measurement::full(3e38, 0.0),
    );
    assert!(out.flags.contains(Flags::FAULT_NUMERIC));
    assert!(out.u.is_finite());
    assert_eq!(IsmcNnState { missed: 0, ..state }, before);
    assert_eq!(state.missed, 1);
}

#[test]
fn reset_restores_the_initial_state() {
    let mut config = paper();
    config.w0 = SVector::from([0.5, 0.1, 0.0]);
    config.km0 = 0.2;
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    for k in 0..20 {
        ctl.step(
            &mut state,
            &at(0.3, 1.0, 0.0),
            &Measurement::full(0.01 * k as f64, 0.2),
        );
    }
    assert_ne!(state, ctl.initial_state());
    ctl.reset(&mut state);
    assert_eq!(state, ctl.initial_state());
    assert_eq!(state.w, config.w0);
    assert_eq!(state.km, 0.2);
}

/// A faulted sample leaves a gap of 2 Ts between good ones: the trapezoid spans it,
/// z = 2 Ts (e_0 + e_2) / 2 = 1e-4 (-0.1 - 0.3) = -4e-5 mm s, and the count resets.
#[test]
fn the_integral_spans_a_faulted_sample() {
    let ctl = paper().build().expect("valid");
    let mut state = ctl.initial_state();
    let r = at(0.2, 0.0, 0.0);
    ctl.step(&mut state, &r, &Measurement::full(0.1, 0.0));
    ctl.step(&mut state, &r, &Measurement::full(f64::NAN, 0.0));
    assert_eq!(state.missed, 1);
    ctl.step(&mut state, &r, &Measurement::full(-0.1, 0.0));
    assert!((state.z + 4e-5).abs() < 1e-15, "z = {}", state.z);
    assert_eq!(state.missed, 0);
}

/// On a ramp at speed c, a lost sample does not disturb the settled estimate: the difference
/// over two samples is divided by 2 Ts, so v stays p c + (1 - p) c = c.
#[test]
fn the_differentiator_spans_a_lost_sample() {
    let (ts, c) = (1e-4, 2.5);
    let d = Differentiator::new(300.0, ts).expect("valid");
    let mut s = DifferentiatorState::default();
    for k in 0..2000 {
        d.update(&mut s, c * k as f64 * ts);
    }
    assert!((s.v - c).abs() < 1e-9);
    // Sample 2000 is lost; sample 2001 arrives.
    let v = d.update_after(&mut s, c * 2001.0 * ts, 2);
    assert!((v - c).abs() < 1e-9, "v = {v}");
}
