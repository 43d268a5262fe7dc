//! The scalar type the controller is generic over, and the two nonlinearities of the law.

use nalgebra::RealField;

/// A real scalar the controller computes in: `f32` (Cortex-M4F, single-precision FPU) or `f64`
/// (host simulation). Any `nalgebra::RealField + Copy + Default` qualifies.
pub trait Real: RealField + Copy + Default {}

impl<T: RealField + Copy + Default> Real for T {}

/// Converts an `f64` constant to `T` (exact for `f64`, rounded to nearest for `f32`).
#[inline(always)]
pub(crate) fn c<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Converts `T` to `f64` for error reports (always succeeds for `f32`/`f64`).
pub(crate) fn to_f64<T: Real>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

/// `sign(x)` as the paper uses it: +1, -1, and `sign(0) = 0` (DESIGN.md §2). NaN maps to 0.
#[inline(always)]
pub fn sign<T: Real>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

/// The saturation function `sat(x) = clamp(x, -1, 1)`, the boundary-layer stand-in for `sign`.
#[inline(always)]
pub fn sat<T: Real>(x: T) -> T {
    x.clamp(-T::one(), T::one())
}

/// Whether every value is finite (neither NaN nor infinite).
#[inline(always)]
pub(crate) fn all_finite<T: Real>(values: &[T]) -> bool {
    values.iter().all(|v| v.is_finite())
}
