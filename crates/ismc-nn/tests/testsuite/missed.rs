//! The count of missed samples saturates: a controller that has seen `u32::MAX` faulted samples
//! in a row (about 5 days of faults at 10 kHz) neither panics nor wraps on the next fault or on
//! the next good sample.

use ismc_nn::{Controller, Flags, IsmcNnConfig, Measurement, PidConfig, Reference, VelocitySource};

const R: Reference<f64> = Reference {
    x: 0.3,
    v: 2.0,
    a: 10.0,
};

/// ISMC-NN with the velocity estimated from position (the count also divides the
/// differentiator's difference) and with it measured.
#[test]
fn ismc_nn_counter_saturates() {
    for velocity in [
        VelocitySource::Measured,
        VelocitySource::Estimated { cutoff_hz: 200.0 },
    ] {
        let mut config = IsmcNnConfig::<f64, 3>::paper();
        config.velocity = velocity;
        let ctl = config.build().expect("the paper's settings");
        let mut state = ctl.initial_state();
        let good = Measurement::full(0.1, 1.5);
        // A first good sample starts the integral and primes the differentiator.
        let _ = ctl.step(&mut state, &R, &good);

        // A fault at the limit of the count: the count stays at the limit.
        state.missed = u32::MAX;
        let out = ctl.step(&mut state, &R, &Measurement::full(f64::NAN, 1.5));
        assert!(out.flags.contains(Flags::FAULT_INPUT));
        assert_eq!(state.missed, u32::MAX);
        assert_eq!(out.u, 0.0, "the default fault action outputs 0 V");

        // The next good sample: a law output, defined, and the count back at 0.
        let out = ctl.step(&mut state, &R, &good);
        assert!(!out.flags.is_fault(), "{velocity:?}: {:?}", out.flags);
        assert!(out.u.is_finite(), "{velocity:?}: u = {}", out.u);
        assert_eq!(state.missed, 0);
    }
}

/// PID: the integral of the good sample after the gap spans all of it, `n = missed + 1 = 2^32`
/// sample times: `I = ki Ts n e` with `ki = 100 V/(mm s)`, `Ts = 1e-4 s`, `e = 0.3 - 0.1 mm`.
#[test]
fn pid_counter_saturates() {
    for velocity in [
        VelocitySource::Measured,
        VelocitySource::Estimated { cutoff_hz: 200.0 },
    ] {
        let mut config = PidConfig::<f64>::new(2.0, 100.0, 0.01);
        config.velocity = velocity;
        let ctl = config.build().expect("valid");
        let mut state = ctl.initial_state();

        state.missed = u32::MAX;
        let out = ctl.step(&mut state, &R, &Measurement::full(f64::INFINITY, 1.5));
        assert!(out.flags.contains(Flags::FAULT_INPUT));
        assert_eq!(state.missed, u32::MAX);

        let out = ctl.step(&mut state, &R, &Measurement::full(0.1, 1.5));
        assert!(!out.flags.is_fault(), "{velocity:?}: {:?}", out.flags);
        assert!(out.u.is_finite());
        let expected = 100.0 * 1e-4 * 4_294_967_296.0 * (0.3 - 0.1);
        assert!(
            (out.i - expected).abs() <= 1e-9 * expected,
            "{velocity:?}: I = {}, expected {expected}",
            out.i
        );
        assert_eq!(state.missed, 0);
    }
}
