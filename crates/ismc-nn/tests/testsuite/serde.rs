//! Settings deserialize straight from scenario files (feature `serde`).
#![cfg(feature = "serde")]

use ismc_nn::{FaultAction, FrictionVelocity, IsmcNnConfig, PidConfig, VelocitySource};

/// The paper's controller written as a scenario's `[controller]` table: every practical extension
/// left out takes its neutral default, so it equals `IsmcNnConfig::paper()`.
#[test]
fn paper_controller_from_toml_uses_the_defaults() {
    let text = r#"
        k1 = 10.0
        k2 = 2000.0
        xi1 = 800.0
        xi2 = 700.0
        l = [100.0, 200.0, 200.0]
        gamma = 0.1
        model = { a1 = 202.0, a0 = 248.4, b0 = 4940.0 }
    "#;
    let config: IsmcNnConfig<f64, 3> = toml::from_str(text).expect("a valid table");
    assert_eq!(config, IsmcNnConfig::paper());
}

#[test]
fn every_option_has_its_spelling() {
    let text = r#"
        ts = 2e-4
        k1 = 1.0
        k2 = 2.0
        xi1 = 3.0
        xi2 = 4.0
        l = [1.0, 2.0]
        lambda = [0.1, 0.2]
        gamma = 0.5
        w0 = [0.5, -0.5]
        km0 = 0.1
        km_max = 5.0
        km_leak = 0.01
        boundary_layer = 0.2
        dead_zone = 0.001
        rest_velocity = 0.01
        u_min = -10.0
        u_max = 10.0
        velocity = { estimated = { cutoff_hz = 300.0 } }
        friction_velocity = "reference"
        fault = "hold"
    "#;
    let c: IsmcNnConfig<f32, 2> = toml::from_str(text).expect("a valid table");
    assert_eq!(c.ts, 2e-4);
    assert_eq!(c.velocity, VelocitySource::Estimated { cutoff_hz: 300.0 });
    assert_eq!(c.friction_velocity, FrictionVelocity::Reference);
    assert_eq!(c.fault, FaultAction::Hold);
    assert_eq!(c.w0.as_slice(), &[0.5, -0.5]);
    assert_eq!((c.u_min, c.u_max), (Some(-10.0), Some(10.0)));
    assert!(c.model.is_none());
    // It round-trips through JSON.
    let json = serde_json::to_string(&c).expect("serializes");
    let back: IsmcNnConfig<f32, 2> = serde_json::from_str(&json).expect("deserializes");
    assert_eq!(back, c);
}

#[test]
fn unknown_keys_and_wrong_lengths_are_rejected() {
    let base = "k1 = 10.0\nk2 = 2000.0\nxi1 = 800.0\nxi2 = 700.0\ngamma = 0.1\n";
    let unknown = format!("{base}l = [1.0, 2.0, 3.0]\nk3 = 1.0\n");
    let err = toml::from_str::<IsmcNnConfig<f64, 3>>(&unknown).expect_err("k3 is unknown");
    assert!(err.to_string().contains("k3"), "{err}");

    let short = format!("{base}l = [1.0, 2.0]\n");
    assert!(toml::from_str::<IsmcNnConfig<f64, 3>>(&short).is_err());

    let missing = "k1 = 10.0\nl = [1.0, 2.0, 3.0]\ngamma = 0.1\n";
    let err = toml::from_str::<IsmcNnConfig<f64, 3>>(missing).expect_err("k2 is missing");
    assert!(err.to_string().contains("k2"), "{err}");
}

