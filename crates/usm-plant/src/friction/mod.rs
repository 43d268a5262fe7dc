//! Friction models `F` of eq. (1), behind the [`Friction`] trait.
//!
//! `F` is an acceleration (mm/s^2): eq. (1) adds it straight to `x''`. Scenario files pick one
//! model with [`FrictionConfig`] (`model = "none" | "stribeck" | "karnopp" | "lugre"`); a test
//! can bring its own by implementing [`Friction`] (see the trait's example).
//!
//! Sign conventions (docs/design.md §1): the physical friction opposes motion,
//! `F = -Fmag(v) sign(v)` ([`FrictionSign::Opposing`]); the paper's eq. (2) as printed enters
//! eq. (1) with a plus sign, `F = +Fmag(v) sign(v)` ([`FrictionSign::Paper`]). `sign(0) = 0`.
//! Karnopp and LuGre are physical models and always oppose motion.

mod karnopp;
mod lugre;
mod stribeck;

pub use karnopp::{Karnopp, KarnoppParams};
pub use lugre::{LuGre, LuGreParams};
pub use stribeck::{Stribeck, StribeckParams};

use crate::error::{ConfigError, non_negative};

/// What a friction model returns for one evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrictionEval {
    /// Friction acceleration `F` (mm/s^2) entering eq. (1).
    pub force: f64,
    /// Rate of the model's internal state, `dz/dt` (unit of `z` per s); 0 for static models.
    pub z_rate: f64,
}

/// A friction model: `F` of eq. (1) as a function of the velocity, an optional internal state
/// and the sum of the other accelerations on the mover.
///
/// The simulator evaluates it at every integrator stage. A model has at most one scalar
/// internal state `z` (LuGre's bristle deflection, mm), integrated with the plant; static
/// models ignore it.
///
/// # Example: a friction the jump-basis network of eq. (3)-(5) represents exactly
/// ```
/// use usm_plant::friction::{Friction, FrictionEval, sign};
///
/// /// F = W* . Phi(v) sign(v), phi_i(v) = (1 - exp(-|v|))^(i-1).
/// struct JumpBasis([f64; 3]);
///
/// impl Friction for JumpBasis {
///     fn eval(&self, v: f64, _z: f64, _f_ext: f64) -> FrictionEval {
///         let p = 1.0 - (-v.abs()).exp();
///         let f_nn = self.0[0] + self.0[1] * p + self.0[2] * p * p;
///         FrictionEval { force: f_nn * sign(v), z_rate: 0.0 }
///     }
/// }
///
/// let f = JumpBasis([2.0, -2.68, 2.05]);
/// assert_eq!(f.eval(0.0, 0.0, 0.0).force, 0.0);
/// assert!(f.eval(1.0, 0.0, 0.0).force > 0.0);
/// ```
pub trait Friction {
    /// Friction at velocity `v` (mm/s), internal state `z`, and `f_ext` (mm/s^2), the sum of
    /// all other terms of eq. (1)'s right-hand side: `-a1 v - a0 x + b0 u + d`.
    fn eval(&self, v: f64, z: f64, f_ext: f64) -> FrictionEval;

    /// The internal state at rest, at the start of a run.
    fn initial_state(&self) -> f64 {
        0.0
    }

    /// A bound (1/s) on the magnitude of the eigenvalues that this model adds to the Jacobian
    /// of the plant's right-hand side, for speeds `|v| <= max_speed` (mm/s). Fixed-step RK4 is
    /// checked against it when a simulator is built (docs/design.md §6). 0 for a model that adds no
    /// stiffness.
    fn stiffness(&self, max_speed: f64) -> f64 {
        let _ = max_speed;
        0.0
    }
}

impl<T: Friction + ?Sized> Friction for &T {
    fn eval(&self, v: f64, z: f64, f_ext: f64) -> FrictionEval {
        (**self).eval(v, z, f_ext)
    }
    fn initial_state(&self) -> f64 {
        (**self).initial_state()
    }
    fn stiffness(&self, max_speed: f64) -> f64 {
        (**self).stiffness(max_speed)
    }
}

