//! The controller's nominal model and the backstepping control law, eq. (22).

use crate::error::{ConfigError, check};
use crate::real::{Real, c};
use crate::sliding::{SlidingVariables, SurfaceGains};

/// The controller's own nominal model of eq. (1), `x'' = -a1 x' - a0 x + b0 u + ...`.
///
/// The plant may differ (parameter mismatch); the law only ever uses these numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct NominalModel<T> {
    /// Velocity coefficient `a1` (1/s). Eq. (26): 202.
    pub a1: T,
    /// Position coefficient `a0` (1/s^2). Eq. (26): 248.4.
    pub a0: T,
    /// Input gain `b0` (mm/(V s^2)). Eq. (26): 4940. Must be non-zero.
    pub b0: T,
}

impl<T: Real> NominalModel<T> {
    /// The nominal transfer function of eq. (26): `a1 = 202, a0 = 248.4, b0 = 4940`.
    pub fn paper() -> Self {
        Self {
            a1: c(202.0),
            a0: c(248.4),
            b0: c(4940.0),
        }
    }

    /// Checks that `a1`, `a0` are finite and `b0` is finite and non-zero.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::finite("a1", self.a1)?;
        check::finite("a0", self.a0)?;
        check::non_zero("b0", self.b0)?;
        Ok(())
    }
}

/// The four parts of `u` in eq. (22), in V. Their sum is the unlimited control.
///
/// ```text
/// u = model + nn + robust + surface
/// model   =  (a1 x' + a0 x + x_d'') / b0
/// nn      = -W.Phi(v) sign(v) / b0
/// robust  = -km s(theta) / b0                 s = sign, or sat(theta / phi) in a boundary layer
/// surface = -(sigma1 + k2 e' - sigma2d' + xi2 theta) / (b0 k1)
/// ```
///
/// In `surface`, `k2 e'`, `sigma2d'` and `xi2 theta` are accelerations (mm/s^2) and `sigma1` is
/// a position (mm): as in the paper, `sigma1` enters with an implied coefficient of 1 1/s^2
/// (its Lyapunov function `V3 = sigma1^2 / 2 + theta^2 / 2` adds mm^2 to mm^2/s^2 the same way).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawTerms<T> {
    /// Model term `(a1 x' + a0 x + x_d'') / b0` (V): cancels the nominal dynamics.
    pub model: T,
    /// Network term `-W.Phi sign(v) / b0` (V): the friction compensation. 0 for ISMC and PID.
    pub nn: T,
    /// Robust term `-km s(theta) / b0` (V): against the residual `eps + d`.
    pub robust: T,
    /// Surface term `-(sigma1 + k2 e' - sigma2d' + xi2 theta) / (b0 k1)` (V): the backstepping
    /// feedback.
    pub surface: T,
}

impl<T: Real> LawTerms<T> {
    /// The unlimited control `u` of eq. (22) (V): the sum of the four terms.
    #[inline]
    pub fn total(&self) -> T {
        self.model + self.nn + self.robust + self.surface
    }
}

/// The practical control law of eq. (22), with the divisions by `b0` and `b0 k1` done once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BacksteppingLaw<T> {
    gains: SurfaceGains<T>,
    model: NominalModel<T>,
    /// `1 / b0` (V s^2/mm).
    inv_b0: T,
    /// `-1 / b0` (V s^2/mm): the terms that enter with a minus sign are multiplied by it
    /// (`-a * b` and `a * -b` are the same number).
    neg_inv_b0: T,
    /// `-1 / (b0 k1)` (V s^2/mm).
    neg_inv_b0k1: T,
}

impl<T: Real> BacksteppingLaw<T> {
    /// The law for these gains and nominal model, both validated.
    pub fn new(gains: SurfaceGains<T>, model: NominalModel<T>) -> Result<Self, ConfigError> {
        gains.validate()?;
        model.validate()?;
        Ok(Self {
            gains,
            model,
            inv_b0: T::one() / model.b0,
            neg_inv_b0: -(T::one() / model.b0),
            neg_inv_b0k1: -(T::one() / (model.b0 * gains.k1)),
        })
    }

    /// The surface gains.
    pub fn gains(&self) -> &SurfaceGains<T> {
        &self.gains
    }

    /// The nominal model.
    pub fn model(&self) -> &NominalModel<T> {
        &self.model
    }

    /// Eq. (22) split into its parts.
    ///
    /// - `x` (mm), `v` (mm/s): position and the velocity the law uses for `a1 x'`;
    /// - `a_ref`: the reference acceleration `x_d''` (mm/s^2);
    /// - `e_dot = v - x_d'` (mm/s);
    /// - `compensation = W.Phi sign(v)` (mm/s^2): the network's friction estimate with its sign;
    /// - `robust = km s(theta)` (mm/s^2);
    /// - `sv`: the sliding variables of eq. (8)-(12).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn terms(
        &self,
        x: T,
        v: T,
        a_ref: T,
        e_dot: T,
        compensation: T,
        robust: T,
        sv: &SlidingVariables<T>,
    ) -> LawTerms<T> {
        let m = &self.model;
        let g = &self.gains;
        // u = -(1/b0)[W.Phi sign(x') + km s(theta) - a1 x' - a0 x - x_d'']
        //     -(1/(b0 k1))[sigma1 + k2 e' - sigma2d' + xi2 theta]
        LawTerms {
            model: (m.a1 * v + m.a0 * x + a_ref) * self.inv_b0,
            nn: compensation * self.neg_inv_b0,
            robust: robust * self.neg_inv_b0,
            surface: (sv.sigma1 + g.k2 * e_dot - sv.sigma2d_dot + g.xi2 * sv.theta)
                * self.neg_inv_b0k1,
        }
    }

    /// The sign of `du/dz`, `du/dW_i` and `du/dkm` (for `theta > 0`): all are `-sign(b0)` times a
    /// positive number, which anti-windup uses to tell which updates push `u` further out.
    #[inline]
    pub(crate) fn input_sign(&self) -> T {
        crate::real::sign(self.model.b0)
    }
}
