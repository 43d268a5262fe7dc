//! Simulator of the piezoelectric ultrasonic motor of eq. (1) of the paper,
//!
//! ```text
//! x'' = -a1 x' - a0 x + b0 u + F(x', ...) + d(t)
//! ```
//!
//! with its friction models ([`friction`]: none, eq. (2) Stribeck in both sign conventions,
//! Karnopp stick-slip, LuGre), disturbances ([`disturbance`]), reference trajectories with
//! exact derivatives ([`mod@reference`]), a discrete sensor ([`Sensor`]) and actuator
//! ([`Actuator`]), and integrators ([`integrate`]: fixed-step RK4, adaptive Dormand-Prince
//! 5(4)). It knows nothing of the controller.
//!
//! Units throughout: position mm, velocity mm/s, time s, control `u` V; friction `F` and
//! disturbance `d` are accelerations in mm/s^2 (eq. (1) adds them to `x''`). All `f64`.
//!
//! Every random number of a run comes from one seed ([`RandomStreams`], ChaCha8), split into
//! fixed sub-streams per consumer, so a seed reproduces a run bit for bit. Nothing is global.
//!
//! Each configuration type (`*Params`, `*Config`) mirrors a scenario-file section of docs/design.md
//! §4 and, with the `serde` feature, deserializes from it (unknown keys are errors). Each
//! validates into a runtime type with a [`ConfigError`] that names the parameter.
//!
//! # Example: a PD loop on the paper's plant with Stribeck friction
//! ```
//! use usm_plant::{
//!     Actuator, ActuatorParams, DisturbanceConfig, FrictionConfig, PlantParams, RandomStreams,
//!     Reference, ReferenceConfig, Sensor, SensorParams, SimConfig, Simulator, StribeckParams,
//! };
//!
//! let streams = RandomStreams::new(1);
//! let plant = PlantParams {
//!     friction: FrictionConfig::Stribeck(StribeckParams::default()),
//!     ..PlantParams::default()
//! };
//! let ts = 1e-4;
//! let mut sim = Simulator::new(&plant, &DisturbanceConfig::None, &SimConfig::default(), ts, &streams)?;
//! let reference = ReferenceConfig::default().build()?; // x_d = sin(2 pi t) mm
//! let mut sensor = Sensor::new(&SensorParams::default(), &streams)?;
//! let mut actuator = Actuator::new(&ActuatorParams { u_min: Some(-10.0), u_max: Some(10.0), ..Default::default() })?;
//!
//! let mut e_max: f64 = 0.0;
//! for k in 0..5_000 {
//!     let t = sim.time();
//!     let s = sim.state();
//!     let m = sensor.measure(s.x, s.v);
//!     let r = reference.sample(t);
//!     // PD with model feed-forward: b0 u = x_d'' + a1 x_d' + a0 x_d + kp e + kd e'
//!     let (e, de) = (r.x - m.x, r.v - m.v.unwrap_or(0.0));
//!     let u_cmd = (r.a + 202.0 * r.v + 248.4 * r.x + 4e4 * e + 300.0 * de) / 4940.0;
//!     let u = actuator.apply(u_cmd).u;
//!     let report = sim.step(u)?;
//!     if k > 2_000 {
//!         e_max = e_max.max(e.abs());
//!     }
//!     assert!(report.friction.abs() <= 2.1); // |F| <= alpha0 + alpha1
//! }
//! assert!(e_max < 1e-3, "e_max = {e_max} mm");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod actuator;
pub mod delay;
pub mod disturbance;
pub mod error;
pub mod faults;
pub mod friction;
pub mod integrate;
pub mod measurement;
pub mod plant;
pub mod reference;
pub mod rng;
pub mod sensor;
#[cfg(feature = "serde")]
pub mod serde_table;
#[cfg(feature = "serde")]
pub mod serde_tagged;
pub mod sim;

pub use actuator::{Actuation, Actuator, ActuatorParams};
pub use disturbance::{
    BandLimitedNoise, ConstantDisturbance, Disturbance, DisturbanceConfig, NoiseDisturbance,
    SineDisturbance, StepDisturbance, SumDisturbance,
};
pub use error::{ConfigError, SimError};
pub use faults::{
    ActuatorFaultEvents, ActuatorFaultInjector, ActuatorFaults, Dropouts, Interval,
    SensorFaultEvents, SensorFaultInjector, SensorFaults, Spikes, StuckOutput,
};
pub use friction::{
    Friction, FrictionConfig, FrictionEval, FrictionModel, FrictionSign, Karnopp, KarnoppParams,
    LuGre, LuGreParams, NoFriction, Stribeck, StribeckCurve, StribeckParams,
};
pub use integrate::{DormandPrince, Integrator, IntegratorKind, IntegratorStats, Rk4, SimConfig};
pub use plant::{LinearPlant, PlantParams};
pub use reference::{
    MAX_CSV_BYTES, MAX_CSV_SAMPLES, RefSample, Reference, ReferenceConfig, Trajectory,
};
pub use rng::{RandomStreams, StreamId};
pub use sensor::{Measurement, Sensor, SensorParams};
pub use sim::{Forces, PlantState, Simulator, Specialised, StepReport};
