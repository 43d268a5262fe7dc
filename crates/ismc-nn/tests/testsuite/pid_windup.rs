//! The PID's anti-windup at the lower limit, and the cases where the output is limited but the
//! integral still moves (it moves u back inside the limits), against values derived by hand.

use ismc_nn::{Controller, Flags, Measurement, PidConfig, Reference};

/// kp = 2 V/mm, ki = 100 V/(mm s), kd = 0.1 V s/mm, Ts = 1e-4 s, limits [-1, 1] V.
fn pid() -> ismc_nn::Pid<f64> {
    let mut config = PidConfig::<f64>::new(2.0, 100.0, 0.1);
    config.u_min = Some(-1.0);
    config.u_max = Some(1.0);
    config.build().expect("valid")
}

fn at(x: f64) -> Reference<f64> {
    Reference { x, v: 0.0, a: 0.0 }
}

/// x_d = 0, x = 0.6, v = 0: e = -0.6, p = -1.2, d = 0, the integral step is
/// ki Ts e = 100 * 1e-4 * -0.6 = -0.006 V, so u = -1.206 is below u_min = -1 and the step would
/// push it further down: held. u_unlimited = -1.2 (without the step), u = -1, I stays 0, for
/// as long as the error lasts; then the first sample with e > 0 integrates at once.
#[test]
fn at_the_lower_limit_the_integral_is_held() {
    let ctl = pid();
    let mut state = ctl.initial_state();
    for _ in 0..1000 {
        let out = ctl.step(&mut state, &at(0.0), &Measurement::full(0.6, 0.0));
        assert_eq!(out.u, -1.0);
        assert!(
            out.flags
                .contains(Flags::SATURATED_LOW | Flags::INTEGRAL_HELD),
            "{:?}",
            out.flags
        );
        assert!((out.u_unlimited + 1.2).abs() < 1e-15, "{}", out.u_unlimited);
        assert_eq!(state.integral, 0.0);
    }
    // e = +0.1: p = 0.2, I = 100 * 1e-4 * 0.1 = 1e-3, u = 0.201 (no wound-up integral to undo).
    let out = ctl.step(&mut state, &at(0.1), &Measurement::full(0.0, 0.0));
    assert!(out.flags.is_empty(), "{:?}", out.flags);
    assert!((out.i - 1e-3).abs() < 1e-15);
    assert!((out.u - 0.201).abs() < 1e-15, "u = {}", out.u);
}

/// x_d = 0.1, x = 0, v = 20 mm/s: e = 0.1, p = 0.2, I step = +1e-3 V, d = 0.1 (0 - 20) = -2,
/// so u_unlimited = 0.2 + 0.001 - 2 = -1.799 < u_min. The integral step raises u, back
/// towards the inside: not held, I = 1e-3 V.
#[test]
fn at_the_lower_limit_an_integral_that_raises_u_is_not_held() {
    let ctl = pid();
    let mut state = ctl.initial_state();
    let out = ctl.step(&mut state, &at(0.1), &Measurement::full(0.0, 20.0));
    assert_eq!(out.u, -1.0);
    assert!(out.flags.contains(Flags::SATURATED_LOW));
    assert!(!out.flags.contains(Flags::INTEGRAL_HELD), "{:?}", out.flags);
    assert!((out.i - 1e-3).abs() < 1e-15);
    assert!(
        (out.u_unlimited + 1.799).abs() < 1e-14,
        "{}",
        out.u_unlimited
    );
    assert_eq!(state.integral, out.i);
}

/// The mirror case at the upper limit: x_d = -0.1, x = 0, v = -20 mm/s: e = -0.1, p = -0.2,
/// I step = -1e-3 V, d = +2, u_unlimited = 1.799 > u_max; the step lowers u: not held.
#[test]
fn at_the_upper_limit_an_integral_that_lowers_u_is_not_held() {
    let ctl = pid();
    let mut state = ctl.initial_state();
    let out = ctl.step(&mut state, &at(-0.1), &Measurement::full(0.0, -20.0));
    assert_eq!(out.u, 1.0);
    assert!(out.flags.contains(Flags::SATURATED_HIGH));
    assert!(!out.flags.contains(Flags::INTEGRAL_HELD), "{:?}", out.flags);
    assert!((out.i + 1e-3).abs() < 1e-15);
    assert!(
        (out.u_unlimited - 1.799).abs() < 1e-14,
        "{}",
        out.u_unlimited
    );
}
