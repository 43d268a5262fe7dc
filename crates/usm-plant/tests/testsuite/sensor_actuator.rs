//! The discrete sensor and actuator models.

use usm_plant::{Actuator, ActuatorParams, RandomStreams, Sensor, SensorParams};

#[test]
fn sensor_quantises_to_the_nearest_level() {
    let mut s = Sensor::new(
        &SensorParams {
            resolution: 1e-3,
            ..SensorParams::default()
        },
        &RandomStreams::new(0),
    )
    .expect("valid");
    for (x, q) in [
        (0.12345, 0.123),
        (0.12371, 0.124),
        (-0.0004, 0.0),
        (-0.0006, -0.001),
    ] {
        let m = s.measure(x, 1.5);
        assert!((m.x - q).abs() < 1e-15, "{x} -> {} (want {q})", m.x);
        assert!((m.x - x).abs() <= 0.5e-3 + 1e-15);
        assert_eq!(m.v, Some(1.5), "velocity measured exactly by default");
    }
}

#[test]
fn sensor_delays_by_whole_samples() {
    let mut s = Sensor::new(
        &SensorParams {
            delay: 3,
            measure_velocity: false,
            ..SensorParams::default()
        },
        &RandomStreams::new(0),
    )
    .expect("valid");
    let out: Vec<f64> = (0..7)
        .map(|k| s.measure(f64::from(k) + 10.0, 0.0).x)
        .collect();
    // the first measurement is repeated until the line fills, then x[k - 3]
    assert_eq!(out, [10.0, 10.0, 10.0, 10.0, 11.0, 12.0, 13.0]);
    assert_eq!(s.measure(0.0, 0.0).v, None);
}

#[test]
fn sensor_noise_has_its_std_and_is_quantised_after() {
    let mut s = Sensor::new(
        &SensorParams {
            noise_std: 2e-3,
            resolution: 1e-4,
            ..SensorParams::default()
        },
        &RandomStreams::new(5),
    )
    .expect("valid");
    let n = 20_000;
    let xs: Vec<f64> = (0..n).map(|_| s.measure(0.3, 0.0).x).collect();
    let mean = xs.iter().sum::<f64>() / n as f64;
    let std = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    assert!((mean - 0.3).abs() < 1e-4, "mean {mean}");
    // quantisation adds q^2 / 12 of variance; the std's standard error is 0.5 %
    let expected = (4e-6f64 + 1e-8 / 12.0).sqrt();
    assert!((std - expected).abs() < 0.03 * expected, "std {std}");
    assert!(
        xs.iter()
            .all(|x| ((x / 1e-4) - (x / 1e-4).round()).abs() < 1e-6)
    );
}

#[test]
fn actuator_dead_zone_saturation_and_delay() {
    let mut a = Actuator::new(&ActuatorParams {
        u_min: Some(-1.0),
        u_max: Some(2.0),
        delay: 0,
        dead_zone: 0.1,
        ..ActuatorParams::default()
    })
    .expect("valid");
    for (cmd, out, sat) in [
        (0.05, 0.0, false),
        (-0.1, 0.0, false),
        (0.5, 0.4, false),
        (-0.6, -0.5, false),
        (5.0, 2.0, true),
        (-5.0, -1.0, true),
    ] {
        let r = a.apply(cmd);
        assert!((r.u - out).abs() < 1e-15, "{cmd} -> {} (want {out})", r.u);
        assert_eq!(r.saturated, sat);
        assert!(!r.non_finite);
    }
    let r = a.apply(f64::NAN);
    assert!(r.non_finite && r.u == 0.0);
    let mut d = Actuator::new(&ActuatorParams {
        delay: 2,
        ..ActuatorParams::default()
    })
    .expect("valid");
    let out: Vec<f64> = [1.0, 2.0, 3.0, 4.0].iter().map(|&u| d.apply(u).u).collect();
    assert_eq!(out, [0.0, 0.0, 1.0, 2.0], "0 V until the delay line fills");
    assert_eq!(d.limits(), (f64::NEG_INFINITY, f64::INFINITY));
}
