//! LuGre dynamic friction (Canudas de Wit et al. 1995) whose steady state is eq. (2).

use super::{Friction, FrictionEval, StribeckCurve};
use crate::error::{ConfigError, non_negative, positive};

/// Parameters of the LuGre model (`model = "lugre"`). Every field is optional; the curve
/// defaults to the paper's values.
///
/// ```toml
/// [plant.friction]
/// model = "lugre"
/// sigma0 = 1e5
/// sigma1 = 300.0
/// sigma2 = 0.0
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct LuGreParams {
    /// Coulomb level `alpha0` of eq. (2) (mm/s^2), `> 0` (so that `g(v) > 0`); default 1.
    pub alpha0: f64,
    /// Stribeck excess `alpha1` of eq. (2) (mm/s^2), `>= 0`; default 1.1.
    pub alpha1: f64,
    /// Viscous-like level `alpha2` of eq. (2) (mm/s^2), `>= 0`; default 0.5.
    pub alpha2: f64,
    /// Stribeck decay rate `beta1` of eq. (2) (s/mm), `>= 0`; default 20.
    pub beta1: f64,
    /// Viscous rise rate `beta2` of eq. (2) (s/mm), `>= 0`; default 1.5.
    pub beta2: f64,
    /// Bristle stiffness `sigma0` (1/s^2: mm/s^2 of friction per mm of deflection), `> 0`;
    /// default 1e5.
    pub sigma0: f64,
    /// Bristle damping `sigma1` (1/s), `>= 0`; default 300.
    pub sigma1: f64,
    /// Linear viscous coefficient `sigma2` (1/s), `>= 0`, added on top of eq. (2) in steady
    /// state; default 0, so that the steady state is eq. (2) exactly.
    pub sigma2: f64,
}

impl Default for LuGreParams {
    fn default() -> Self {
        let c = StribeckCurve::paper();
        Self {
            alpha0: c.alpha0(),
            alpha1: c.alpha1(),
            alpha2: c.alpha2(),
            beta1: c.beta1(),
            beta2: c.beta2(),
            sigma0: 1e5,
            sigma1: 300.0,
            sigma2: 0.0,
        }
    }
}

impl LuGreParams {
    /// Validates and builds the model.
    pub fn build(&self) -> Result<LuGre, ConfigError> {
        positive("alpha0", self.alpha0)?;
        Ok(LuGre {
            curve: StribeckCurve::new(
                self.alpha0,
                self.alpha1,
                self.alpha2,
                self.beta1,
                self.beta2,
            )?,
            sigma0: positive("sigma0", self.sigma0)?,
            sigma1: non_negative("sigma1", self.sigma1)?,
            sigma2: non_negative("sigma2", self.sigma2)?,
        })
    }
}

/// LuGre friction; always opposes motion. State `z`: mean bristle deflection (mm).
///
/// ```text
/// dz/dt = v - sigma0 |v| z / g(v)
/// F     = -(sigma0 z + sigma1 dz/dt + sigma2 v)
/// g(v)  = Fmag(v) of eq. (2), the whole magnitude (alpha0, alpha1 and alpha2 terms)
/// ```
///
/// Relation to eq. (2): at constant `v`, `z -> g(v) sign(v) / sigma0`, so the steady-state
/// friction is `F_ss(v) = -(Fmag(v) sign(v) + sigma2 v)`. With the default `sigma2 = 0` this
/// is the opposing Stribeck curve of eq. (2) exactly; a `sigma2 > 0` adds a linear viscous
/// term on top of it (eq. (2)'s `alpha2` term is already in `g`).
///
/// Integration: the right-hand side is continuous (no `sign(v)` jump) but stiff: the bristle
/// rate is `sigma0 |v| / g(v)` (about 4e5 1/s at `sigma0 = 1e5`, `|v| = 6` mm/s), and the
/// bristle spring gives a mode of about `sqrt(sigma0)` rad/s damped by `sigma1`.
/// [`Friction::stiffness`] bounds them; a fixed-step RK4 simulator is rejected when built if
/// its substep is too large for the bound (docs/design.md §6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGre {
    /// `g(v)`: the magnitude curve of eq. (2).
    pub curve: StribeckCurve,
    /// Bristle stiffness (1/s^2).
    pub sigma0: f64,
    /// Bristle damping (1/s).
    pub sigma1: f64,
    /// Linear viscous coefficient (1/s).
    pub sigma2: f64,
}

impl LuGre {
    /// The steady-state bristle deflection at constant velocity `v`:
    /// `z_ss = g(v) sign(v) / sigma0` (mm).
    pub fn steady_state_z(&self, v: f64) -> f64 {
        self.curve.magnitude(v) * super::sign(v) / self.sigma0
    }
}

impl Friction for LuGre {
    #[inline]
    fn eval(&self, v: f64, z: f64, _f_ext: f64) -> FrictionEval {
        let g = self.curve.magnitude(v);
        // dz/dt = v - sigma0 |v| z / g(v)
        let z_rate = v - self.sigma0 * v.abs() * z / g;
        // F = -(sigma0 z + sigma1 dz/dt + sigma2 v)
        let force = -(self.sigma0 * z + self.sigma1 * z_rate + self.sigma2 * v);
        FrictionEval { force, z_rate }
    }

    fn stiffness(&self, max_speed: f64) -> f64 {
        // Bristle rate sigma0 |v| / g(v), maximised over a grid of |v| in [0, max_speed].
        const N: u32 = 1000;
        let mut rate: f64 = 0.0;
        for i in 0..=N {
            let v = max_speed * f64::from(i) / f64::from(N);
            rate = rate.max(self.sigma0 * v / self.curve.magnitude(v));
        }
        // Plus the bristle spring-damper mode, |lambda| <= sigma1 + sigma2 + sqrt(sigma0).
        rate + self.sigma1 + self.sigma2 + self.sigma0.sqrt()
    }
}
