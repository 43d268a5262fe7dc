//! Eq. (2) with a Karnopp stick band: real sticking at velocity reversals.

use super::{Friction, FrictionEval, StribeckCurve, sign};
use crate::error::{ConfigError, positive};

/// Parameters of the Karnopp model (`model = "karnopp"`): the curve of eq. (2) plus a stick
/// band. Every field is optional; the curve defaults to the paper's values.
///
/// ```toml
/// [plant.friction]
/// model = "karnopp"
/// alpha0 = 1.0
/// alpha1 = 1.1
/// v_stick = 1e-3
/// stick_rate = 1e4
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct KarnoppParams {
    /// Coulomb level `alpha0` of eq. (2) (mm/s^2), `>= 0`; default 1.
    pub alpha0: f64,
    /// Stribeck excess `alpha1` of eq. (2) (mm/s^2), `>= 0`; static friction (breakaway
    /// level) is `alpha0 + alpha1`; default 1.1.
    pub alpha1: f64,
    /// Viscous-like level `alpha2` of eq. (2) (mm/s^2), `>= 0`; default 0.5.
    pub alpha2: f64,
    /// Stribeck decay rate `beta1` of eq. (2) (s/mm), `>= 0`; default 20.
    pub beta1: f64,
    /// Viscous rise rate `beta2` of eq. (2) (s/mm), `>= 0`; default 1.5.
    pub beta2: f64,
    /// Half-width of the stick band `|v| < v_stick` (mm/s), `> 0`; default 1e-3. It must
    /// exceed the velocity change of one integrator step (`|x''| h`) for a reversal to be caught.
    pub v_stick: f64,
    /// Rate (1/s) at which a stuck mover's residual velocity inside the band relaxes to 0,
    /// `> 0`; default 1e4 (a 0.1 ms time constant). It is a stiffness for fixed-step RK4.
    pub stick_rate: f64,
}

impl Default for KarnoppParams {
    fn default() -> Self {
        let c = StribeckCurve::paper();
        Self {
            alpha0: c.alpha0(),
            alpha1: c.alpha1(),
            alpha2: c.alpha2(),
            beta1: c.beta1(),
            beta2: c.beta2(),
            v_stick: 1e-3,
            stick_rate: 1e4,
        }
    }
}

impl KarnoppParams {
    /// Validates and builds the model.
    pub fn build(&self) -> Result<Karnopp, ConfigError> {
        Ok(Karnopp {
            curve: StribeckCurve::new(
                self.alpha0,
                self.alpha1,
                self.alpha2,
                self.beta1,
                self.beta2,
            )?,
            v_stick: positive("v_stick", self.v_stick)?,
            stick_rate: positive("stick_rate", self.stick_rate)?,
        })
    }
}

/// Karnopp friction (Karnopp 1985) on the curve of eq. (2); always opposes motion.
///
/// With `f_ext = -a1 v - a0 x + b0 u + d` the other accelerations on the mover and
/// `Fs = alpha0 + alpha1` the static friction:
/// - slip, `|v| >= v_stick`: `F = -Fmag(v) sign(v)` (eq. (2), opposing);
/// - in the band, `|v| < v_stick`, friction first takes the demand that holds the mover and
///   relaxes its residual velocity, `D = f_ext + r v` (`r = stick_rate`):
///   - stick, `|D| <= Fs`: `F = -D`, so `x'' = -r v` and `v` decays to 0 with no drift;
///   - breakaway, `|D| > Fs`: `F = -Fs sign(D)`, and the mover accelerates out of the band;
///   - if `D` and `v` have opposite signs (the other forces already brake the mover harder
///     than the relaxation asks), `F = -Fs sign(v)`: friction opposes the slip, so `F v <= 0`
///     always holds.
///
/// Integration: fixed-step RK4 evaluates the band per stage and steps across its edges; the
/// band must be wider than one substep's velocity change so a reversal lands inside it. The
/// adaptive integrator shrinks its step at the band edges (the right-hand side jumps there)
/// down to its minimum step. Inside the band the model is smooth but stiff (`stick_rate`),
/// which [`Friction::stiffness`] reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Karnopp {
    /// The magnitude curve of eq. (2).
    pub curve: StribeckCurve,
    /// Stick band half-width (mm/s).
    pub v_stick: f64,
    /// Relaxation rate of the residual velocity while stuck (1/s).
    pub stick_rate: f64,
}

impl Friction for Karnopp {
    #[inline]
    fn eval(&self, v: f64, _z: f64, f_ext: f64) -> FrictionEval {
        let force = if v.abs() >= self.v_stick {
            // slip: F = -Fmag(v) sign(v)
            -self.curve.magnitude(v) * sign(v)
        } else {
            let fs = self.curve.static_level();
            // demand that holds the mover and relaxes v: D = f_ext + r v
            let demand = f_ext + self.stick_rate * v;
            if demand * v < 0.0 {
                // the other forces already brake the slip: F = -Fs sign(v)
                -fs * sign(v)
            } else {
                // stick (F = -D) or breakaway (F = -Fs sign(D)); max/min, unlike clamp, cannot
                // panic on a hand-built model with a negative level
                -demand.max(-fs).min(fs)
            }
        };
        FrictionEval { force, z_rate: 0.0 }
    }

    fn stiffness(&self, _max_speed: f64) -> f64 {
        self.stick_rate + self.curve.slope_bound()
    }
}
