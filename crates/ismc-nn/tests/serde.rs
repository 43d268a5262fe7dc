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
    let json = r#"{ "kp": 2.0, "ki": 100.0, "kd": 0.01,
                    "velocity": { "estimated": { "cutoff_hz": 500.0 } },
                    "feedforward": { "a1": 202.0, "a0": 248.4, "b0": 4940.0 } }"#;
    let c: PidConfig<f64> = serde_json::from_str(json).expect("valid JSON");
    assert_eq!(c.ts, 1e-4);
    assert!(c.feedforward.is_some());
    assert!(c.build().is_ok());
    assert!(serde_json::from_str::<PidConfig<f64>>(r#"{ "kp": 1.0, "kq": 1.0 }"#).is_err());
}
