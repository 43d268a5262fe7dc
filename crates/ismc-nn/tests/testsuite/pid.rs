//! The PID baseline against values derived by hand.

use ismc_nn::{Controller, Flags, Measurement, NominalModel, PidConfig, Reference};

/// kp = 2 V/mm, ki = 100 V/(mm s), kd = 0.01 V s/mm, Ts = 1e-4 s, set-point weight 0.5,
/// feed-forward with model (26); x_d = 0.3, x_d' = 2, x_d'' = 10; x = 0.1, v = 1.5:
/// e = 0.2;  p = 0.4;  I = 100 * 1e-4 * 0.2 = 0.002;  d = 0.01 (0.5 * 2 - 1.5) = -0.005
/// ff = (10 + 202 * 2 + 248.4 * 0.3) / 4940 = 488.52 / 4940 = 0.09889068825910931
/// u = 0.4 + 0.002 - 0.005 + 0.09889068825910931 = 0.4958906882591093
#[test]
fn pid_step_by_hand() {
    let mut config = PidConfig::<f64>::new(2.0, 100.0, 0.01);
    config.derivative_setpoint_weight = 0.5;
    config.feedforward = Some(NominalModel::paper());
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    let r = Reference {
        x: 0.3,
        v: 2.0,
        a: 10.0,
    };
    let out = ctl.step(&mut state, &r, &Measurement::full(0.1, 1.5));
    assert!((out.p - 0.4).abs() < 1e-15);
    assert!((out.i - 0.002).abs() < 1e-15);
    assert!((out.d + 0.005).abs() < 1e-15);
    assert!((out.ff - 0.09889068825910931).abs() < 1e-15);
    assert!((out.u - 0.4958906882591093).abs() < 1e-14);
    assert_eq!(state.integral, out.i);

    // The same step with u_max = 0.45: saturated, and the integral (which would raise u) is held
    // at 0, so u_unlimited = 0.4958906882591093 - 0.002.
    config.u_max = Some(0.45);
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    let out = ctl.step(&mut state, &r, &Measurement::full(0.1, 1.5));
    assert_eq!(out.u, 0.45);
    assert!(
        out.flags
            .contains(Flags::SATURATED_HIGH | Flags::INTEGRAL_HELD)
    );
    assert_eq!(state.integral, 0.0);
    assert!((out.u_unlimited - 0.4938906882591093).abs() < 1e-14);
}

/// The integral is the accumulated ki Ts e: n steps at a constant e give n ki Ts e, and the
/// integral limit caps it.
#[test]
fn pid_integral_accumulates_and_is_capped() {
    let mut config = PidConfig::<f64>::new(0.0, 50.0, 0.0);
    let r = Reference {
        x: 1.0,
        v: 0.0,
        a: 0.0,
    };
    let m = Measurement::full(0.0, 0.0);
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    for _ in 0..100 {
        ctl.step(&mut state, &r, &m);
    }
    // 100 * 50 * 1e-4 * 1 = 0.5 V
    assert!((state.integral - 0.5).abs() < 1e-12);

    config.integral_limit = Some(0.2);
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    for _ in 0..100 {
        let out = ctl.step(&mut state, &r, &m);
        assert!(out.i <= 0.2);
    }
    assert_eq!(state.integral, 0.2);
}

type Mutation = fn(&mut PidConfig<f64>);

#[test]
fn pid_rejects_bad_settings() {
    let cases: [(Mutation, &str); 6] = [
        (|c| c.kp = -1.0, "kp"),
        (|c| c.ki = f64::NAN, "ki"),
        (|c| c.ts = 0.0, "ts"),
        (
            |c| c.derivative_setpoint_weight = 1.5,
            "derivative_setpoint_weight",
        ),
        (|c| c.integral_limit = Some(0.0), "integral_limit"),
        (
            |c| {
                c.u_min = Some(1.0);
                c.u_max = Some(1.0);
            },
            "u_max",
        ),
    ];
    for (mutate, name) in cases {
        let mut config = PidConfig::new(1.0, 1.0, 0.0);
        mutate(&mut config);
        let err = config.build().expect_err("invalid settings");
        assert_eq!(err.parameter, name, "{err}");
    }
}

#[test]
fn pid_non_finite_input_is_a_fault() {
    let ctl = PidConfig::new(1.0, 1.0, 0.0).build().expect("valid");
    let mut state = ctl.initial_state();
    let r = Reference {
        x: 1.0,
        v: 0.0,
        a: 0.0,
    };
    ctl.step(&mut state, &r, &Measurement::full(0.0, 0.0));
    let before = state;
    let out = ctl.step(&mut state, &r, &Measurement::full(f64::NAN, 0.0));
    assert!(out.flags.contains(Flags::FAULT_INPUT));
    assert_eq!(out.u, 0.0);
    assert_eq!(ismc_nn::PidState { missed: 0, ..state }, before);
    // The first sample gave I = ki Ts e = 1 * 1e-4 * 1; the next good one integrates over the
    // faulted one too: I = 1e-4 + 2 * 1e-4 = 3e-4 V.
    ctl.step(&mut state, &r, &Measurement::full(0.0, 0.0));
    assert!(
        (state.integral - 3e-4).abs() < 1e-15,
        "I = {}",
        state.integral
    );
}

/// The derivative of a measured velocity through the first-order low-pass: primed by the first
/// sample (v = 0), then a step to v = 1 mm/s gives y_k = 1 - p^k, p = exp(-2 pi 200 Ts), and
/// the derivative term is -kd y_k.
#[test]
fn pid_filters_a_measured_velocity() {
    let mut config = PidConfig::<f64>::new(0.0, 0.0, 0.5);
    config.derivative_cutoff_hz = Some(200.0);
    let ctl = config.build().expect("valid");
    let mut state = ctl.initial_state();
    let r = Reference::default();
    let p = (-2.0 * std::f64::consts::PI * 200.0 * 1e-4).exp();
    let out = ctl.step(&mut state, &r, &Measurement::full(0.0, 0.0));
    assert_eq!(out.v, 0.0);
    for k in 1..50 {
        let out = ctl.step(&mut state, &r, &Measurement::full(0.0, 1.0));
        let y = 1.0 - p.powi(k);
        assert!((out.v - y).abs() < 1e-12, "k = {k}: {} vs {y}", out.v);
        assert!((out.d + 0.5 * y).abs() < 1e-12);
    }
}

#[test]
fn pid_derivative_filter_needs_a_measured_velocity() {
    let mut config = PidConfig::<f64>::new(1.0, 0.0, 0.1);
    config.derivative_cutoff_hz = Some(200.0);
    config.velocity = ismc_nn::VelocitySource::Estimated { cutoff_hz: 300.0 };
    let err = config.build().expect_err("both filters");
    assert_eq!(err.parameter, "derivative_cutoff_hz");
    assert!(
        err.to_string()
            .contains("cannot be set together with `velocity = estimated`")
    );

    config.velocity = ismc_nn::VelocitySource::Measured;
    config.derivative_cutoff_hz = Some(6000.0);
    let err = config.build().expect_err("above Nyquist");
    assert_eq!(err.parameter, "derivative_cutoff_hz");
}
