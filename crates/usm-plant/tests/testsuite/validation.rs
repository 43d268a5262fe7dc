//! Bad configurations give typed errors that name the parameter; bad inputs never panic.

use usm_plant::disturbance::{NoiseDisturbance, SineDisturbance, SumDisturbance};
use usm_plant::reference::TriangleParams;
use usm_plant::{
    Actuator, ActuatorParams, ConfigError, DisturbanceConfig, FrictionConfig, IntegratorKind,
    KarnoppParams, LuGreParams, PlantParams, RandomStreams, ReferenceConfig, Sensor, SensorParams,
    SimConfig, SimError, Simulator, StribeckParams,
};

fn build(plant: &PlantParams, dist: &DisturbanceConfig, sim: &SimConfig, ts: f64) -> ConfigError {
    Simulator::new(plant, dist, sim, ts, &RandomStreams::new(0)).expect_err("invalid")
}

fn plant_err(plant: PlantParams) -> ConfigError {
    build(
        &plant,
        &DisturbanceConfig::None,
        &SimConfig::default(),
        1e-4,
    )
}

fn assert_names(err: &ConfigError, param: &str, found: &str) {
    assert_eq!(err.param(), Some(param), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains(param) && msg.contains(found) && msg.contains("expected"),
        "{msg}"
    );
}

#[test]
fn plant_errors_name_the_parameter() {
    let e = plant_err(PlantParams {
        b0: 0.0,
        ..PlantParams::default()
    });
    assert_names(&e, "plant.b0", "found 0");
    assert!(e.to_string().contains("non-zero"));
    let e = plant_err(PlantParams {
        a1: f64::NAN,
        ..PlantParams::default()
    });
    assert_names(&e, "plant.a1", "NaN");
    let e = plant_err(PlantParams {
        x0: f64::INFINITY,
        ..PlantParams::default()
    });
    assert_names(&e, "plant.x0", "inf");
    // PlantParams::validate names paths within [plant]
    let p = PlantParams {
        friction: FrictionConfig::Stribeck(StribeckParams {
            beta1: -1.0,
            ..StribeckParams::default()
        }),
        ..PlantParams::default()
    };
    assert_names(&p.validate().expect_err("invalid"), "friction.beta1", "-1");
    assert_names(&plant_err(p), "plant.friction.beta1", "-1");
}

#[test]
fn friction_errors_name_the_parameter() {
    let cases = [
        (
            FrictionConfig::Karnopp(KarnoppParams {
                v_stick: 0.0,
                ..KarnoppParams::default()
            }),
            "plant.friction.v_stick",
        ),
        (
            FrictionConfig::Lugre(LuGreParams {
                sigma0: -5.0,
                ..LuGreParams::default()
            }),
            "plant.friction.sigma0",
        ),
        (
            FrictionConfig::Lugre(LuGreParams {
                alpha0: 0.0,
                ..LuGreParams::default()
            }),
            "plant.friction.alpha0",
        ),
        (
            FrictionConfig::Stribeck(StribeckParams {
                alpha2: f64::NAN,
                ..StribeckParams::default()
            }),
            "plant.friction.alpha2",
        ),
    ];
    for (friction, param) in cases {
        let e = plant_err(PlantParams {
            friction,
            ..PlantParams::default()
        });
        assert_eq!(e.param(), Some(param), "{e}");
    }
}

#[test]
fn disturbance_and_sim_errors_name_the_parameter() {
    let p = PlantParams::default();
    let sine = DisturbanceConfig::Sine(SineDisturbance {
        amplitude: 1.0,
        frequency: -2.0,
        phase: 0.0,
    });
    let e = build(&p, &sine, &SimConfig::default(), 1e-4);
    assert_names(&e, "disturbance.frequency", "-2");
    let sum = DisturbanceConfig::Sum(SumDisturbance {
        terms: vec![
            DisturbanceConfig::None,
            DisturbanceConfig::Noise(NoiseDisturbance {
                std: -1.0,
                bandwidth: 10.0,
            }),
        ],
    });
    let e = build(&p, &sum, &SimConfig::default(), 1e-4);
    assert_names(&e, "disturbance.terms[1].std", "-1");
    let none = DisturbanceConfig::None;
    assert_names(
        &build(&p, &none, &SimConfig::rk4(0), 1e-4),
        "sim.substeps",
        "0",
    );
    let misplaced = SimConfig {
        rtol: Some(1e-6),
        ..SimConfig::default()
    };
    let e = build(&p, &none, &misplaced, 1e-4);
    assert_names(&e, "sim.rtol", "0.000001");
    assert!(e.to_string().contains("dopri"));
    let misplaced = SimConfig {
        integrator: IntegratorKind::Dopri,
        substeps: Some(10),
        ..SimConfig::default()
    };
    assert_names(&build(&p, &none, &misplaced, 1e-4), "sim.substeps", "10");
    let h_min = SimConfig {
        h_min: Some(1e-3),
        ..SimConfig::dopri(1e-8, 1e-10)
    };
    assert_names(&build(&p, &none, &h_min, 1e-4), "sim.h_min", "0.001");
    assert_names(
        &build(&p, &none, &SimConfig::dopri(0.0, 1e-10), 1e-4),
        "sim.rtol",
        "0",
    );
    assert_names(
        &build(&p, &none, &SimConfig::default(), 0.0),
        "sample_time",
        "0",
    );
    assert_names(
        &build(&p, &none, &SimConfig::default(), f64::NAN),
        "sample_time",
        "NaN",
    );
}

