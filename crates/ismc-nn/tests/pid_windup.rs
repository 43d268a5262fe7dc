//! The PID's anti-windup at both limits, against values derived by hand: the integral is held
//! when its increment would push a saturated output further out, and it integrates when the
//! increment pulls the output back inside, at the lower limit as at the upper one.

use ismc_nn::{Controller, Flags, Measurement, PidConfig, Reference};

const AT_REST: Reference<f64> = Reference {
    x: 0.0,
    v: 0.0,
    a: 0.0,
};

/// kp = 2 V/mm, ki = 100 V/(mm s), kd = 0, Ts = 1e-4 s, u in [-1.5, 1.5] V; x_d = -1 mm, x = 0:
/// e = -1, p = -2 V, dI = 100 * 1e-4 * (-1) = -0.01 V, so u_unlimited = -2.01 V below u_min,
/// and dI < 0 would push it further: held. u = -1.5 V, u_unlimited = -2 V, I stays 0.
#[test]
fn the_integral_is_held_at_the_lower_limit() {
    let mut config = PidConfig::<f64>::new(2.0, 100.0, 0.0);
    config.u_min = Some(-1.5);
    config.u_max = Some(1.5);
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    let r = Reference { x: -1.0, ..AT_REST };
    for _ in 0..3 {
        let out = ctl.step(&mut state, &r, &Measurement::full(0.0, 0.0));
        assert_eq!(out.u, -1.5);
        assert!(
            out.flags
                .contains(Flags::SATURATED_LOW | Flags::INTEGRAL_HELD),
            "{:?}",
            out.flags
        );
        assert_eq!(out.u_unlimited, -2.0);
        assert_eq!(state.integral, 0.0);
    }
}

/// kp = 2, ki = 100, kd = 0.01 V s/mm, u in [-0.45, 0.45] V, x_d = 0, x_d' = 0. At x = 0.1 mm,
/// v = -100 mm/s: e = -0.1, p = -0.2 V, dI = -0.001 V, d = 0.01 * 100 = 1 V, so
/// u_unlimited = 0.799 V above u_max, but dI < 0 pulls it back: not held, I = -0.001 V. The
/// mirror image (x = -0.1, v = 100) at the lower limit: I = +0.001 V, not held.
#[test]
fn the_integral_runs_when_it_pulls_a_saturated_output_back() {
    let mut config = PidConfig::<f64>::new(2.0, 100.0, 0.01);
    config.u_min = Some(-0.45);
    config.u_max = Some(0.45);
    let ctl = config.build().expect("valid");
    for (x, v, u, i, side) in [
        (0.1, -100.0, 0.45, -0.001, Flags::SATURATED_HIGH),
        (-0.1, 100.0, -0.45, 0.001, Flags::SATURATED_LOW),
    ] {
        let mut state = ctl.initial_state();
        let out = ctl.step(&mut state, &AT_REST, &Measurement::full(x, v));
        assert_eq!(out.u, u, "x = {x}");
        assert!(out.flags.contains(side), "x = {x}: {:?}", out.flags);
        assert!(
            !out.flags.contains(Flags::INTEGRAL_HELD),
            "x = {x}: {:?}",
            out.flags
        );
        assert!(
            (state.integral - i).abs() < 1e-15,
            "x = {x}: I = {}",
            state.integral
        );
        let expected = 0.799_f64.copysign(u);
        assert!(
            (out.u_unlimited - expected).abs() < 1e-12,
            "{}",
            out.u_unlimited
        );
    }
}
