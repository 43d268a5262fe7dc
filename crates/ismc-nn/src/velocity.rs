//! Where the controller's velocity comes from: measured, or estimated from position alone.

use crate::error::{ConfigError, Problem, check};
use crate::real::{Real, c, to_f64};

/// How the controller obtains the velocity `x'` that eq. (10) and (22) use, in mm/s.
///
/// In a scenario file: `velocity = "measured"`, or
/// `velocity = { estimated = { cutoff_hz = 300.0 } }`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum VelocitySource<T> {
    /// The measurement carries the velocity (the paper scenario: exact).
    #[default]
    Measured,
    /// Estimated from position by a filtered differentiator: the backward difference of
    /// position through a first-order low-pass.
    Estimated {
        /// Cutoff frequency `f_c` of the differentiator's low-pass (Hz), in (0, 1/(2 Ts)).
        cutoff_hz: T,
    },
}

impl<T: Real> VelocitySource<T> {
    /// The estimator this source needs at sample time `ts` (s): none for a measured velocity.
    pub(crate) fn differentiator(&self, ts: T) -> Result<Option<Differentiator<T>>, ConfigError> {
        match *self {
            VelocitySource::Measured => Ok(None),
            VelocitySource::Estimated { cutoff_hz } => Differentiator::new(cutoff_hz, ts).map(Some),
        }
    }
}

/// The feedback velocity of one sample (mm/s): the estimate from position `x` (mm) when there is
/// an estimator (`samples` sample times after the previous position), else the measured
/// velocity. None when it is measured but missing or not finite: a fault.
#[inline]
pub(crate) fn feedback_velocity<T: Real>(
    estimator: Option<&Differentiator<T>>,
    state: &mut DifferentiatorState<T>,
    x: T,
    measured: Option<T>,
    samples: u32,
) -> Option<T> {
    match (estimator, measured) {
        (Some(d), _) => Some(d.update_after(state, x, samples)),
        (None, Some(v)) if v.is_finite() => Some(v),
        (None, _) => None,
    }
}

/// Which velocity feeds the friction compensation `W.Phi(v) sign(v)` and its adaptation (eq. (20)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum FrictionVelocity {
    /// The feedback velocity (measured or estimated), as in the paper.
    #[default]
    Feedback,
    /// The reference velocity `x_d'`: the usual feed-forward choice when the feedback velocity is
    /// noisy near reversals, where `sign(v)` would chatter.
    Reference,
}

/// A filtered differentiator: the backward difference of position through a first-order low-pass
/// whose pole is matched to the continuous one,
///
/// ```text
/// v_k = p v_(k-1) + (1 - p) (x_k - x_(k-1)) / Ts,     p = exp(-2 pi f_c Ts)
/// ```
///
/// `H(z) = (1 - p)(1 - z^-1) / (Ts (1 - p z^-1))`: unit gain on a ramp (a constant velocity is
/// recovered exactly once the transient `p^k` has decayed), `0 < p < 1` for every admissible
/// cutoff, so it never rings, and a lag of about `1 / (2 pi f_c)` s at low frequency.
/// The first sample primes the filter with `v = 0` (a motor starts at rest).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Differentiator<T> {
    /// `p = exp(-2 pi f_c Ts)`.
    pole: T,
    /// `(1 - p) / Ts` (1/s).
    gain: T,
}

/// What a [`Differentiator`] remembers between samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DifferentiatorState<T> {
    /// The previous position sample (mm).
    pub x_prev: T,
    /// The previous estimate (mm/s).
    pub v: T,
    /// Whether `x_prev` holds a sample yet.
    pub primed: bool,
}

impl<T: Real> Differentiator<T> {
    /// The differentiator for cutoff `cutoff_hz` (Hz) at sample time `ts` (s).
    /// The cutoff must be finite, > 0 and below the Nyquist frequency `1 / (2 ts)`.
    pub fn new(cutoff_hz: T, ts: T) -> Result<Self, ConfigError> {
        let ts = check::positive("ts", ts)?;
        let pole = matched_pole("cutoff_hz", cutoff_hz, ts)?;
        Ok(Self {
            pole,
            gain: (T::one() - pole) / ts,
        })
    }

