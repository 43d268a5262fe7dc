//! The one error type of the crate: a settings value that cannot make a working controller.

use core::fmt;

/// What is wrong with a settings parameter. The `Display` text says what would be right.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Problem {
    /// The value is NaN or infinite; every parameter must be finite.
    NotFinite,
    /// The value must be strictly positive (> 0).
    NotPositive,
    /// The value must be non-negative (>= 0).
    Negative,
    /// The value must be non-zero.
    Zero,
    /// A required parameter was not given.
    Missing,
    /// A frequency at or above the Nyquist frequency `1 / (2 Ts)`, in Hz.
    AboveNyquist {
        /// The Nyquist frequency for this sample time (Hz).
        nyquist_hz: f64,
    },
    /// A rate so large that one explicit-Euler step of length `Ts` would overshoot zero:
    /// `Ts * rate` must be at most 1.
    TooFastForSampleTime {
        /// The largest admissible value of the rate (1/s) at this sample time.
        max: f64,
    },
    /// A gain so large that one explicit-Euler step of length `Ts` would overshoot: the
    /// product named must be at most 1.
    TooLargeForSampleTime {
        /// The product that must not exceed 1, as it is written (e.g. `ts * kappa * max(l)`).
        product: &'static str,
        /// The largest admissible value of the parameter at this sample time.
        max: f64,
    },
    /// The value must lie in the closed interval `[lo, hi]`.
    OutOfRange {
        /// The lowest admissible value.
        lo: f64,
        /// The highest admissible value.
        hi: f64,
    },
    /// The parameter cannot be set together with another setting.
    Excludes {
        /// The other setting, as it is written (e.g. `velocity = estimated`).
        other: &'static str,
    },
    /// The parameter needs another setting, which is not given.
    Requires {
        /// The setting it needs, as it is written (e.g. `model_errors = true`).
        other: &'static str,
    },
    /// The value must be strictly greater than another parameter's.
    NotAbove {
        /// The other parameter's name.
        other: &'static str,
        /// The other parameter's value.
        bound: f64,
    },
    /// The value must not exceed another parameter's.
    Above {
        /// The other parameter's name.
        other: &'static str,
        /// The other parameter's value.
        bound: f64,
    },
    /// A cutoff so low that the filter's pole `exp(-2 pi f Ts)` rounds to 1 in the scalar type:
    /// the filter would never move from its first value.
    TooLowForSampleTime {
        /// The lowest cutoff (Hz) whose pole is below 1 at this sample time.
        min_hz: f64,
    },
    /// A gain whose magnitude must lie in `[lo, hi]`: `lo` the smallest normal number and `hi`
    /// its reciprocal, so that the gain and its reciprocal are both normal numbers (a `b0` of
    /// 8e307 makes `u = .../b0` subnormal, and the law's precision is lost).
    MagnitudeOutOfRange {
        /// The smallest admissible magnitude.
        lo: f64,
        /// The largest admissible magnitude.
        hi: f64,
    },
    /// A threshold the quantity it is compared with can never reach.
    NeverReached {
        /// The quantity, as it is written (e.g. `lambda_min(Q)`).
        quantity: &'static str,
        /// The most the quantity can be.
        most: f64,
        /// How `most` follows from the settings, and what the threshold would then do.
        why: &'static str,
    },
}

/// A settings parameter that cannot make a working controller: which one, its value, and why.
///
/// Returned by every `build()` in this crate; a built controller never panics on its settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigError {
    /// The parameter's name as it appears in the settings struct (and in scenario files).
    pub parameter: &'static str,
    /// For vector parameters (`l`, `lambda`, `w0`): the element at fault.
    pub index: Option<usize>,
    /// The offending value (NaN when the parameter is missing).
    pub found: f64,
    /// What is wrong, and so what would be right.
    pub problem: Problem,
}

impl ConfigError {
    pub(crate) fn new(parameter: &'static str, found: f64, problem: Problem) -> Self {
        Self {
            parameter,
            index: None,
            found,
            problem,
        }
    }

    pub(crate) fn at(mut self, index: usize) -> Self {
        self.index = Some(index);
        self
    }
}

