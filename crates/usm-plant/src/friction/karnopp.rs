//! Eq. (2) with a Karnopp stick band: real sticking at velocity reversals.

use super::{Friction, FrictionEval, StribeckCurve, sign};
use crate::error::{ConfigError, positive};

/// Parameters of the Karnopp model (`model = "karnopp"`): the curve of eq. (2) plus a stick
/// band. In a scenario file the three levels `alpha0`, `alpha1`, `alpha2` are required: they set
/// how much drive the stage needs to break away and to slide (level / `b0` volts), and a stage's
/// own levels are not the paper's (which are 0.2 mV of drive); the shape rates and the band
/// default to the paper's and to a 1 um/s band.
///
/// ```toml
/// [plant.friction]
/// model = "karnopp"
/// alpha0 = 250.0          # mm/s^2
/// alpha1 = 250.0          # mm/s^2
/// alpha2 = 100.0          # mm/s^2
/// v_stick = 1e-3          # mm/s
/// stick_rate = 1e4        # 1/s
/// ```
///
/// [`Default`] (for code, not for files) is the paper's curve.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct KarnoppParams {
    /// Coulomb level `alpha0` of eq. (2) (mm/s^2), `>= 0`; required in a scenario file (the
    /// paper's is 1).
    pub alpha0: f64,
    /// Stribeck excess `alpha1` of eq. (2) (mm/s^2), `>= 0`; static friction (breakaway
    /// level) is `alpha0 + alpha1`; required in a scenario file (the paper's is 1.1).
    pub alpha1: f64,
    /// Viscous-like level `alpha2` of eq. (2) (mm/s^2), `>= 0`; required in a scenario file
    /// (the paper's is 0.5).
    pub alpha2: f64,
    /// Stribeck decay rate `beta1` of eq. (2) (s/mm), `>= 0`; default 20 (the paper's).
    #[cfg_attr(feature = "serde", serde(default = "paper_beta1"))]
    pub beta1: f64,
    /// Viscous rise rate `beta2` of eq. (2) (s/mm), `>= 0`; default 1.5 (the paper's).
    #[cfg_attr(feature = "serde", serde(default = "paper_beta2"))]
    pub beta2: f64,
    /// Half-width of the stick band `|v| < v_stick` (mm/s), `> 0`; default 1e-3. It must
    /// exceed the velocity change of one integrator step (`|x''| h`) for a reversal to be caught.
    #[cfg_attr(feature = "serde", serde(default = "default_v_stick"))]
    pub v_stick: f64,
    /// Rate (1/s) at which a stuck mover's residual velocity inside the band relaxes to 0,
    /// `> 0`; default 1e4 (a 0.1 ms time constant). It is a stiffness for fixed-step RK4.
    #[cfg_attr(feature = "serde", serde(default = "default_stick_rate"))]
    pub stick_rate: f64,
}

#[cfg(feature = "serde")]
fn paper_beta1() -> f64 {
    StribeckCurve::paper().beta1()
}

#[cfg(feature = "serde")]
fn paper_beta2() -> f64 {
    StribeckCurve::paper().beta2()
}

#[cfg(feature = "serde")]
fn default_v_stick() -> f64 {
    KarnoppParams::default().v_stick
}

#[cfg(feature = "serde")]
fn default_stick_rate() -> f64 {
    KarnoppParams::default().stick_rate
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
    /// The keys a scenario's `model = "karnopp"` section must give: the three levels.
    pub const REQUIRED: &'static [&'static str] = &["alpha0", "alpha1", "alpha2"];

    /// What the error for missing levels says would be right.
    pub const REQUIRED_HINT: &'static str = "as the stage's friction levels in mm/s^2 (1 mV of \
        drive is b0 / 1000 mm/s^2, 4.94 on the plant of eq. (26); the paper's levels are \
        alpha0 = 1, alpha1 = 1.1, alpha2 = 0.5, about 0.2 mV)";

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
