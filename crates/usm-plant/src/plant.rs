//! The linear part of eq. (1): `x'' = -a1 x' - a0 x + b0 u + F + d`.

use crate::error::{ConfigError, finite};
use crate::friction::FrictionConfig;

/// Plant parameters of eq. (1), `[plant]`, with its friction `[plant.friction]`.
///
/// Every field is optional and defaults to the nominal values of eq. (26): `a1 = 202` (1/s),
/// `a0 = 248.4` (1/s^2), `b0 = 4940` (mm/s^2 per V), starting at rest at `x0 = v0 = 0`, with
/// no friction (pick one with `model`).
///
/// ```toml
/// [plant]
/// a1 = 202.0
/// a0 = 248.4
/// b0 = 4940.0
/// x0 = 0.0
/// v0 = 0.0
///
/// [plant.friction]
/// model = "stribeck"
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct PlantParams {
    /// Damping coefficient `a1` of eq. (1) (1/s), finite; eq. (26): 202.
    pub a1: f64,
    /// Stiffness coefficient `a0` of eq. (1) (1/s^2), finite; eq. (26): 248.4.
    pub a0: f64,
    /// Input gain `b0` of eq. (1) (mm/s^2 per V), finite and non-zero; eq. (26): 4940.
    pub b0: f64,
    /// Initial position `x(0)` (mm), finite; default 0.
    pub x0: f64,
    /// Initial velocity `x'(0)` (mm/s), finite; default 0.
    pub v0: f64,
    /// The friction `F` of eq. (1); default none.
    pub friction: FrictionConfig,
}

impl Default for PlantParams {
    fn default() -> Self {
        Self {
            a1: 202.0,
            a0: 248.4,
            b0: 4940.0,
            x0: 0.0,
            v0: 0.0,
            friction: FrictionConfig::None,
        }
    }
}

impl PlantParams {
    /// Validates every field (the friction's errors come as `friction.<param>`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        LinearPlant::new(self)?;
        self.friction.validate().map_err(|e| e.within("friction"))
    }
}

/// The validated linear part of eq. (1): coefficients and initial state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearPlant {
    /// `a1` (1/s).
    pub a1: f64,
    /// `a0` (1/s^2).
    pub a0: f64,
    /// `b0` (mm/s^2 per V), non-zero.
    pub b0: f64,
    /// `x(0)` (mm).
    pub x0: f64,
    /// `x'(0)` (mm/s).
    pub v0: f64,
}

impl LinearPlant {
    /// Validates the coefficients (finite; `b0 != 0`) and the initial state (finite).
    pub fn new(p: &PlantParams) -> Result<Self, ConfigError> {
        let b0 = finite("b0", p.b0)?;
        if b0 == 0.0 {
            return Err(ConfigError::invalid("b0", b0, "a finite non-zero number"));
        }
        Ok(Self {
            a1: finite("a1", p.a1)?,
            a0: finite("a0", p.a0)?,
            b0,
            x0: finite("x0", p.x0)?,
            v0: finite("v0", p.v0)?,
        })
    }

    /// Sum of the non-friction terms of eq. (1)'s right-hand side (mm/s^2):
    /// `f_ext = -a1 v - a0 x + b0 u + d`.
    #[inline]
    pub fn external(&self, x: f64, v: f64, u: f64, d: f64) -> f64 {
        // f_ext = -a1 x' - a0 x + b0 u + d
        -self.a1 * v - self.a0 * x + self.b0 * u + d
    }

    /// The largest magnitude (1/s) of the poles of `s^2 + a1 s + a0`.
    pub fn pole_magnitude(&self) -> f64 {
        let disc = self.a1 * self.a1 - 4.0 * self.a0;
        if disc >= 0.0 {
            // real poles (-a1 -+ sqrt(disc)) / 2; the larger in magnitude
            (self.a1.abs() + disc.sqrt()) / 2.0
        } else {
            // complex pair, |p|^2 = a0
            self.a0.abs().sqrt()
        }
    }
}
