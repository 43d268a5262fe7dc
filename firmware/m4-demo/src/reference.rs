//! The paper's reference `x_d = A sin(2 pi f t)` (mm) with its exact derivatives, at a cost of
//! about twenty multiply-adds per sample and without drift.
//!
//! Why not `sin`/`cos` of libm: `sinf` and `cosf` reduce the argument and evaluate in `f64`, in
//! software on the Cortex-M4F's single-precision FPU, about 2200 instructions per sample for the
//! two, seven times the controller's step; the instruction count is meant to be the
//! controller's. Why not a rotation recurrence
//! (`(s, c) <- (s cos d + c sin d, c cos d - s sin d)`): in `f32` it drifts by up to 1e-4 mm over
//! a period, and re-synchronising it at each period makes a jump in `x_d` far larger than the
//! 1e-6 mm tracking band it is meant to measure.
//!
//! What it does instead: `f T_s` is `1 / P` for an integer `P` (10000 samples at 1 Hz and
//! 10 kHz), so the phase at sample `k` is exactly `2 pi (k mod P) / P`. The sample counter is
//! kept as a quadrant and an index `r` inside it (an integer, and the same integer in `T`, where
//! it is exact), reduced by symmetry to an angle in `[0, pi/4]`, where truncated Taylor series
//! give `sin` and `cos` to within an ulp or two of the correctly rounded value (terms up to
//! `x^9`, `x^10` in `f32`, `x^17`, `x^18` in `f64`). No error accumulates from sample to sample.

use ismc_nn::{Real, Reference};

/// Taylor coefficients of `sin(x) / x` in `x^2`: `(-1)^n / (2n + 1)!`.
const SIN: [f64; 9] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];

/// Taylor coefficients of `cos(x)` in `x^2`: `(-1)^n / (2n)!`.
const COS: [f64; 10] = [
    1.0,
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
    -1.0 / 6_402_373_705_728_000.0,
];

/// `x_d(t) = amplitude sin(2 pi t / (P Ts))` (mm), `x_d'`, `x_d''` at successive samples
/// `t_k = k Ts`, `k = 0, 1, ...`; `P`, the samples per period, a multiple of 4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SineReference<T> {
    /// Samples per quarter period, `P / 4`.
    quarter: u32,
    /// The quarter period the next sample is in, 0..4.
    quadrant: u32,
    /// The next sample's index inside its quarter, 0..quarter.
    r: u32,
    /// `r`, exactly, in `T`.
    r_t: T,
    /// `P / 4` in `T`.
    quarter_t: T,
    /// The phase step `2 pi / P` (rad).
    dphase: T,
    /// `amplitude`, `amplitude omega`, `-amplitude omega^2` (mm, mm/s, mm/s^2).
    x_scale: T,
    v_scale: T,
    a_scale: T,
    sin_c: [T; 9],
    cos_c: [T; 10],
}

impl<T: Real> SineReference<T> {
    /// A sine of `amplitude` (mm) with `period_samples` samples of `ts` (s) per period. `None`
    /// unless `period_samples` is a positive multiple of 4 below 2^24 (so that every index is an
    /// exact `f32`) and `ts`, `amplitude` are finite, `ts > 0`.
    pub fn new(amplitude: f64, period_samples: u32, ts: f64) -> Option<Self> {
        let valid = period_samples > 0
            && period_samples.is_multiple_of(4)
            && period_samples < 1 << 24
            && ts.is_finite()
            && ts > 0.0
            && amplitude.is_finite();
        if !valid {
            return None;
        }
        let t = |x: f64| T::from_subset(&x);
        let omega = core::f64::consts::TAU / (f64::from(period_samples) * ts);
        Some(Self {
            quarter: period_samples / 4,
            quadrant: 0,
            r: 0,
            r_t: T::zero(),
            quarter_t: t(f64::from(period_samples / 4)),
            dphase: t(core::f64::consts::TAU / f64::from(period_samples)),
            x_scale: t(amplitude),
            v_scale: t(amplitude * omega),
            a_scale: t(-amplitude * omega * omega),
            sin_c: SIN.map(t),
            cos_c: COS.map(t),
        })
    }

