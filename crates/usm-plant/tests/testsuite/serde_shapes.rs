//! Scenario-file shapes (feature `serde`): every section deserializes from TOML and JSON,
//! unknown keys are errors, and values round-trip.
#![cfg(feature = "serde")]

use serde::{Deserialize, Serialize};
use usm_plant::reference::{CsvParams, PointToPointParams};
use usm_plant::{
    ActuatorParams, DisturbanceConfig, FrictionConfig, FrictionSign, IntegratorKind, PlantParams,
    RandomStreams, ReferenceConfig, SensorParams, SimConfig, Simulator,
};

/// The sections a scenario file holds (docs/design.md §4), as a runner would declare them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Scenario {
    name: String,
    duration: f64,
    seed: u64,
    #[serde(default)]
    plant: PlantParams,
    #[serde(default)]
    disturbance: DisturbanceConfig,
    #[serde(default)]
    reference: ReferenceConfig,
    #[serde(default)]
    sensor: SensorParams,
    #[serde(default)]
    actuator: ActuatorParams,
    #[serde(default)]
    sim: SimConfig,
}

const FULL: &str = r#"
name = "paper"
duration = 5.0
seed = 42

[plant]
a1 = 202.0
a0 = 248.4
b0 = 4940.0
x0 = 0.0
v0 = 0.0

[plant.friction]
model = "stribeck"
sign = "opposing"
alpha0 = 1.0
alpha1 = 1.1
alpha2 = 0.5
beta1 = 20.0
beta2 = 1.5

[disturbance]
kind = "sum"

[[disturbance.terms]]
kind = "sine"
amplitude = 2.0
frequency = 5.0

[[disturbance.terms]]
kind = "noise"
std = 0.5
bandwidth = 50.0

[reference]
kind = "sine"
amplitude = 1.0
frequency = 1.0
phase = 0.0
offset = 0.0
ramp_in = 0.0

[sensor]
resolution = 1e-4
noise_std = 2e-5
delay = 1
measure_velocity = true
velocity_noise_std = 0.0

[actuator]
u_min = -10.0
u_max = 10.0
delay = 0
dead_zone = 0.0

[sim]
integrator = "rk4"
substeps = 10
max_speed = 10.0
"#;

#[test]
fn a_full_scenario_deserializes_and_builds() {
    let s: Scenario = toml::from_str(FULL).expect("valid TOML scenario");
    assert_eq!(
        s.plant,
        PlantParams {
            friction: s.plant.friction.clone(),
            ..PlantParams::default()
        }
    );
    match &s.plant.friction {
        FrictionConfig::Stribeck(p) => assert_eq!(p.sign, FrictionSign::Opposing),
        other => panic!("{other:?}"),
    }
    match &s.disturbance {
        DisturbanceConfig::Sum(sum) => assert_eq!(sum.terms.len(), 2),
        other => panic!("{other:?}"),
    }
    assert_eq!(s.actuator.u_max, Some(10.0));
    assert_eq!(s.sim.substeps, Some(10));
    let streams = RandomStreams::new(s.seed);
    Simulator::new(&s.plant, &s.disturbance, &s.sim, 1e-4, &streams).expect("builds");
    s.reference.build().expect("builds");
    // JSON: the same schema
    let json = serde_json::to_string(&s).expect("serializes");
    let back: Scenario = serde_json::from_str(&json).expect("round-trips");
    assert_eq!(back, s);
    let toml_again = toml::to_string(&s).expect("serializes to TOML");
    assert_eq!(
        toml::from_str::<Scenario>(&toml_again).expect("round-trips"),
        s
    );
}

#[test]
fn every_section_is_optional() {
    let s: Scenario = toml::from_str("name = \"x\"\nduration = 1.0\nseed = 0\n").expect("valid");
    assert_eq!(s.plant, PlantParams::default());
    assert_eq!(s.plant.friction, FrictionConfig::None);
    assert_eq!(s.disturbance, DisturbanceConfig::None);
    assert_eq!(s.reference, ReferenceConfig::default());
    assert_eq!(s.sim.integrator, IntegratorKind::Rk4);
    assert!(s.sensor.measure_velocity);
}

fn section<T: for<'de> Deserialize<'de>>(text: &str) -> Result<T, String> {
    toml::from_str::<T>(text).map_err(|e| e.to_string())
}

#[test]
fn each_friction_model_parses() {
    let none: FrictionConfig = section("model = \"none\"").expect("none");
    assert_eq!(none, FrictionConfig::None);
    let paper: FrictionConfig =
        section("model = \"stribeck\"\nsign = \"paper\"").expect("stribeck");
    assert!(
        matches!(paper, FrictionConfig::Stribeck(ref p) if p.sign == FrictionSign::Paper && p.beta1 == 20.0)
    );
    let k: FrictionConfig = section(
        "model = \"karnopp\"\nalpha0 = 1.0\nalpha1 = 1.1\nalpha2 = 0.5\nv_stick = 1e-3\nstick_rate = 1e4",
    )
    .expect("karnopp");
    assert!(matches!(k, FrictionConfig::Karnopp(ref p) if p.v_stick == 1e-3));
    let l: FrictionConfig =
        section("model = \"lugre\"\nsigma0 = 1e5\nsigma1 = 300.0\nsigma2 = 0.0").expect("lugre");
    assert!(matches!(l, FrictionConfig::Lugre(ref p) if p.sigma0 == 1e5 && p.alpha0 == 1.0));
}

