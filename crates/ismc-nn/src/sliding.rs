//! The integral sliding surface and the backstepping virtual control, eq. (7)-(12).

use crate::error::{ConfigError, check};
use crate::real::{Real, c};

/// The positive gains of the sliding surface (eq. (8)) and of the backstepping law (eq. (12), (22)).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct SurfaceGains<T> {
    /// `k1` of eq. (8): weight of the error in the surface (dimensionless). Paper: 10.
    pub k1: T,
    /// `k2` of eq. (8): weight of the error integral (1/s). Paper: 2000.
    pub k2: T,
    /// `xi1` of eq. (12): rate of the virtual control `sigma2d = -xi1 sigma1` (1/s). Paper: 800.
    pub xi1: T,
    /// `xi2` of eq. (17), (22): damping of `theta` in the law (1/s). Paper: 700.
    pub xi2: T,
}

impl<T: Real> SurfaceGains<T> {
    /// The paper's gains (IV-B): `k1 = 10, k2 = 2000, xi1 = 800, xi2 = 700`.
    pub fn paper() -> Self {
        Self {
            k1: c(10.0),
            k2: c(2000.0),
            xi1: c(800.0),
            xi2: c(700.0),
        }
    }

    /// Checks that every gain is finite and > 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::positive("k1", self.k1)?;
        check::positive("k2", self.k2)?;
        check::positive("xi1", self.xi1)?;
        check::positive("xi2", self.xi2)?;
        Ok(())
    }
}

/// The sliding variables of eq. (8)-(12) at one sample.
///
/// With `e = x - x_d` (mm), `e' = x' - x_d'` (mm/s) and `z = ∫e dt` (mm s):
///
/// ```text
/// sigma1   = k1 e + k2 z          eq. (8), (9)    (mm)
/// sigma2   = k1 e' + k2 e         eq. (10)        (mm/s)    = sigma1'
/// sigma2d  = -xi1 sigma1          eq. (12)        (mm/s)    virtual control
/// sigma2d' = -xi1 sigma2                          (mm/s^2)
/// theta    = sigma2 - sigma2d                     (mm/s)
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlidingVariables<T> {
    /// `sigma1`, the integral sliding variable of eq. (8)-(9) (mm).
    pub sigma1: T,
    /// `sigma2 = sigma1'` of eq. (10) (mm/s).
    pub sigma2: T,
    /// `sigma2d`, the virtual control of eq. (12) (mm/s).
    pub sigma2d: T,
    /// `sigma2d' = -xi1 sigma2`, the time derivative of the virtual control (mm/s^2).
    pub sigma2d_dot: T,
    /// `theta = sigma2 - sigma2d`, the backstepping error (mm/s).
    pub theta: T,
}

impl<T: Real> SlidingVariables<T> {
    /// Eq. (8)-(12) from the error `e` (mm), its rate `e_dot` (mm/s) and its integral `z` (mm s).
    #[inline]
    pub fn new(gains: &SurfaceGains<T>, e: T, e_dot: T, z: T) -> Self {
        // sigma1 = k1 e + k2 ∫e;  sigma2 = k1 e' + k2 e
        let sigma1 = gains.k1 * e + gains.k2 * z;
        let sigma2 = gains.k1 * e_dot + gains.k2 * e;
        // sigma2d = -xi1 sigma1;  sigma2d' = -xi1 sigma2;  theta = sigma2 - sigma2d
        let sigma2d = -gains.xi1 * sigma1;
        let sigma2d_dot = -gains.xi1 * sigma2;
        Self {
            sigma1,
            sigma2,
            sigma2d,
            sigma2d_dot,
            theta: sigma2 - sigma2d,
        }
    }
}