    /// `sin(x)` and `cos(x)` for `x` in `[0, pi/4]`.
    #[inline]
    fn sin_cos(&self, x: T) -> (T, T) {
        // Enough terms for the precision of T: the first one left out is below 2e-9 (f32) or
        // 1e-19 (f64) at pi/4. Constant after monomorphisation, so the loops unroll.
        let (ns, nc) = if core::mem::size_of::<T>() <= 4 {
            (5, 6)
        } else {
            (9, 10)
        };
        let x2 = x * x;
        // Horner in x^2: sin = x (s0 + x^2 (s1 + ...)),  cos = c0 + x^2 (c1 + ...)
        let mut s = self.sin_c[ns - 1];
        for c in self.sin_c[..ns - 1].iter().rev() {
            s = s * x2 + *c;
        }
        let mut c = self.cos_c[nc - 1];
        for k in self.cos_c[..nc - 1].iter().rev() {
            c = c * x2 + *k;
        }
        (x * s, c)
    }

    /// The reference at the next sample, then a step forward by one sample.
    #[inline]
    pub fn next_sample(&mut self) -> Reference<T> {
        // Inside the quarter: the angle 2 pi r / P in [0, pi/2), from [0, pi/4] by
        // sin(pi/2 - y) = cos(y).
        let (s0, c0) = if 2 * self.r <= self.quarter {
            self.sin_cos(self.r_t * self.dphase)
        } else {
            let (s, c) = self.sin_cos((self.quarter_t - self.r_t) * self.dphase);
            (c, s)
        };
        // Whole quarters: sin(q pi/2 + y), cos(q pi/2 + y).
        let (sin, cos) = match self.quadrant {
            0 => (s0, c0),
            1 => (c0, -s0),
            2 => (-s0, -c0),
            _ => (-c0, s0),
        };
        self.r += 1;
        self.r_t += T::one();
        if self.r == self.quarter {
            self.r = 0;
            self.r_t = T::zero();
            self.quadrant = (self.quadrant + 1) & 3;
        }
        Reference {
            x: self.x_scale * sin,
            v: self.v_scale * cos,
            a: self.a_scale * sin,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over two periods of the paper's reference, against `sin`/`cos` of std in f64.
    fn max_errors<T: Real>() -> (f64, f64, f64) {
        let p = 10_000;
        let mut r = SineReference::<T>::new(1.0, p, 1e-4).expect("valid");
        let w = core::f64::consts::TAU;
        let mut worst = (0.0_f64, 0.0_f64, 0.0_f64);
        for k in 0..2 * p {
            let s = r.next_sample();
            let phase: f64 = w * f64::from(k % p) / f64::from(p);
            let (sin, cos) = (f64::sin(phase), f64::cos(phase));
            let f = |x: T| -> f64 { x.to_subset().expect("f32 and f64 convert") };
            worst.0 = f64::max(worst.0, f64::abs(f(s.x) - sin));
            worst.1 = f64::max(worst.1, f64::abs(f(s.v) - w * cos) / w);
            worst.2 = f64::max(worst.2, f64::abs(f(s.a) + w * w * sin) / (w * w));
        }
        worst
    }

    /// Errors relative to the amplitude (1, omega, omega^2), against ulp(1) = 1.19e-7 of f32:
    /// measured 0.6, 1.0 and 0.9 ulp (the products by omega and omega^2 round too).
    #[test]
    fn f32_reference_is_within_two_ulp() {
        let (x, v, a) = max_errors::<f32>();
        let two_ulp = 2.0 * f64::from(f32::EPSILON);
        assert!(
            x < two_ulp && v < two_ulp && a < two_ulp,
            "{x:e} {v:e} {a:e}"
        );
    }

    #[test]
    fn f64_reference_is_within_a_few_ulp() {
        // The truth is off too: its phase 2 pi k / P, rounded near 2 pi, moves sin by up to
        // 4.4e-16.
        let (x, v, a) = max_errors::<f64>();
        assert!(x < 2e-15 && v < 2e-15 && a < 2e-15, "{x:e} {v:e} {a:e}");
    }

    #[test]
    fn exact_at_the_quarters() {
        let mut r = SineReference::<f32>::new(1.0, 8, 0.125).expect("valid");
        let quarters: Vec<Reference<f32>> = (0..8).map(|_| r.next_sample()).step_by(2).collect();
        let sines: Vec<f32> = quarters.iter().map(|s| s.x).collect();
        assert_eq!(sines, [0.0, 1.0, 0.0, -1.0]);
    }

    #[test]
    fn refuses_periods_that_are_not_a_multiple_of_4() {
        assert!(SineReference::<f32>::new(1.0, 10_002, 1e-4).is_none());
        assert!(SineReference::<f32>::new(1.0, 0, 1e-4).is_none());
        assert!(SineReference::<f32>::new(1.0, 10_000, 0.0).is_none());
    }
}