impl fmt::Display for Problem {
    /// What would be right, e.g. "must be > 0".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Problem::NotFinite => write!(f, "must be a finite number"),
            Problem::NotPositive => write!(f, "must be > 0"),
            Problem::Negative => write!(f, "must be >= 0"),
            Problem::Zero => write!(f, "must be non-zero"),
            Problem::Missing => write!(f, "is required but was not given"),
            Problem::AboveNyquist { nyquist_hz } => write!(
                f,
                "must be below the Nyquist frequency 1/(2 ts) = {} Hz",
                Number(nyquist_hz)
            ),
            Problem::TooFastForSampleTime { max } => write!(
                f,
                "is too fast for the sample time: ts * value must be <= 1, so at most {}",
                Number(max)
            ),
            Problem::TooLargeForSampleTime { product, max } => write!(
                f,
                "is too large for the sample time: {product} must be <= 1, so at most {}",
                Number(max)
            ),
            Problem::OutOfRange { lo, hi } => {
                write!(f, "must lie in [{}, {}]", Number(lo), Number(hi))
            }
            Problem::Excludes { other } => write!(f, "cannot be set together with `{other}`"),
            Problem::Requires { other } => write!(f, "needs `{other}`, which is not set"),
            Problem::NotAbove { other, bound } => {
                write!(f, "must be greater than `{other}` = {}", Number(bound))
            }
            Problem::Above { other, bound } => {
                write!(f, "must not exceed `{other}` = {}", Number(bound))
            }
            Problem::TooLowForSampleTime { min_hz } => write!(
                f,
                "is too low for the sample time: the pole exp(-2 pi value ts) rounds to 1 and the \
                 filter never moves, so at least {} Hz",
                Number(min_hz)
            ),
            Problem::MagnitudeOutOfRange { lo, hi } => write!(
                f,
                "must have a magnitude in [{}, {}], so that it and its reciprocal are normal \
                 numbers",
                Number(lo),
                Number(hi)
            ),
            Problem::NeverReached {
                quantity,
                most,
                why,
            } => write!(
                f,
                "is above the most {quantity} can be, {} = {why}",
                Number(most)
            ),
        }
    }
}

/// A number as a person reads it: plain in a moderate range, in exponent form outside it
/// (`1e300`, not three hundred digits).
#[derive(Clone, Copy, Debug)]
pub struct Number(pub f64);

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-4..1e7).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}", self.parameter)?;
        if let Some(i) = self.index {
            write!(f, "[{i}]")?;
        }
        if self.problem == Problem::Missing {
            return write!(f, "` {}", self.problem);
        }
        write!(f, "` = {}: {}", Number(self.found), self.problem)
    }
}

impl core::error::Error for ConfigError {}

/// Checks on one scalar parameter, each returning the error that names it.
pub(crate) mod check {
    use super::{ConfigError, Problem};
    use crate::real::{Real, to_f64};

    pub(crate) fn finite<T: Real>(name: &'static str, x: T) -> Result<T, ConfigError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(ConfigError::new(name, to_f64(x), Problem::NotFinite))
        }
    }

    pub(crate) fn positive<T: Real>(name: &'static str, x: T) -> Result<T, ConfigError> {
        finite(name, x)?;
        if x > T::zero() {
            Ok(x)
        } else {
            Err(ConfigError::new(name, to_f64(x), Problem::NotPositive))
        }
    }

    pub(crate) fn non_negative<T: Real>(name: &'static str, x: T) -> Result<T, ConfigError> {
        finite(name, x)?;
        if x >= T::zero() {
            Ok(x)
        } else {
            Err(ConfigError::new(name, to_f64(x), Problem::Negative))
        }
    }

    pub(crate) fn non_zero<T: Real>(name: &'static str, x: T) -> Result<T, ConfigError> {
        finite(name, x)?;
        if x != T::zero() {
            Ok(x)
        } else {
            Err(ConfigError::new(name, to_f64(x), Problem::Zero))
        }
    }

    /// The magnitudes `[4 / MAX, MAX / 4]` of `T`: each of them and its reciprocal is a
    /// normal number (`4 / MAX` is the smallest normal number, `MIN_POSITIVE`, to one ulp).
    pub(crate) fn invertible_range<T: Real>() -> (T, T) {
        let max = T::max_value().unwrap_or_else(T::one);
        let four = T::one() + T::one() + T::one() + T::one();
        (four / max, max / four)
    }

    /// A gain that is divided by: non-zero, and it and its reciprocal normal numbers of `T`.
    pub(crate) fn invertible<T: Real>(name: &'static str, x: T) -> Result<T, ConfigError> {
        non_zero(name, x)?;
        let (lo, hi) = invertible_range::<T>();
        if x.abs() >= lo && x.abs() <= hi {
            Ok(x)
        } else {
            Err(ConfigError::new(
                name,
                to_f64(x),
                Problem::MagnitudeOutOfRange {
                    lo: to_f64(lo),
                    hi: to_f64(hi),
                },
            ))
        }
    }

    /// A decay rate applied by explicit Euler: `0 <= rate` and `ts * rate <= 1`.
    pub(crate) fn euler_rate<T: Real>(
        name: &'static str,
        rate: T,
        ts: T,
    ) -> Result<T, ConfigError> {
        non_negative(name, rate)?;
        if ts * rate <= T::one() {
            Ok(rate)
        } else {
            Err(ConfigError::new(
                name,
                to_f64(rate),
                Problem::TooFastForSampleTime {
                    max: 1.0 / to_f64(ts),
                },
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_invertible_range_is_normal_both_ways() {
        let (lo, hi) = super::check::invertible_range::<f64>();
        assert_eq!(lo, f64::MIN_POSITIVE.next_up());
        for x in [lo, hi, 1.0 / lo, 1.0 / hi] {
            assert!(x.is_normal(), "{x}");
        }
        let (lo, hi) = super::check::invertible_range::<f32>();
        assert!(lo >= f32::MIN_POSITIVE && lo <= f32::MIN_POSITIVE.next_up());
        for x in [lo, hi, 1.0 / lo, 1.0 / hi] {
            assert!(x.is_normal(), "{x}");
        }
    }
}
