//! Output limits on `u`, and what a step does when an input is not a number.

use crate::controller::Flags;
use crate::error::{ConfigError, Problem, check};
use crate::real::{Real, c, to_f64};

/// Which limit, if any, the unlimited control crossed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Saturation {
    /// Inside the limits.
    None,
    /// Below `u_min`: `u` was raised to it.
    Low,
    /// Above `u_max`: `u` was lowered to it.
    High,
}

impl Saturation {
    /// The flags that name this saturation.
    #[inline]
    pub(crate) fn flags(self) -> Flags {
        match self {
            Saturation::None => Flags::empty(),
            Saturation::Low => Flags::SATURATED_LOW,
            Saturation::High => Flags::SATURATED_HIGH,
        }
    }
}

/// Validated limits, infinite where unbounded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Clamp<T> {
    lo: T,
    hi: T,
}

impl<T: Real> Clamp<T> {
    /// The limits `[u_min, u_max]` (V), infinite where `None`, after checking that each is finite
    /// and `u_min < u_max`.
    pub(crate) fn new(u_min: Option<T>, u_max: Option<T>) -> Result<Self, ConfigError> {
        let inf = c::<T>(f64::INFINITY);
        let lo = match u_min {
            Some(lo) => check::finite("u_min", lo)?,
            None => -inf,
        };
        let hi = match u_max {
            Some(hi) => check::finite("u_max", hi)?,
            None => inf,
        };
        if hi <= lo {
            return Err(ConfigError::new(
                "u_max",
                to_f64(hi),
                Problem::NotAbove {
                    other: "u_min",
                    bound: to_f64(lo),
                },
            ));
        }
        Ok(Self { lo, hi })
    }

    /// `u` inside the limits, and which limit it crossed.
    #[inline]
    pub(crate) fn apply(&self, u: T) -> (T, Saturation) {
        if u > self.hi {
            (self.hi, Saturation::High)
        } else if u < self.lo {
            (self.lo, Saturation::Low)
        } else {
            (u, Saturation::None)
        }
    }

    /// Whether a change of `u` in direction `direction` (its sign) pushes further into the limit
    /// that `saturation` names.
    #[inline]
    pub(crate) fn pushes_out(saturation: Saturation, direction: T) -> bool {
        match saturation {
            Saturation::None => false,
            Saturation::High => direction > T::zero(),
            Saturation::Low => direction < T::zero(),
        }
    }
}

/// What a step outputs when an input (or a computed value) is not finite. Either way the step
/// raises a fault flag and leaves the controller state as it was, but for a count of missed
/// samples, so that the next good sample integrates and differentiates over the whole gap.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum FaultAction {
    /// Output `u = 0` (clamped into the limits if they exclude 0): an ultrasonic motor without
    /// drive stops and holds by its own friction.
    #[default]
    Zero,
    /// Hold the last output `u_(k-1)` (0 before the first good sample).
    Hold,
}

impl FaultAction {
    /// The safe output for this action, given the last good output (V).
    #[inline]
    pub(crate) fn output<T: Real>(self, last: T, clamp: &Clamp<T>) -> T {
        let u = match self {
            FaultAction::Zero => T::zero(),
            FaultAction::Hold => last,
        };
        clamp.apply(u).0
    }
}