    /// The pole `p = exp(-2 pi f_c Ts)` of the filter.
    pub fn pole(&self) -> T {
        self.pole
    }

    /// Feeds the position sample `x` (mm) and returns the velocity estimate (mm/s).
    #[inline]
    pub fn update(&self, state: &mut DifferentiatorState<T>, x: T) -> T {
        self.update_after(state, x, 1)
    }

    /// As [`Differentiator::update`], when `x` comes `samples` sample times after the previous
    /// one (samples were lost in between): the difference is divided by `samples Ts`, so a lost
    /// sample does not double the estimate.
    #[inline]
    pub fn update_after(&self, state: &mut DifferentiatorState<T>, x: T, samples: u32) -> T {
        if !state.primed {
            *state = DifferentiatorState {
                x_prev: x,
                v: T::zero(),
                primed: true,
            };
            return T::zero();
        }
        // v_k = p v_(k-1) + (1 - p) (x_k - x_(k-1)) / (n Ts), n = samples since x_(k-1)
        let n: T = c(f64::from(samples.max(1)));
        state.v = self.pole * state.v + self.gain * (x - state.x_prev) / n;
        state.x_prev = x;
        state.v
    }
}

/// The pole `p = exp(-2 pi f_c Ts)` of a first-order low-pass with cutoff `f_c` (Hz) at sample
/// time `ts` (s, already checked), after checking that `f_c` is finite, > 0, below the
/// Nyquist frequency `1 / (2 ts)` and high enough that `p` is below 1 in `T` (else the filter
/// would never move); errors name `parameter`.
fn matched_pole<T: Real>(parameter: &'static str, cutoff_hz: T, ts: T) -> Result<T, ConfigError> {
    let f = check::positive(parameter, cutoff_hz)?;
    let nyquist = c::<T>(0.5) / ts;
    if f >= nyquist {
        return Err(ConfigError::new(
            parameter,
            to_f64(f),
            Problem::AboveNyquist {
                nyquist_hz: to_f64(nyquist),
            },
        ));
    }
    let pole = (-T::two_pi() * f * ts).exp();
    if pole >= T::one() {
        // 1 - x is below 1 for x >= epsilon, and exp(-x) rounds to it
        return Err(ConfigError::new(
            parameter,
            to_f64(f),
            Problem::TooLowForSampleTime {
                min_hz: to_f64(T::default_epsilon() / (T::two_pi() * ts)),
            },
        ));
    }
    Ok(pole)
}

/// A first-order low-pass with its pole matched to the continuous one (unit gain at DC):
///
/// ```text
/// y_k = p y_(k-1) + (1 - p) x_k,     p = exp(-2 pi f_c Ts)
/// ```
///
/// The first sample primes it (`y_0 = x_0`), so a signal that starts away from 0 causes no
/// transient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass<T> {
    pole: T,
}

impl<T: Real> LowPass<T> {
    /// The filter for cutoff `cutoff_hz` (Hz) at sample time `ts` (s); the cutoff must be finite,
    /// > 0 and below the Nyquist frequency `1 / (2 ts)`. Errors name `parameter`.
    pub fn new(parameter: &'static str, cutoff_hz: T, ts: T) -> Result<Self, ConfigError> {
        let ts = check::positive("ts", ts)?;
        Ok(Self {
            pole: matched_pole(parameter, cutoff_hz, ts)?,
        })
    }

    /// The pole `p`.
    pub fn pole(&self) -> T {
        self.pole
    }

    /// Feeds `x` and returns the filtered value; `state` is the last output (none before the
    /// first sample).
    #[inline]
    pub fn update(&self, state: &mut Option<T>, x: T) -> T {
        // y_k = p y_(k-1) + (1 - p) x_k
        let y = match *state {
            Some(prev) => self.pole * prev + (T::one() - self.pole) * x,
            None => x,
        };
        *state = Some(y);
        y
    }
}
