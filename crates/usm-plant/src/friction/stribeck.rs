//! Eq. (2): static Stribeck friction, discontinuous at `v = 0`.

use super::{Friction, FrictionEval, FrictionSign, StribeckCurve, sign};
use crate::error::ConfigError;

/// Parameters of eq. (2) (`model = "stribeck"`). Every field is optional and defaults to the
/// paper's value (section IV) and the physical sign.
///
/// ```toml
/// [plant.friction]
/// model = "stribeck"
/// sign = "opposing"   # or "paper"
/// alpha0 = 1.0
/// alpha1 = 1.1
/// alpha2 = 0.5
/// beta1 = 20.0
/// beta2 = 1.5
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct StribeckParams {
    /// Sign convention (docs/design.md §1): `"opposing"` (default, `F = -Fmag sign(v)`) or
    /// `"paper"` (`F = +Fmag sign(v)`).
    pub sign: FrictionSign,
    /// Coulomb level `alpha0` of eq. (2) (mm/s^2), `>= 0`; default 1.
    pub alpha0: f64,
    /// Stribeck excess `alpha1` of eq. (2) (mm/s^2), `>= 0`; static friction is
    /// `alpha0 + alpha1`; default 1.1.
    pub alpha1: f64,
    /// Viscous-like level `alpha2` of eq. (2) (mm/s^2), `>= 0`; default 0.5.
    pub alpha2: f64,
    /// Stribeck decay rate `beta1` of eq. (2) (s/mm), `>= 0`; default 20.
    pub beta1: f64,
    /// Viscous rise rate `beta2` of eq. (2) (s/mm), `>= 0`; default 1.5.
    pub beta2: f64,
}

impl Default for StribeckParams {
    fn default() -> Self {
        let c = StribeckCurve::paper();
        Self {
            sign: FrictionSign::Opposing,
            alpha0: c.alpha0(),
            alpha1: c.alpha1(),
            alpha2: c.alpha2(),
            beta1: c.beta1(),
            beta2: c.beta2(),
        }
    }
}

impl StribeckParams {
    /// Validates (every coefficient finite and `>= 0`) and builds the model.
    pub fn build(&self) -> Result<Stribeck, ConfigError> {
        Ok(Stribeck {
            curve: StribeckCurve::new(
                self.alpha0,
                self.alpha1,
                self.alpha2,
                self.beta1,
                self.beta2,
            )?,
            sign: self.sign,
        })
    }
}

/// Eq. (2): `F(v) = s Fmag(v) sign(v)` with `s = -1` (opposing) or `+1` (paper), `sign(0) = 0`.
///
/// Integration: the right-hand side jumps by `2 Fmag(0)` where `v` changes sign. Fixed-step RK4
/// steps across the jump (a local error of order `h * jump` in that one substep); when external
/// forces stay below static friction, `v` chatters around 0 at the scale of `h * Fmag(0)`
/// rather than sticking exactly (use [`super::Karnopp`] for real sticking). The adaptive
/// integrator shrinks its step at each crossing down to its minimum step and then accepts it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stribeck {
    /// The magnitude curve of eq. (2).
    pub curve: StribeckCurve,
    /// Which way it acts.
    pub sign: FrictionSign,
}

impl Friction for Stribeck {
    #[inline]
    fn eval(&self, v: f64, _z: f64, _f_ext: f64) -> FrictionEval {
        // F = s Fmag(v) sign(v)
        FrictionEval {
            force: self.sign.factor() * self.curve.magnitude(v) * sign(v),
            z_rate: 0.0,
        }
    }

    fn stiffness(&self, _max_speed: f64) -> f64 {
        // |dF/dv| away from v = 0.
        self.curve.slope_bound()
    }
}