impl<T: Friction + ?Sized> Friction for Box<T> {
    fn eval(&self, v: f64, z: f64, f_ext: f64) -> FrictionEval {
        (**self).eval(v, z, f_ext)
    }
    fn initial_state(&self) -> f64 {
        (**self).initial_state()
    }
    fn stiffness(&self, max_speed: f64) -> f64 {
        (**self).stiffness(max_speed)
    }
}

/// `sign(v)` with `sign(0) = 0` (and 0 for NaN).
#[inline]
pub fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Which way eq. (2)'s friction acts (docs/design.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum FrictionSign {
    /// Physical: `F = -Fmag(v) sign(v)`, friction opposes motion (`"opposing"`).
    #[default]
    Opposing,
    /// The paper's eq. (2) taken literally in eq. (1): `F = +Fmag(v) sign(v)` (`"paper"`).
    Paper,
}

impl FrictionSign {
    /// `-1` for [`FrictionSign::Opposing`], `+1` for [`FrictionSign::Paper`].
    pub fn factor(self) -> f64 {
        match self {
            Self::Opposing => -1.0,
            Self::Paper => 1.0,
        }
    }
}

/// The magnitude of eq. (2), validated:
/// `Fmag(v) = alpha0 + alpha1 exp(-beta1 |v|) + alpha2 (1 - exp(-beta2 |v|))` (mm/s^2).
///
/// All coefficients are finite and `>= 0`. Paper values (IV): `alpha0 = 1, alpha1 = 1.1,
/// alpha2 = 0.5, beta1 = 20, beta2 = 1.5`. Built only by [`StribeckCurve::new`] (or
/// [`StribeckCurve::paper`]), so that its coefficients are always valid.
///
/// The simulator evaluates `Fmag` at every integrator stage, so its cost is the simulator's.
/// Above a speed fixed when the curve is built, the Stribeck term `alpha1 exp(-beta1 |v|)` is
/// below an eighth of the unit in the last place of `alpha0`, the sum it joins: adding it
/// cannot change the sum's bits, and [`StribeckCurve::magnitude`] does not compute it there
/// (its `exp` is one of the two that an evaluation costs). The viscous term is computed as
/// `-alpha2 expm1(-beta2 |v|)`, exact to the rounding of `expm1` even where it is small.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StribeckCurve {
    alpha0: f64,
    alpha1: f64,
    alpha2: f64,
    beta1: f64,
    beta2: f64,
    /// `|v|` (mm/s) above which `alpha0 + alpha1 exp(-beta1 |v|)` rounds to `alpha0`
    /// (infinite when it never does: `alpha0 = 0` or `beta1 = 0`).
    stribeck_negligible_above: f64,
}

impl StribeckCurve {
    /// Validates every coefficient (finite, `>= 0`), naming it (`alpha0` .. `beta2`).
    pub fn new(
        alpha0: f64,
        alpha1: f64,
        alpha2: f64,
        beta1: f64,
        beta2: f64,
    ) -> Result<Self, ConfigError> {
        let alpha0 = non_negative("alpha0", alpha0)?;
        let alpha1 = non_negative("alpha1", alpha1)?;
        let alpha2 = non_negative("alpha2", alpha2)?;
        let beta1 = non_negative("beta1", beta1)?;
        let beta2 = non_negative("beta2", beta2)?;
        Ok(Self {
            alpha0,
            alpha1,
            alpha2,
            beta1,
            beta2,
            stribeck_negligible_above: negligible_above(alpha0, alpha1, beta1),
        })
    }

    /// The paper's values (section IV): `alpha0 = 1, alpha1 = 1.1, alpha2 = 0.5` (mm/s^2),
    /// `beta1 = 20, beta2 = 1.5` (s/mm).
    pub fn paper() -> Self {
        let (alpha0, alpha1, beta1) = (1.0, 1.1, 20.0);
        Self {
            alpha0,
            alpha1,
            alpha2: 0.5,
            beta1,
            beta2: 1.5,
            stribeck_negligible_above: negligible_above(alpha0, alpha1, beta1),
        }
    }

    /// Coulomb level `alpha0` (mm/s^2).
    pub fn alpha0(&self) -> f64 {
        self.alpha0
    }

    /// Stribeck excess `alpha1` (mm/s^2): static friction is `alpha0 + alpha1`.
    pub fn alpha1(&self) -> f64 {
        self.alpha1
    }

    /// Viscous-like rise `alpha2` (mm/s^2), reached at high speed.
    pub fn alpha2(&self) -> f64 {
        self.alpha2
    }

