//! A C2 ramp-in window from rest, applicable to any reference.

use super::{RefSample, Reference};
use crate::error::{ConfigError, non_negative};

/// Blends a reference `r(t)` in from rest over `T = duration` seconds:
///
/// ```text
/// x_d(t)   = h + w(t) (r(t) - h),             h = r(0) (the hold position)
/// x_d'(t)  = w' (r - h) + w r'
/// x_d''(t) = w'' (r - h) + 2 w' r' + w r''    (product rule, exact)
/// w(t) = 10 s^3 - 15 s^4 + 6 s^5,  s = clamp(t / T, 0, 1)   (C2: w', w'' vanish at both ends)
/// ```
///
/// So `x_d(0) = r(0)` with `x_d'(0) = x_d''(0) = 0`, and `x_d = r` for `t >= T`. `T = 0` is
/// no ramp. Before `t = 0` it holds `r(0)` at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct RampIn<R> {
    inner: R,
    duration: f64,
    hold: f64,
}

impl<R: Reference> RampIn<R> {
    /// `inner` ramped in over `duration` (s, finite, `>= 0`; error names `ramp_in`).
    pub fn new(inner: R, duration: f64) -> Result<Self, ConfigError> {
        let duration = non_negative("ramp_in", duration)?;
        let hold = inner.sample(0.0).x;
        Ok(Self {
            inner,
            duration,
            hold,
        })
    }

    /// The reference being ramped in.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// The window `(w, w', w'')` at `t`.
    fn window(&self, t: f64) -> (f64, f64, f64) {
        if self.duration == 0.0 || t >= self.duration {
            return (1.0, 0.0, 0.0);
        }
        if t <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let d = self.duration;
        let s = t / d;
        let s2 = s * s;
        let s3 = s2 * s;
        let one_s = 1.0 - s;
        // w = 10 s^3 - 15 s^4 + 6 s^5, w' = 30 s^2 (1-s)^2 / T, w'' = 60 s (1-s) (1-2s) / T^2
        let w = s3 * (10.0 - 15.0 * s + 6.0 * s2);
        let w1 = 30.0 * s2 * one_s * one_s / d;
        let w2 = 60.0 * s * one_s * (1.0 - 2.0 * s) / (d * d);
        (w, w1, w2)
    }
}

impl<R: Reference> Reference for RampIn<R> {
    fn sample(&self, t: f64) -> RefSample {
        let (w, w1, w2) = self.window(t);
        if w == 1.0 && w1 == 0.0 {
            return self.inner.sample(t);
        }
        if w == 0.0 && w1 == 0.0 && w2 == 0.0 {
            return RefSample {
                x: self.hold,
                v: 0.0,
                a: 0.0,
            };
        }
        let r = self.inner.sample(t);
        let dr = r.x - self.hold;
        RefSample {
            // x_d = h + w (r - h)
            x: self.hold + w * dr,
            // x_d' = w' (r - h) + w r'
            v: w1 * dr + w * r.v,
            // x_d'' = w'' (r - h) + 2 w' r' + w r''
            a: w2 * dr + 2.0 * w1 * r.v + w * r.a,
        }
    }
}