#[test]
fn reference_sensor_actuator_errors_name_the_parameter() {
    let e = ReferenceConfig::Triangle(TriangleParams {
        reversal: 0.6,
        ..TriangleParams::default()
    })
    .build()
    .expect_err("reversal > period / 2");
    assert_names(&e, "reversal", "0.6");
    assert!(e.to_string().contains("period / 2"));
    let e = ReferenceConfig::Triangle(TriangleParams {
        ramp_in: -1.0,
        ..TriangleParams::default()
    })
    .build()
    .expect_err("negative ramp");
    assert_names(&e, "ramp_in", "-1");
    let e = Sensor::new(
        &SensorParams {
            noise_std: -1.0,
            ..SensorParams::default()
        },
        &RandomStreams::new(0),
    )
    .expect_err("negative std");
    assert_names(&e, "sensor.noise_std", "-1");
    let e = Actuator::new(&ActuatorParams {
        u_min: Some(1.0),
        u_max: Some(-1.0),
        ..ActuatorParams::default()
    })
    .expect_err("u_max below u_min");
    assert_names(&e, "actuator.u_max", "-1");
    let e = Actuator::new(&ActuatorParams {
        dead_zone: f64::NAN,
        ..ActuatorParams::default()
    })
    .expect_err("NaN dead zone");
    assert_names(&e, "actuator.dead_zone", "NaN");
}

#[test]
fn non_finite_input_is_an_error_and_leaves_the_state() {
    let mut sim = Simulator::new(
        &PlantParams::default(),
        &DisturbanceConfig::None,
        &SimConfig::default(),
        1e-4,
        &RandomStreams::new(0),
    )
    .expect("valid");
    sim.step(0.1).expect("finite");
    let before = sim.state();
    for u in [f64::NAN, f64::INFINITY] {
        match sim.step(u) {
            Err(SimError::NonFiniteInput { t, .. }) => assert_eq!(t, before.t),
            other => panic!("expected NonFiniteInput, got {other:?}"),
        }
        assert_eq!(sim.state(), before);
    }
    // A state that overflows is reported, not returned (b0 u overflows at u = 1e306 V).
    let mut sim = Simulator::new(
        &PlantParams::default(),
        &DisturbanceConfig::None,
        &SimConfig::default(),
        1e-4,
        &RandomStreams::new(0),
    )
    .expect("valid");
    sim.step(1e300).expect("large but finite");
    let before = sim.state();
    let err = sim.step(1e306).expect_err("overflows");
    assert!(matches!(err, SimError::NonFiniteState { .. }), "{err}");
    assert_eq!(sim.state(), before, "the last finite state is kept");
}

/// `SimConfig::resolved` states every default of its integrator and builds the same integrator.
#[test]
fn resolved_sim_config_states_its_defaults() {
    use usm_plant::{IntegratorKind, SimConfig};
    let rk4 = SimConfig::default().resolved(1e-4);
    assert_eq!((rk4.substeps, rk4.max_speed), (Some(10), Some(10.0)));
    assert_eq!((rk4.rtol, rk4.atol, rk4.h_min), (None, None, None));
    assert_eq!(rk4.build(1e-4), SimConfig::default().build(1e-4));

    let dopri = SimConfig {
        integrator: IntegratorKind::Dopri,
        ..SimConfig::default()
    };
    let resolved = dopri.resolved(1e-4);
    assert_eq!(resolved.rtol, Some(1e-8));
    assert_eq!(resolved.atol, Some(1e-10));
    assert_eq!(resolved.h_min, Some(1e-4 * 1e-3));
    assert_eq!(resolved.substeps, None);
    assert_eq!(resolved.build(1e-4), dopri.build(1e-4));
}