    /// Stribeck decay rate `beta1` (s/mm).
    pub fn beta1(&self) -> f64 {
        self.beta1
    }

    /// Rate of the viscous-like rise `beta2` (s/mm).
    pub fn beta2(&self) -> f64 {
        self.beta2
    }

    /// `Fmag(v)` of eq. (2) (mm/s^2), even in `v`.
    #[inline]
    pub fn magnitude(&self, v: f64) -> f64 {
        let s = v.abs();
        // Fmag = alpha0 + alpha1 e^(-beta1 |v|) + alpha2 (1 - e^(-beta2 |v|))
        let coulomb_stribeck = if s > self.stribeck_negligible_above {
            // alpha1 e^(-beta1 |v|) <= ulp(alpha0) / 8: the sum is alpha0 to the bit
            self.alpha0
        } else {
            self.alpha0 + self.alpha1 * (-self.beta1 * s).exp()
        };
        // alpha2 (1 - e^(-beta2 |v|)) = -alpha2 expm1(-beta2 |v|)
        coulomb_stribeck - self.alpha2 * (-self.beta2 * s).exp_m1()
    }

    /// Static friction `alpha0 + alpha1` (mm/s^2), `Fmag(0+)`.
    pub fn static_level(&self) -> f64 {
        self.alpha0 + self.alpha1
    }

    /// `max |dFmag/dv|` (1/s): the curve's slope bound, `alpha1 beta1 + alpha2 beta2`.
    pub fn slope_bound(&self) -> f64 {
        self.alpha1 * self.beta1 + self.alpha2 * self.beta2
    }
}

impl Default for StribeckCurve {
    fn default() -> Self {
        Self::paper()
    }
}

/// The speed `|v|` (mm/s) above which `alpha1 exp(-beta1 |v|)`, as computed, is below half the
/// unit in the last place of `alpha0`, so that `alpha0 + alpha1 exp(-beta1 |v|)` rounds to
/// `alpha0`: where the exact term is at most `ulp(alpha0) / 8`, i.e.
/// `|v| >= ln(8 alpha1 / ulp(alpha0)) / beta1`. The factor 8 (a quarter of the half unit)
/// leaves room for the rounding of `exp`, of the product and of this bound itself (each a few
/// units in 1e-16). Infinite (never) when `alpha0` or `beta1` is 0, or `alpha0` is so large
/// that its unit in the last place is not finite; 0 (always) when `alpha1` is 0.
fn negligible_above(alpha0: f64, alpha1: f64, beta1: f64) -> f64 {
    if alpha1 == 0.0 {
        return 0.0;
    }
    if alpha0 == 0.0 || beta1 == 0.0 {
        return f64::INFINITY;
    }
    let ulp = alpha0.next_up() - alpha0;
    if !ulp.is_finite() {
        // alpha0 = f64::MAX: alpha0 + alpha1 e^.. can overflow; never skip
        return f64::INFINITY;
    }
    let bound = (8.0 * alpha1 / ulp).ln() / beta1;
    if bound.is_nan() {
        f64::INFINITY
    } else {
        bound.max(0.0)
    }
}

/// Scenario choice of friction model, `[plant.friction]`, tagged by `model`.
///
/// ```toml
/// [plant.friction]
/// model = "stribeck"   # or "none", "karnopp", "lugre"
/// sign = "opposing"
/// alpha0 = 1.0
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize),
    serde(tag = "model", rename_all = "kebab-case")
)]
pub enum FrictionConfig {
    /// No friction, `F = 0` (`model = "none"`); the default.
    #[default]
    None,
    /// Eq. (2), static, discontinuous at `v = 0` (`model = "stribeck"`).
    Stribeck(StribeckParams),
    /// Eq. (2) with a Karnopp stick band (`model = "karnopp"`).
    Karnopp(KarnoppParams),
    /// LuGre dynamic friction whose steady state is eq. (2) (`model = "lugre"`).
    Lugre(LuGreParams),
}