#[test]
fn pid_from_json() {
    let json = r#"{ "kp": 2.0, "ki": 100.0, "kd": 0.01, "derivative_setpoint_weight": 1.0,
                    "velocity": { "estimated": { "cutoff_hz": 500.0 } },
                    "feedforward": { "a1": 202.0, "a0": 248.4, "b0": 4940.0 } }"#;
    let c: PidConfig<f64> = serde_json::from_str(json).expect("valid JSON");
    assert_eq!(c.ts, 1e-4);
    assert!(c.feedforward.is_some());
    assert!(c.build().is_ok());
    assert!(serde_json::from_str::<PidConfig<f64>>(r#"{ "kp": 1.0, "kq": 1.0 }"#).is_err());
}

/// `ki`, `kd` and the derivative's set-point weight have no default: a PID without one of them
/// is refused, not run with that term at 0.
#[test]
fn pid_gains_and_setpoint_weight_are_required() {
    let full = [
        ("kp", "2.0"),
        ("ki", "100.0"),
        ("kd", "0.01"),
        ("derivative_setpoint_weight", "1.0"),
    ];
    let text = |skip: &str| {
        full.iter()
            .filter(|(k, _)| *k != skip)
            .map(|(k, v)| format!("{k} = {v}\n"))
            .collect::<String>()
    };
    let c: PidConfig<f64> = toml::from_str(&text("")).expect("all four given");
    assert_eq!(c.derivative_setpoint_weight, 1.0);
    for (key, _) in full {
        let err = toml::from_str::<PidConfig<f64>>(&text(key)).expect_err(key);
        assert!(err.to_string().contains(key), "{key}: {err}");
    }
}

/// `PidConfig::pole_placement` puts the three poles of the loop with the nominal plant
/// `b0 / (s^2 + a1 s + a0)` at `-p`: the characteristic polynomial's coefficients, from the
/// gains, are those of `(s + p)^3 = s^3 + 3p s^2 + 3p^2 s + p^3`.
#[test]
fn pole_placement_gives_a_triple_pole() {
    let model = ismc_nn::NominalModel {
        a1: 202.0,
        a0: 248.4,
        b0: 4940.0,
    };
    let p = 500.0;
    let c = PidConfig::<f64>::pole_placement(model, p);
    assert!((model.a1 + model.b0 * c.kd - 3.0 * p).abs() < 1e-9);
    assert!((model.a0 + model.b0 * c.kp - 3.0 * p * p).abs() < 1e-6);
    assert!((model.b0 * c.ki - p * p * p).abs() < 1e-3);
    // configs/paper-pid.toml's gains, rounded to five digits
    assert!((c.kp - 151.77).abs() < 5e-3 && (c.ki - 25304.0).abs() < 0.5);
    assert!((c.kd - 0.26275).abs() < 5e-6);
    assert_eq!(c.derivative_setpoint_weight, 1.0);
    assert!(c.build().is_ok());
}

/// The composite law's settings as a table: the recommended ones spelled out, every key left
/// out taking the recommended value, and an unknown key rejected with its name.
#[test]
fn composite_settings_from_toml() {
    use ismc_nn::{CompositeConfig, CompositeForm, GateShape, ResidualSource};
    let text = r#"
        forgetting = 0.5
        filter_hz = 500.0
        kappa = 2.0
        gate_threshold = 1e-4
        trace_floor = 1e-3
        form = { newton = { delta = 1e-3 } }
    "#;
    let cc: CompositeConfig<f64> = toml::from_str(text).expect("a valid table");
    assert_eq!(cc, CompositeConfig::recommended());
    let text = r#"
        forgetting = 0.0
        filter_hz = 20.0
        kappa = 1.0
        gate_threshold = 1e-3
        trace_floor = 1e-2
        gate = "step"
        form = "gradient"
        residual = "position"
    "#;
    let cc: CompositeConfig<f64> = toml::from_str(text).expect("a valid table");
    assert_eq!(
        (cc.gate, cc.form, cc.residual),
        (
            GateShape::Step,
            CompositeForm::Gradient,
            ResidualSource::Position
        )
    );
    // a key left out takes the recommended value: an empty table is the recommended law
    let cc: CompositeConfig<f64> = toml::from_str("").expect("an empty table");
    assert_eq!(cc, CompositeConfig::recommended());
    let cc: CompositeConfig<f64> = toml::from_str("kappa = 2.0").expect("one key");
    assert_eq!(cc.kappa, 2.0);
    assert_eq!(cc.form, CompositeForm::Newton { delta: 1e-3 });
    assert_eq!(cc.forgetting, 0.5);
    // the Newton form without its delta takes the recommended delta; another delta is kept
    let cc: CompositeConfig<f64> =
        toml::from_str("form = { newton = {} }").expect("the Newton form, delta left out");
    assert_eq!(cc.form, CompositeForm::Newton { delta: 1e-3 });
    let cc: CompositeConfig<f32> =
        toml::from_str("form = { newton = { delta = 0.25 } }").expect("a delta");
    assert_eq!(cc.form, CompositeForm::Newton { delta: 0.25 });
    let err = toml::from_str::<CompositeConfig<f64>>("form = { newton = { detla = 1.0 } }")
        .expect_err("a typo in the Newton form");
    assert!(err.to_string().contains("detla"), "{err}");
    let err = toml::from_str::<CompositeConfig<f64>>("forgeting = 1.0").expect_err("a typo");
    assert!(err.to_string().contains("forgeting"), "{err}");
}
