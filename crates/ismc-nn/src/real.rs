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

/// `sign(x)` as the paper uses it: +1, -1, and `sign(0) = 0` (docs/design.md §2). NaN maps to 0.
#[inline(always)]
pub fn sign<T: Real>(x: T) -> T {
    // (x > 0) - (x < 0), as two selects rather than branches: theta's sign flips from one
    // sample to the next once the loop has converged, which a branch would mispredict.
    let positive = if x > T::zero() { T::one() } else { T::zero() };
    let negative = if x < T::zero() { T::one() } else { T::zero() };
    positive - negative
}

/// The saturation function `sat(x) = clamp(x, -1, 1)`, the boundary-layer stand-in for `sign`.
#[inline(always)]
pub fn sat<T: Real>(x: T) -> T {
    x.clamp(-T::one(), T::one())
}

/// Whether every value is finite (neither NaN nor infinite), with one comparison: `x * 0` is
/// `+-0` for every finite `x` and NaN otherwise (`inf * 0` is NaN), so the sum of the products
/// is `0` exactly when all are finite. No overflow is possible.
#[inline(always)]
pub(crate) fn all_finite<T: Real>(values: &[T]) -> bool {
    values.iter().fold(T::zero(), |sum, &v| sum + v * T::zero()) == T::zero()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_is_the_papers() {
        for (x, s) in [
            (2.5, 1.0),
            (5e-324, 1.0),
            (-1e300, -1.0),
            (-5e-324, -1.0),
            (0.0, 0.0),
            (-0.0, 0.0),
            (f64::INFINITY, 1.0),
            (f64::NEG_INFINITY, -1.0),
            (f64::NAN, 0.0),
        ] {
            assert_eq!(sign(x), s, "sign({x})");
            // 5e-324 is 0 in f32
            let single = x as f32;
            let expected = if single == 0.0 { 0.0 } else { s as f32 };
            assert_eq!(sign(single), expected, "sign({single})");
        }
    }

    /// One comparison decides, with no false alarm on huge finite values (whose sum would
    /// overflow) and no miss on one bad value among many.
    #[test]
    fn all_finite_by_cases() {
        assert!(all_finite::<f64>(&[]));
        assert!(all_finite(&[f64::MAX, f64::MAX, -f64::MAX, 5e-324, -0.0]));
        assert!(all_finite(&[f32::MAX, f32::MAX]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in 0..4 {
                let mut values = [1.0, -2.0, f64::MAX, 0.0];
                values[at] = bad;
                assert!(!all_finite(&values), "{bad} at {at}");
            }
        }
        assert!(!all_finite(&[f64::INFINITY, f64::NEG_INFINITY]));
    }
}
