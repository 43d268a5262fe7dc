//! Sine and multi-sine references.

use core::f64::consts::TAU;

use super::{RefSample, Reference};
use crate::error::{ConfigError, finite, non_negative};

/// A sine reference (`kind = "sine"`); every field optional, defaults to the paper's
/// `x_d = sin(2 pi t)` mm.
///
/// ```toml
/// [reference]
/// kind = "sine"
/// amplitude = 1.0
/// frequency = 1.0
/// phase = 0.0
/// offset = 0.0
/// ramp_in = 0.0
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct SineParams {
    /// Amplitude `A` (mm), finite; default 1.
    pub amplitude: f64,
    /// Frequency `f` (Hz), finite and `>= 0`; default 1.
    pub frequency: f64,
    /// Phase `phi` (rad), finite; default 0.
    pub phase: f64,
    /// Offset `c` (mm), finite; default 0.
    pub offset: f64,
    /// Ramp-in duration (s), finite and `>= 0`; default 0 (none). See [`super::RampIn`].
    pub ramp_in: f64,
}

impl Default for SineParams {
    fn default() -> Self {
        Self {
            amplitude: 1.0,
            frequency: 1.0,
            phase: 0.0,
            offset: 0.0,
            ramp_in: 0.0,
        }
    }
}

impl SineParams {
    /// Validates and builds the sine (without its ramp-in).
    pub fn build(&self) -> Result<Sine, ConfigError> {
        Ok(Sine {
            amplitude: finite("amplitude", self.amplitude)?,
            omega: TAU * non_negative("frequency", self.frequency)?,
            phase: finite("phase", self.phase)?,
            offset: finite("offset", self.offset)?,
        })
    }
}

/// `x_d = c + A sin(omega t + phi)`, `x_d' = A omega cos(.)`, `x_d'' = -A omega^2 sin(.)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sine {
    /// Amplitude `A` (mm).
    pub amplitude: f64,
    /// Angular frequency `omega = 2 pi f` (rad/s).
    pub omega: f64,
    /// Phase `phi` (rad).
    pub phase: f64,
    /// Offset `c` (mm).
    pub offset: f64,
}

impl Reference for Sine {
    fn sample(&self, t: f64) -> RefSample {
        let (s, c) = (self.omega * t + self.phase).sin_cos();
        let aw = self.amplitude * self.omega;
        RefSample {
            x: self.offset + self.amplitude * s,
            v: aw * c,
            a: -aw * self.omega * s,
        }
    }
}

/// One component of a multi-sine.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct SineComponent {
    /// Amplitude (mm), finite.
    pub amplitude: f64,
    /// Frequency (Hz), finite and `>= 0`.
    pub frequency: f64,
    /// Phase (rad), finite; default 0.
    #[cfg_attr(feature = "serde", serde(default))]
    pub phase: f64,
}

/// A multi-sine reference (`kind = "multi-sine"`): `x_d = c + sum_k A_k sin(2 pi f_k t + phi_k)`.
///
/// ```toml
/// [reference]
/// kind = "multi-sine"
/// offset = 0.0
/// ramp_in = 0.2
///
/// [[reference.components]]
/// amplitude = 1.0
/// frequency = 1.0
///
/// [[reference.components]]
/// amplitude = 0.2
/// frequency = 7.0
/// phase = 0.5
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct MultiSineParams {
    /// The components; default none (then `x_d = offset`).
    pub components: Vec<SineComponent>,
    /// Offset `c` (mm), finite; default 0.
    pub offset: f64,
    /// Ramp-in duration (s), finite and `>= 0`; default 0 (none).
    pub ramp_in: f64,
}

impl MultiSineParams {
    /// Validates (errors name `components[k].frequency`) and builds the multi-sine.
    pub fn build(&self) -> Result<MultiSine, ConfigError> {
        let mut components = Vec::with_capacity(self.components.len());
        for (k, c) in self.components.iter().enumerate() {
            let s = SineParams {
                amplitude: c.amplitude,
                frequency: c.frequency,
                phase: c.phase,
                offset: 0.0,
                ramp_in: 0.0,
            }
            .build()
            .map_err(|e| e.within(&format!("components[{k}]")))?;
            components.push(s);
        }
        Ok(MultiSine {
            components,
            offset: finite("offset", self.offset)?,
        })
    }
}

/// `x_d = c + sum_k A_k sin(omega_k t + phi_k)`, derivatives term by term.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiSine {
    /// The components (each with offset 0).
    pub components: Vec<Sine>,
    /// Offset `c` (mm).
    pub offset: f64,
}

impl Reference for MultiSine {
    fn sample(&self, t: f64) -> RefSample {
        let mut out = RefSample {
            x: self.offset,
            v: 0.0,
            a: 0.0,
        };
        for c in &self.components {
            let s = c.sample(t);
            out.x += s.x;
            out.v += s.v;
            out.a += s.a;
        }
        out
    }
}
