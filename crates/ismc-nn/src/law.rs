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
    /// Input gain `b0` (mm/(V s^2)). Eq. (26): 4940. Must be non-zero, with `b0` and `1 / b0`
    /// normal numbers.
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

    /// Checks that `a1`, `a0` are finite and `b0` is finite and non-zero, with `b0` and
    /// `1 / b0` normal numbers of `T` (`|b0|` from `4 / MAX` to `MAX / 4`: 2.2e-308 to 4.5e307
    /// in f64, 1.2e-38 to 8.5e37 in f32): every term of eq. (22) divides by `b0`, and a subnormal quotient loses
    /// its digits.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::finite("a1", self.a1)?;
        check::finite("a0", self.a0)?;
        check::invertible("b0", self.b0)?;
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
///
/// # Its linear part: a PID plus feed-forward
///
/// With the robust gain `km = 0` and the network term frozen out of the loop (`W = 0`, or fed
/// the reference velocity, where it is a feed-forward), eq. (22) is linear. With eq. (8)-(12),
/// `sigma1 = k1 e + k2 z`, `sigma2 = k1 e' + k2 e`, `-sigma2d' = xi1 sigma2` and
/// `theta = sigma2 + xi1 sigma1`, the surface bracket is
///
/// ```text
/// sigma1 + k2 e' - sigma2d' + xi2 theta
///     = (1 + xi1 xi2) sigma1 + (xi1 + xi2) sigma2 + k2 e'
///     = (1 + xi1 xi2) k2 z + ((1 + xi1 xi2) k1 + (xi1 + xi2) k2) e + ((xi1 + xi2) k1 + k2) e'
/// ```
///
/// and, writing `x = x_d + e`, `x' = x_d' + e'` in the model term, `u` is the [`crate::Pid`]
/// law with a feed-forward model, on the PID's error `x_d - x = -e` (integral `-z`):
///
/// ```text
/// u  = u_ff + kp (x_d - x) + ki ∫(x_d - x) dt + kd (x_d' - x')
/// u_ff = (x_d'' + a1 x_d' + a0 x_d) / b0                  the PID's `feedforward` with this model
/// kp = ((1 + xi1 xi2) k1 + (xi1 + xi2) k2) / (b0 k1) - a0 / b0          (V/mm)
/// ki = (1 + xi1 xi2) k2 / (b0 k1)                                       (V/(mm s))
/// kd = ((xi1 + xi2) k1 + k2) / (b0 k1) - a1 / b0                        (V s/mm)
/// ```
///
/// (the paper's gains and model (26): `kp = 174.04`, `ki = 22672`, `kd = 0.30324`, with a
/// derivative set-point weight of 1). As the controllers run, two things differ: ISMC integrates
/// `e` by the trapezoid where the PID uses backward Euler, and both take the velocity they are
/// given (measured or estimated) for `x'`.
///
/// On a plant equal to the nominal model, with exact state, the model term cancels
/// `-a1 x' - a0 x` and the continuous closed loop is `k1 e'' = -(the surface bracket)` with
/// `z' = e`, whose characteristic polynomial is
///
/// ```text
/// (k1 s + k2) (s^2 + (xi1 + xi2) s + xi1 xi2 + 1)
/// ```
///
/// whose roots are `-k2 / k1` and `-(xi1 + xi2) / 2 ± sqrt(((xi1 - xi2) / 2)^2 - 1)`, that is
/// `-xi1` and `-xi2` but for the `+ 1` that `sigma1`'s implied coefficient of 1 1/s^2 adds (the
/// paper's gains: -200, -700.01 and -799.99 rad/s). `usm-cli analyze` computes the sampled
/// loop's poles, which tend to `e^(s Ts)` of these as `Ts` shrinks.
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
