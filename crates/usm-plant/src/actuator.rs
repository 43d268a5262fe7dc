//! The actuator (amplifier) between the controller and eq. (1)'s `u`, applied once per sample.

use crate::delay::DelayLine;
use crate::error::{ConfigError, finite, non_negative};
use crate::faults::ActuatorFaults;

/// Actuator parameters, `[actuator]`; every field optional. The defaults are an ideal
/// actuator (no limits, no delay, no dead zone).
///
/// ```toml
/// [actuator]
/// u_min = -10.0   # V
/// u_max = 10.0    # V
/// delay = 0       # samples
/// dead_zone = 0.0 # V
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct ActuatorParams {
    /// Lower output limit (V), finite; absent = unlimited.
    pub u_min: Option<f64>,
    /// Upper output limit (V), finite and `> u_min`; absent = unlimited.
    pub u_max: Option<f64>,
    /// Transport delay (controller samples); default 0.
    pub delay: usize,
    /// Half-width of the dead zone (V), finite and `>= 0`; default 0.
    pub dead_zone: f64,
    /// `[actuator.faults]`: an output stuck at a voltage, a dead actuator; default none.
    /// Checked and applied by [`ActuatorFaults::build`], which needs the run's sample time
    /// and length.
    #[cfg_attr(
        feature = "serde",
        serde(
            skip_serializing_if = "ActuatorFaults::is_none",
            deserialize_with = "crate::serde_table::table"
        )
    )]
    pub faults: ActuatorFaults,
}

impl ActuatorParams {
    /// Validates every field, naming it relative to `[actuator]`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::delay::check_delay("delay", self.delay)?;
        if let Some(lo) = self.u_min {
            finite("u_min", lo)?;
        }
        if let Some(hi) = self.u_max {
            finite("u_max", hi)?;
            if let Some(lo) = self.u_min
                && hi <= lo
            {
                return Err(ConfigError::invalid(
                    "u_max",
                    hi,
                    format!("a limit above u_min = {lo}"),
                ));
            }
        }
        non_negative("dead_zone", self.dead_zone)?;
        Ok(())
    }
}

/// What the actuator did with one command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// The voltage applied to the plant on this sample (V), after the delay.
    pub u: f64,
    /// This sample's command after the dead zone and the limits, before the delay (V).
    pub u_limited: f64,
    /// Whether this sample's command was clipped by a limit (for anti-windup).
    pub saturated: bool,
    /// Whether the command was NaN or infinite (then it was replaced by 0 V).
    pub non_finite: bool,
}

/// The actuator, applied once per controller sample:
///
/// ```text
/// u_dz = 0 if |u_c| <= w, else u_c - w sign(u_c)     (dead zone of half-width w, continuous)
/// u_l  = clamp(u_dz, u_min, u_max)                    (saturation)
/// u[k] = u_l[k - n]                                   (delay of n samples, 0 V before the start)
/// ```
///
/// A NaN or infinite command is taken as 0 V and flagged.
#[derive(Debug, Clone)]
pub struct Actuator {
    u_min: f64,
    u_max: f64,
    dead_zone: f64,
    delay: DelayLine<f64>,
}

impl Actuator {
    /// Validates `params` (errors name `actuator.<param>`) and builds the actuator.
    pub fn new(params: &ActuatorParams) -> Result<Self, ConfigError> {
        params.validate().map_err(|e| e.within("actuator"))?;
        Ok(Self {
            u_min: params.u_min.unwrap_or(f64::NEG_INFINITY),
            u_max: params.u_max.unwrap_or(f64::INFINITY),
            dead_zone: params.dead_zone,
            delay: DelayLine::new(params.delay, Some(0.0)),
        })
    }

    /// The limits `(u_min, u_max)` (V), infinite where unlimited.
    pub fn limits(&self) -> (f64, f64) {
        (self.u_min, self.u_max)
    }

    /// Applies one command `u_cmd` (V).
    pub fn apply(&mut self, u_cmd: f64) -> Actuation {
        let non_finite = !u_cmd.is_finite();
        let u_c = if non_finite { 0.0 } else { u_cmd };
        // dead zone: u_dz = u_c - w sign(u_c) outside |u_c| <= w
        let u_dz = if u_c.abs() <= self.dead_zone {
            0.0
        } else {
            u_c - self.dead_zone * u_c.signum()
        };
        // saturation
        let u_l = u_dz.clamp(self.u_min, self.u_max);
        let saturated = u_l != u_dz;
        Actuation {
            u: self.delay.push(u_l),
            u_limited: u_l,
            saturated,
            non_finite,
        }
    }
}
