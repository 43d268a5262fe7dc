//! A smoothed triangle: constant-speed moves with smooth reversals.

use super::{RefSample, Reference};
use crate::error::{ConfigError, finite, positive};
use crate::friction::sign;

/// Smoothed triangle wave (`kind = "triangle"`); every field optional.
///
/// ```toml
/// [reference]
/// kind = "triangle"
/// amplitude = 1.0
/// period = 1.0
/// reversal = 0.1
/// offset = 0.0
/// ramp_in = 0.0
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct TriangleParams {
    /// Amplitude `A` (mm), finite and `> 0`: it moves between `offset - A` and `offset + A`;
    /// default 1.
    pub amplitude: f64,
    /// Period `P` (s), finite and `> 0`; default 1.
    pub period: f64,
    /// Duration `T_r` of each reversal (s), `0 < T_r <= P / 2`; default 0.1.
    pub reversal: f64,
    /// Offset (mm), finite; default 0.
    pub offset: f64,
    /// Ramp-in duration (s), finite and `>= 0`; default 0 (none).
    pub ramp_in: f64,
}

impl Default for TriangleParams {
    fn default() -> Self {
        Self {
            amplitude: 1.0,
            period: 1.0,
            reversal: 0.1,
            offset: 0.0,
            ramp_in: 0.0,
        }
    }
}

impl TriangleParams {
    /// Validates and builds the triangle (without its ramp-in).
    pub fn build(&self) -> Result<SmoothTriangle, ConfigError> {
        let amplitude = positive("amplitude", self.amplitude)?;
        let period = positive("period", self.period)?;
        let reversal = positive("reversal", self.reversal)?;
        if reversal > period / 2.0 {
            return Err(ConfigError::invalid(
                "reversal",
                reversal,
                format!("a duration <= period / 2 = {}", period / 2.0),
            ));
        }
        Ok(SmoothTriangle {
            amplitude,
            period,
            reversal,
            offset: finite("offset", self.offset)?,
            // V = A / (P/4 - 3 T_r / 16)
            speed: amplitude / (period / 4.0 - 3.0 * reversal / 16.0),
        })
    }
}

/// Smoothed triangle: `x_d(0) = offset` moving up at speed `V`, peak `offset + A` at `P/4`,
/// trough `offset - A` at `3P/4`, period `P`.
///
/// Between reversals the speed is the constant `V = A / (P/4 - 3 T_r/16)`. Each reversal
/// lasts `T_r`, centred on the peak, and turns the velocity with the cubic smoothstep
/// `S(tau) = 3 tau^2 - 2 tau^3`: `v = +-V (1 - 2 S(tau))`, `tau` from 0 to 1 across it. So
/// `x_d` is C2 (the acceleration is continuous, `|x_d''| <= 3 V / T_r`), the jerk is not.
/// Near a peak, with `sigma = |t - t_peak|` and `tau = 1/2 + sigma / T_r`, the descent from the
/// peak is `D(sigma) = V T_r (G(tau) + 5/16)`, `G(tau) = 2 tau^3 - tau^4 - tau` (so that
/// `G' = 2 S - 1`), and `D = V (sigma - 3 T_r / 16)` past the reversal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothTriangle {
    /// Amplitude (mm).
    pub amplitude: f64,
    /// Period (s).
    pub period: f64,
    /// Reversal duration (s).
    pub reversal: f64,
    /// Offset (mm).
    pub offset: f64,
    /// Constant speed between reversals (mm/s).
    pub speed: f64,
}

impl SmoothTriangle {
    /// Descent from the peak `(D, D', D'')` after `sigma >= 0` seconds.
    fn descent(&self, sigma: f64) -> (f64, f64, f64) {
        let (v, tr) = (self.speed, self.reversal);
        if sigma < tr / 2.0 {
            let tau = 0.5 + sigma / tr;
            let tau2 = tau * tau;
            // S = 3 tau^2 - 2 tau^3, S' = 6 tau (1 - tau), G = 2 tau^3 - tau^4 - tau
            let s = tau2 * (3.0 - 2.0 * tau);
            let ds = 6.0 * tau * (1.0 - tau);
            let g = tau2 * tau * (2.0 - tau) - tau;
            // D = V T_r (G + 5/16), D' = V (2S - 1), D'' = 2 V S' / T_r
            (
                v * tr * (g + 5.0 / 16.0),
                v * (2.0 * s - 1.0),
                2.0 * v * ds / tr,
            )
        } else {
            // D = V (sigma - 3 T_r / 16)
            (v * (sigma - 3.0 * tr / 16.0), v, 0.0)
        }
    }
}

impl Reference for SmoothTriangle {
    fn sample(&self, t: f64) -> RefSample {
        let p = self.period;
        let u = t.rem_euclid(p);
        // s: time from the nearest extremum; dir = +1 at the peak, -1 at the trough
        let (s, dir) = if u < p / 2.0 {
            (u - p / 4.0, 1.0)
        } else {
            (u - 3.0 * p / 4.0, -1.0)
        };
        let (d, d1, d2) = self.descent(s.abs());
        RefSample {
            // x = offset + dir (A - D(|s|))
            x: self.offset + dir * (self.amplitude - d),
            // x' = -dir sign(s) D'(|s|)
            v: -dir * sign(s) * d1,
            // x'' = -dir D''(|s|)
            a: -dir * d2,
        }
    }
}
