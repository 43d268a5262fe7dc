//! Integral sliding mode control with jump-basis neural-network friction compensation (ISMC-NN)
//! for a piezoelectric ultrasonic motor, after Ming et al., "Composite Integral Sliding Mode
//! Control with Neural Network-based Friction Compensation for A Piezoelectric Ultrasonic Motor".
//!
//! The plant is eq. (1), `x'' = -a1 x' - a0 x + b0 u + F(x') + d` (x in mm, t in s, u in V).
//! The controller is
//!
//! - the jump basis `Phi(v)` of eq. (3), [`JumpBasis`]: `F_NN = W.Phi` estimates the friction
//!   magnitude, and `sign(v)` gives its jump at rest;
//! - the integral sliding surface and virtual control of eq. (7)-(12), [`SlidingVariables`];
//! - the backstepping law of eq. (22) with the controller's own nominal model, [`BacksteppingLaw`];
//! - the adaptive laws of eq. (20), (21) and (25) (as corrected: `W' = L Phi sign(v) theta -
//!   Lambda W`, `km' = gamma |theta|`);
//!
//! made a discrete controller at sample time `Ts` with zero-order hold, output limits with
//! anti-windup, a boundary layer, a bounded and leaky `km`, an adaptation dead zone and rest
//! freeze, measured or estimated velocity, and a defined safe output on non-finite input (all off
//! or neutral by default, so the defaults are the paper's law). [`IsmcNn`] is the controller;
//! [`IsmcNnConfig::without_network`] is the paper's ISMC baseline, and [`Pid`] a PID baseline.
//! All implement [`Controller`], so one runner drives any of them. Beyond the paper,
//! [`CompositeIsmcNn`] adds an optional composite adaptation law ([`composite`]) that makes the
//! weights converge to the friction curve where the data excite them.
//!
//! Settings are apart from state: a `*Config` holds physical parameters, `build()` validates them
//! once (a [`ConfigError`] names the parameter at fault) and precomputes the coefficients, and
//! [`Controller::step`] takes the settings by reference and the state by `&mut`.
//!
//! `no_std`, no allocation, generic over `f32` and `f64` ([`Real`]), the node count a const
//! generic. Features: `std` (nothing but linking std), `serde` (derives on every settings type).
//!
//! # A firmware loop
//!
//! ```
//! use ismc_nn::{Controller, IsmcNnConfig, Measurement, Reference};
//!
//! # struct Board { t: f32, x: f32, v: f32 }
//! # impl Board {
//! #     fn read_encoder_mm(&mut self) -> f32 { self.x }
//! #     fn read_velocity_mm_s(&mut self) -> f32 { self.v }
//! #     fn write_drive_volts(&mut self, u: f32) {
//! #         // A crude stand-in for the motor: one Euler step of eq. (26).
//! #         let a = -202.0 * self.v - 248.4 * self.x + 4940.0 * u;
//! #         self.x += 1e-4 * self.v;
//! #         self.v += 1e-4 * a;
//! #         self.t += 1e-4;
//! #     }
//! #     fn wait_for_tick(&mut self) {}
//! # }
//! # let mut board = Board { t: 0.0, x: 0.0, v: 0.0 };
//! // Once, at start-up: the paper's gains, limited to the amplifier's +/-10 V, in f32.
//! let mut config = IsmcNnConfig::<f32, 3>::paper();
//! config.u_min = Some(-10.0);
//! config.u_max = Some(10.0);
//! config.km_max = Some(50.0);
//! let controller = config.build().expect("the settings are valid");
//! let mut state = controller.initial_state();
//!
//! // Every Ts = 100 us, from the timer interrupt:
//! for k in 0..2000 {
//!     board.wait_for_tick();
//!     let t = k as f32 * controller.sample_time();
//!     let w = core::f32::consts::TAU; // x_d = sin(2 pi t) mm
//!     let reference = Reference { x: (w * t).sin(), v: w * (w * t).cos(), a: -w * w * (w * t).sin() };
//!     let measurement = Measurement::full(board.read_encoder_mm(), board.read_velocity_mm_s());
//!     let out = controller.step(&mut state, &reference, &measurement);
//!     board.write_drive_volts(out.u);
//!     if out.flags.is_fault() {
//!         // A sensor returned garbage: u is the safe value and the state did not move.
//!     }
//! }
//! assert!((board.x - (core::f32::consts::TAU * board.t).sin()).abs() < 1e-2);
//! ```
#![cfg_attr(not(any(test, feature = "std")), no_std)]

mod adaptation;
pub mod basis;
pub mod composite;
pub mod controller;
pub mod eigen;
pub mod error;
pub mod ismc_nn;
pub mod law;
pub mod limits;
pub mod pid;
pub mod real;
#[cfg(feature = "serde")]
mod serde_defaults;
pub mod sliding;
pub mod velocity;

pub use basis::JumpBasis;
pub use composite::{
    CompositeConfig, CompositeForm, CompositeIsmcNn, CompositeIsmcNnOutput, CompositeIsmcNnState,
    CompositeLaw, CompositeMemory, CompositeTelemetry, GateShape, ModelErrorMemory, ResidualSource,
};
pub use controller::{Controller, Flags, Measurement, Reference, Telemetry};
pub use eigen::lambda_min;
pub use error::{ConfigError, Number, Problem};
pub use ismc_nn::{IsmcNn, IsmcNnConfig, IsmcNnOutput, IsmcNnState};
pub use law::{BacksteppingLaw, LawTerms, NominalModel};
pub use limits::FaultAction;
pub use nalgebra::SVector;
pub use pid::{Pid, PidConfig, PidOutput, PidState};
pub use real::{Real, sat, sign};
pub use sliding::{SlidingVariables, SurfaceGains};
pub use velocity::{
    Differentiator, DifferentiatorState, FrictionVelocity, LowPass, VelocitySource,
};