/// Read in two steps (see [`crate::serde_tagged`]), so that an error names the key inside the
/// section and `model` = a variant without settings takes no other key.
#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for FrictionConfig {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        const VARIANTS: &[&str] = &["none", "stribeck", "karnopp", "lugre"];
        crate::serde_tagged::deserialize_tagged(deserializer, "model", VARIANTS, |name, body| {
            Ok(match name {
                "none" => body.none().map(|()| Self::None)?,
                "stribeck" => Self::Stribeck(body.settings()?),
                "karnopp" => Self::Karnopp(
                    body.settings_requiring(KarnoppParams::REQUIRED, KarnoppParams::REQUIRED_HINT)?,
                ),
                "lugre" => Self::Lugre(body.settings()?),
                _ => return Err(body.unknown(VARIANTS)),
            })
        })
    }
}

/// The schema of what the reader above accepts (see `serde_tagged::tagged_schema`).
#[cfg(feature = "schema")]
impl schemars::JsonSchema for FrictionConfig {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "FrictionConfig".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        use crate::serde_tagged::{SchemaVariant, tagged_schema};
        tagged_schema(
            "model",
            "The friction model F of eq. (1), chosen by `model`; default \"none\".",
            vec![
                SchemaVariant::bare("none", "No friction, F = 0 (the default)."),
                SchemaVariant::with::<StribeckParams>(
                    generator,
                    "stribeck",
                    "Eq. (2): static friction, discontinuous at v = 0; every level defaults to the paper's.",
                ),
                SchemaVariant::with::<KarnoppParams>(
                    generator,
                    "karnopp",
                    "Eq. (2) with a Karnopp stick band: the mover sticks below v_stick.",
                ),
                SchemaVariant::with::<LuGreParams>(
                    generator,
                    "lugre",
                    "LuGre dynamic friction (bristle state z) whose steady state is eq. (2).",
                ),
            ],
        )
    }
}

impl FrictionConfig {
    /// Validates the parameters and builds the runtime model. Errors name the parameter
    /// relative to this section (`beta1`); [`crate::PlantParams::validate`] prefixes `friction`.
    pub fn build(&self) -> Result<FrictionModel, ConfigError> {
        Ok(match self {
            Self::None => FrictionModel::None,
            Self::Stribeck(p) => FrictionModel::Stribeck(p.build()?),
            Self::Karnopp(p) => FrictionModel::Karnopp(p.build()?),
            Self::Lugre(p) => FrictionModel::LuGre(p.build()?),
        })
    }

    /// Validates without keeping the built model.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.build().map(|_| ())
    }
}

/// A built friction model of [`FrictionConfig`], dispatched without allocation.
#[derive(Debug, Clone, PartialEq)]
pub enum FrictionModel {
    /// `F = 0`.
    None,
    /// See [`Stribeck`].
    Stribeck(Stribeck),
    /// See [`Karnopp`].
    Karnopp(Karnopp),
    /// See [`LuGre`].
    LuGre(LuGre),
}

/// No friction, `F = 0`: [`FrictionModel::None`] as a type of its own (see
/// [`crate::Simulator::specialise`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NoFriction;

impl Friction for NoFriction {
    #[inline]
    fn eval(&self, _v: f64, _z: f64, _f_ext: f64) -> FrictionEval {
        FrictionEval::default()
    }
}

impl FrictionModel {
    /// The steady-state friction characteristic `F(v)` (mm/s^2) as it enters eq. (1), while
    /// the mover slides at the constant velocity `v` (mm/s): eq. (2) with its sign for
    /// `stribeck`, the slip branch (eq. (2), opposing) for `karnopp`, and the steady state
    /// `-(Fmag(v) sign(v) + sigma2 v)` for `lugre`; 0 at rest and without friction.
    pub fn steady(&self, v: f64) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Stribeck(m) => m.eval(v, 0.0, 0.0).force,
            Self::Karnopp(m) => -m.curve.magnitude(v) * sign(v),
            Self::LuGre(m) => m.eval(v, m.steady_state_z(v), 0.0).force,
        }
    }
}

impl Friction for FrictionModel {
    fn eval(&self, v: f64, z: f64, f_ext: f64) -> FrictionEval {
        match self {
            Self::None => FrictionEval::default(),
            Self::Stribeck(m) => m.eval(v, z, f_ext),
            Self::Karnopp(m) => m.eval(v, z, f_ext),
            Self::LuGre(m) => m.eval(v, z, f_ext),
        }
    }