#[test]
fn each_disturbance_parses() {
    for text in [
        "kind = \"none\"",
        "kind = \"constant\"\nvalue = 0.5",
        "kind = \"sine\"\namplitude = 2.0\nfrequency = 5.0\nphase = 0.1",
        "kind = \"step\"\ntime = 0.5\nvalue = 3.0",
        "kind = \"noise\"\nstd = 0.5\nbandwidth = 50.0",
        "kind = \"sum\"\n[[terms]]\nkind = \"constant\"\nvalue = 1.0\n[[terms]]\nkind = \"step\"\ntime = 1.0\nvalue = -1.0",
    ] {
        let d: DisturbanceConfig = section(text).unwrap_or_else(|e| panic!("{text}: {e}"));
        d.validate().expect("valid");
    }
}

#[test]
fn each_reference_parses() {
    for text in [
        "kind = \"sine\"\namplitude = 1.0\nfrequency = 1.0\nphase = 0.0\noffset = 0.0\nramp_in = 0.2",
        "kind = \"multi-sine\"\noffset = 0.0\nramp_in = 0.2\n[[components]]\namplitude = 1.0\nfrequency = 1.0\n[[components]]\namplitude = 0.2\nfrequency = 7.0\nphase = 0.5",
        "kind = \"triangle\"\namplitude = 1.0\nperiod = 1.0\nreversal = 0.1\noffset = 0.0",
        "kind = \"point-to-point\"\nstart = 0.0\ntarget = 1.0\nt_start = 0.1\nv_max = 5.0\na_max = 100.0\nj_max = 10000.0",
    ] {
        let r: ReferenceConfig = section(text).unwrap_or_else(|e| panic!("{text}: {e}"));
        r.build().expect("valid");
    }
    let p2p: ReferenceConfig =
        section("kind = \"point-to-point\"\ntarget = 2.0").expect("defaults");
    assert_eq!(
        p2p,
        ReferenceConfig::PointToPoint(PointToPointParams {
            target: 2.0,
            ..PointToPointParams::default()
        })
    );
    let csv: ReferenceConfig = section("kind = \"csv\"\npath = \"scan.csv\"").expect("csv");
    assert_eq!(
        csv,
        ReferenceConfig::Csv(CsvParams {
            path: "scan.csv".to_string(),
            ramp_in: 0.0
        })
    );
}

#[test]
fn sim_sections_parse() {
    let s: SimConfig =
        section("integrator = \"dopri\"\nrtol = 1e-8\natol = 1e-10\nh_min = 1e-7").expect("dopri");
    assert_eq!(s.integrator, IntegratorKind::Dopri);
    s.build(1e-4).expect("valid");
    let s: SimConfig = section("substeps = 20").expect("rk4 by default");
    assert_eq!((s.integrator, s.substeps), (IntegratorKind::Rk4, Some(20)));
}

#[test]
fn unknown_keys_are_errors() {
    for (text, key) in [
        ("model = \"stribeck\"\nalpah0 = 1.0", "alpah0"),
        ("model = \"lugre\"\nsigma3 = 1.0", "sigma3"),
        ("model = \"coulomb\"", "coulomb"),
    ] {
        let e = section::<FrictionConfig>(text).expect_err(text);
        assert!(e.contains(key), "{text}: {e}");
    }
    let e = section::<DisturbanceConfig>(
        "kind = \"sine\"\namplitude = 1.0\nfrequency = 1.0\noffest = 2.0",
    )
    .expect_err("typo");
    assert!(e.contains("offest"), "{e}");
    let e = section::<ReferenceConfig>("kind = \"sine\"\nfreq = 1.0").expect_err("typo");
    assert!(e.contains("freq"), "{e}");
    let e = section::<SensorParams>("noise = 1.0").expect_err("typo");
    assert!(e.contains("noise"), "{e}");
    let e = section::<ActuatorParams>("umax = 1.0").expect_err("typo");
    assert!(e.contains("umax"), "{e}");
    let e = section::<SimConfig>("integrator = \"euler\"").expect_err("unknown integrator");
    assert!(e.contains("euler"), "{e}");
    let e = section::<PlantParams>("b1 = 1.0").expect_err("typo");
    assert!(e.contains("b1"), "{e}");
    let e = section::<Scenario>(&format!("{FULL}\n[controler]\nk1 = 1.0\n")).expect_err("typo");
    assert!(e.contains("controler"), "{e}");
}
