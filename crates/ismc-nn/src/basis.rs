//! The jump basis of eq. (3)-(5): a network whose few nodes capture the discontinuous friction.

use nalgebra::SVector;

use crate::error::{ConfigError, check};
use crate::real::Real;

/// The jump basis `Phi(v)` of eq. (3), with `n = N` nodes:
///
/// ```text
/// phi_i(v) = (1 - exp(-|v| / v_s))^(i-1),   i = 1..N
/// ```
///
/// `phi_1 = 1` and every node is even in `v`, so the network output `F_NN = W . Phi(v)` (eq. (4),
/// in mm/s^2 like the friction it models) is a magnitude; the controller multiplies it by
/// `sign(v)` to get the jump at `v = 0`. `v_s` (mm/s) is the velocity scale, 1 in the paper.
///
/// One `exp` per evaluation: the nodes are successive powers of one number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JumpBasis<T> {
    /// `-1 / v_s` (s/mm), negated once here rather than at every evaluation (exact).
    neg_inv_v_s: T,
}

impl<T: Real> JumpBasis<T> {
    /// The basis with velocity scale `v_s` (mm/s), which must be finite and > 0.
    pub fn new(v_s: T) -> Result<Self, ConfigError> {
        let v_s = check::positive("v_s", v_s)?;
        Ok(Self {
            neg_inv_v_s: -(T::one() / v_s),
        })
    }

    /// The velocity scale `v_s` (mm/s).
    pub fn v_s(&self) -> T {
        -T::one() / self.neg_inv_v_s
    }

    /// `Phi(v)` of eq. (3) at velocity `v` (mm/s). Every node lies in [0, 1].
    #[inline]
    pub fn eval<const N: usize>(&self, v: T) -> SVector<T, N> {
        // q = 1 - exp(-|v| / v_s);  phi_1 = 1, phi_(i+1) = phi_i * q
        let q = T::one() - (v.abs() * self.neg_inv_v_s).exp();
        let mut phi = SVector::<T, N>::zeros();
        let mut power = T::one();
        for node in phi.iter_mut() {
            *node = power;
            power *= q;
        }
        phi
    }

    /// The network output `F_NN = W . Phi(v)` of eq. (4) and (19) (mm/s^2), without the sign.
    #[inline]
    pub fn output<const N: usize>(&self, w: &SVector<T, N>, v: T) -> T {
        w.dot(&self.eval::<N>(v))
    }
}