    fn initial_state(&self) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Stribeck(m) => m.initial_state(),
            Self::Karnopp(m) => m.initial_state(),
            Self::LuGre(m) => m.initial_state(),
        }
    }

    fn stiffness(&self, max_speed: f64) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Stribeck(m) => m.stiffness(max_speed),
            Self::Karnopp(m) => m.stiffness(max_speed),
            Self::LuGre(m) => m.stiffness(max_speed),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(sign(f64::NAN), 0.0);
        assert_eq!(sign(1e-300), 1.0);
        assert_eq!(sign(-2.0), -1.0);
    }

    /// Skipping the Stribeck term above its cut-off speed changes no bit: against eq. (2)
    /// evaluated in full, in the same order, over speeds from 0 to far past the cut-off, for
    /// the paper's curve and for curves whose terms differ by hundreds of orders of magnitude.
    #[test]
    fn skipping_the_negligible_stribeck_term_changes_no_bit() {
        let curves = [
            (1.0, 1.1, 0.5, 20.0, 1.5),
            (250.0, 250.0, 100.0, 20.0, 1.5),
            (1e-300, 1.0, 0.0, 1.0, 0.0),
            (1.0, 1e300, 2.0, 3.0, 0.1),
            (3.0, 1e-3, 1.0, 1e4, 7.0),
            (0.0, 1.0, 1.0, 5.0, 5.0),
            (1.0, 0.0, 1.0, 5.0, 5.0),
            (1.0, 1.0, 1.0, 0.0, 5.0),
            (f64::MAX, 1e300, 0.0, 1.0, 0.0),
        ];
        for (alpha0, alpha1, alpha2, beta1, beta2) in curves {
            let c = StribeckCurve::new(alpha0, alpha1, alpha2, beta1, beta2).expect("valid");
            let cutoff = c.stribeck_negligible_above;
            let mut speeds: Vec<f64> = (0..=4000).map(|i| f64::from(i) * 1e-2).collect();
            speeds.push(1e-300);
            if cutoff.is_finite() {
                for i in -200..=200 {
                    speeds.push(cutoff * (1.0 + f64::from(i) * 1e-4));
                }
                speeds.push(cutoff.next_up());
            }
            for s in speeds {
                let full = alpha0 + alpha1 * (-beta1 * s).exp() - alpha2 * (-beta2 * s).exp_m1();
                for v in [s, -s] {
                    assert_eq!(
                        c.magnitude(v).to_bits(),
                        full.to_bits(),
                        "curve {alpha0}, {alpha1}, {alpha2}, {beta1}, {beta2} at |v| = {s}"
                    );
                }
            }
        }
    }

    /// The cut-off is where the term falls below the rounding of alpha0, not far beyond it: at
    /// the paper's values the Stribeck term is skipped above about 1.9 mm/s (beta1 |v| = 38),
    /// so that most evaluations on the paper's reference (|v| up to 2 pi mm/s) cost one exp.
    #[test]
    fn paper_cutoff_by_hand() {
        let c = StribeckCurve::paper();
        // ln(8 * 1.1 / 2^-52) / 20 = (ln 8.8 + 52 ln 2) / 20
        let by_hand = ((8.8_f64).ln() + 52.0 * core::f64::consts::LN_2) / 20.0;
        assert!((c.stribeck_negligible_above - by_hand).abs() < 1e-12);
        assert!((1.9..1.95).contains(&c.stribeck_negligible_above));
        // There the term is below half an ulp of alpha0 = 1: 1.1 e^-38.1 = 3e-17 < 1.1e-16.
        assert!(1.1 * (-20.0 * c.stribeck_negligible_above).exp() < f64::EPSILON / 2.0);
    }

    #[test]
    fn curve_limits() {
        let c = StribeckCurve::paper();
        assert!((c.magnitude(0.0) - 2.1).abs() < 1e-15);
        // At high speed: alpha0 + alpha2.
        assert!((c.magnitude(1e3) - 1.5).abs() < 1e-12);
        // At 0.1 mm/s, by hand: 1 + 1.1 e^-2 + 0.5 (1 - e^-0.15).
        let by_hand = 1.0 + 1.1 * (-2.0f64).exp() + 0.5 * (1.0 - (-0.15f64).exp());
        assert!((c.magnitude(-0.1) - by_hand).abs() < 1e-15);
    }
}
