//! Disturbances `d(t)` of eq. (1) (mm/s^2, added straight to `x''`).
//!
//! Every disturbance is a deterministic function of `t` once built (the random one included), so
//! the integrator's stages, rejected adaptive steps and repeated runs all see the same `d(t)`.

use rand_chacha::ChaCha8Rng;
use rand_core::Rng;

use crate::error::{ConfigError, finite, non_negative, positive};
use crate::rng::{RandomStreams, StreamId, box_muller};

/// Scenario choice of disturbance, `[disturbance]`, tagged by `kind`; default none.
///
/// ```toml
/// [disturbance]
/// kind = "sum"
///
/// [[disturbance.terms]]
/// kind = "sine"
/// amplitude = 2.0
/// frequency = 5.0
///
/// [[disturbance.terms]]
/// kind = "noise"
/// std = 0.5
/// bandwidth = 50.0
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize),
    serde(tag = "kind", rename_all = "kebab-case")
)]
pub enum DisturbanceConfig {
    /// `d = 0` (`kind = "none"`).
    #[default]
    None,
    /// `d = value` (`kind = "constant"`).
    Constant(ConstantDisturbance),
    /// `d = amplitude sin(2 pi frequency t + phase)` (`kind = "sine"`).
    Sine(SineDisturbance),
    /// `d = value` for `t >= time`, 0 before (`kind = "step"`).
    Step(StepDisturbance),
    /// Band-limited seeded Gaussian noise (`kind = "noise"`), see [`BandLimitedNoise`].
    Noise(NoiseDisturbance),
    /// The sum of several terms (`kind = "sum"`).
    Sum(SumDisturbance),
}

/// `d = value` (mm/s^2).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct ConstantDisturbance {
    /// The constant (mm/s^2), finite.
    pub value: f64,
}

/// `d = amplitude sin(2 pi frequency t + phase)`.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct SineDisturbance {
    /// Amplitude (mm/s^2), finite.
    pub amplitude: f64,
    /// Frequency (Hz), finite and `>= 0`.
    pub frequency: f64,
    /// Phase (rad), finite; default 0.
    #[cfg_attr(feature = "serde", serde(default))]
    pub phase: f64,
}

/// `d = value` for `t >= time`, 0 before.
///
/// The jump is exact in `d(t)` (right-continuous: `d(time) = value`). Fixed-step RK4 takes an
/// `O(h)` local error in the substep that contains `time`; even on a substep boundary the last
/// stage (weight 1/6) of the substep ending there sees the new value, so the response starts
/// `h/6` early. The adaptive integrator narrows its step onto the jump (down to `h_min`).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StepDisturbance {
    /// Time of the step (s), finite.
    pub time: f64,
    /// Value after the step (mm/s^2), finite.
    pub value: f64,
}

/// Band-limited Gaussian noise, see [`BandLimitedNoise`].
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct NoiseDisturbance {
    /// Root-mean-square value (mm/s^2), finite and `>= 0`.
    pub std: f64,
    /// Bandwidth (Hz), finite and `> 0`: the power spectrum is 3 dB down at this frequency.
    pub bandwidth: f64,
}

/// The sum of several disturbance terms.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct SumDisturbance {
    /// The terms (may be empty, or nest further sums).
    pub terms: Vec<DisturbanceConfig>,
}

/// Read in two steps (see [`crate::serde_tagged`]), so that an error names the key inside the
/// section and `kind` = a variant without settings takes no other key.
#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for DisturbanceConfig {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        const VARIANTS: &[&str] = &["none", "constant", "sine", "step", "noise", "sum"];
        crate::serde_tagged::deserialize_tagged(deserializer, "kind", VARIANTS, |name, body| {
            Ok(match name {
                "none" => body.none().map(|()| Self::None)?,
                "constant" => Self::Constant(body.settings()?),
                "sine" => Self::Sine(body.settings()?),
                "step" => Self::Step(body.settings()?),
                "noise" => Self::Noise(body.settings()?),
                "sum" => Self::Sum(body.settings()?),
                _ => return Err(body.unknown(VARIANTS)),
            })
        })
    }
}

/// The schema of what the reader above accepts (see `serde_tagged::tagged_schema`).
#[cfg(feature = "schema")]
impl schemars::JsonSchema for DisturbanceConfig {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "DisturbanceConfig".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        use crate::serde_tagged::{SchemaVariant, tagged_schema};
        tagged_schema(
            "kind",
            "The disturbance d(t) of eq. (1) (mm/s^2), chosen by `kind`; default \"none\".",
            vec![
                SchemaVariant::bare("none", "d = 0 (the default)."),
                SchemaVariant::with::<ConstantDisturbance>(generator, "constant", "d = value."),
                SchemaVariant::with::<SineDisturbance>(
                    generator,
                    "sine",
                    "d = amplitude sin(2 pi frequency t + phase).",
                ),
                SchemaVariant::with::<StepDisturbance>(
                    generator,
                    "step",
                    "d = value for t >= time, 0 before.",
                ),
                SchemaVariant::with::<NoiseDisturbance>(
                    generator,
                    "noise",
                    "Band-limited Gaussian noise, seeded by the scenario's seed.",
                ),
                SchemaVariant::with::<SumDisturbance>(
                    generator,
                    "sum",
                    "The sum of the terms in `terms`, each a disturbance with its own kind.",
                ),
            ],
        )
    }
}

impl DisturbanceConfig {
    /// Validates and builds the disturbance. Random terms draw from `streams`: the `k`-th noise
    /// term (depth first) uses [`StreamId::disturbance_noise`]`(k)`. Errors name the parameter
    /// relative to this section (`terms[1].bandwidth`).
    pub fn build(&self, streams: &RandomStreams) -> Result<Disturbance, ConfigError> {
        let mut noise_count = 0;
        self.build_inner(streams, &mut noise_count)
    }

    /// Validates without keeping the built disturbance.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.build(&RandomStreams::new(0)).map(|_| ())
    }

    fn build_inner(
        &self,
        streams: &RandomStreams,
        noise_count: &mut u64,
    ) -> Result<Disturbance, ConfigError> {
        Ok(match self {
            Self::None => Disturbance::None,
            Self::Constant(c) => Disturbance::Constant(finite("value", c.value)?),
            Self::Sine(s) => Disturbance::Sine {
                amplitude: finite("amplitude", s.amplitude)?,
                omega: core::f64::consts::TAU * non_negative("frequency", s.frequency)?,
                phase: finite("phase", s.phase)?,
            },
            Self::Step(s) => Disturbance::Step {
                time: finite("time", s.time)?,
                value: finite("value", s.value)?,
            },
            Self::Noise(n) => {
                let id = StreamId::disturbance_noise(*noise_count);
                *noise_count += 1;
                Disturbance::Noise(Box::new(BandLimitedNoise::new(
                    non_negative("std", n.std)?,
                    positive("bandwidth", n.bandwidth)?,
                    streams,
                    id,
                )))
            }
            Self::Sum(s) => {
                let mut terms = Vec::with_capacity(s.terms.len());
                for (i, term) in s.terms.iter().enumerate() {
                    terms.push(
                        term.build_inner(streams, noise_count)
                            .map_err(|e| e.within(&format!("terms[{i}]")))?,
                    );
                }
                Disturbance::Sum(terms)
            }
        })
    }
}

/// A built disturbance `d(t)` (mm/s^2).
#[derive(Debug, Clone)]
pub enum Disturbance {
    /// `d = 0`.
    None,
    /// `d = c`.
    Constant(f64),
    /// `d = amplitude sin(omega t + phase)`.
    Sine {
        /// mm/s^2.
        amplitude: f64,
        /// rad/s.
        omega: f64,
        /// rad.
        phase: f64,
    },
    /// `d = value` for `t >= time`.
    Step {
        /// s.
        time: f64,
        /// mm/s^2.
        value: f64,
    },
    /// Band-limited noise (boxed: it carries its generator and knot cache).
    Noise(Box<BandLimitedNoise>),
    /// Sum of terms.
    Sum(Vec<Disturbance>),
}

impl Disturbance {
    /// `d(t)` (mm/s^2). Takes `&mut self` only to cache the noise's random knots; the value is a
    /// pure function of `t`.
    #[inline]
    pub fn value(&mut self, t: f64) -> f64 {
        // The simulator asks at every integrator stage: the common case costs no call.
        match self {
            Self::None => 0.0,
            _ => self.evaluate(t),
        }
    }

    /// `d(t)` of every kind.
    fn evaluate(&mut self, t: f64) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Constant(c) => *c,
            // d = A sin(omega t + phase)
            Self::Sine {
                amplitude,
                omega,
                phase,
            } => *amplitude * (*omega * t + *phase).sin(),
            Self::Step { time, value } => {
                if t >= *time {
                    *value
                } else {
                    0.0
                }
            }
            Self::Noise(n) => n.value(t),
            Self::Sum(terms) => terms.iter_mut().map(|d| d.value(t)).sum(),
        }
    }
}

/// Knots per second per Hz of bandwidth: `1 / x` where `sinc(x)^8 = 1/2`, so that the power
/// spectrum of the cubic B-spline of white knots, `sinc(f / rate)^8`, is 3 dB down at the
/// bandwidth.
pub const KNOTS_PER_HZ: f64 = 4.395_373_368_317_56;

/// Mean over a knot interval of `sum_i B_i(u)^2` for the uniform cubic B-spline:
/// `integral B3(s)^2 ds = B7(0) = 151/315`, the variance of the spline of unit-variance knots.
pub const BSPLINE_MEAN_VARIANCE: f64 = 151.0 / 315.0;

/// Knots cached per block: one ChaCha refill of 64 words gives 16 knots of 4 words each.
const BLOCK: usize = 16;

/// Band-limited Gaussian noise: a uniform cubic B-spline through white Gaussian knots.
///
/// Knot `n` (n = -1, 0, 1, ...) sits at `t = n / rate`, `rate = KNOTS_PER_HZ * bandwidth`, and
/// is `c_n = std / sqrt(151/315) * N_n`, with `N_n` the first Box-Muller output of the 32-bit
/// words `4 (n + 1) .. 4 (n + 1) + 3` of the noise's ChaCha8 sub-stream (read by seeking, so a
/// knot depends only on the seed, the stream and `n`). With `s = t rate = i + u`:
///
/// ```text
/// d(t) = (1-u)^3/6 c_(i-1) + (3u^3 - 6u^2 + 4)/6 c_i + (-3u^3 + 3u^2 + 3u + 1)/6 c_(i+1) + u^3/6 c_(i+2)
/// ```
///
/// `d` is C2 in `t`, its time-averaged variance is `std^2`, and its power spectrum falls as
/// `sinc(f / rate)^8`. Times before 0 read as `t = 0`.
#[derive(Debug, Clone)]
pub struct BandLimitedNoise {
    scale: f64,
    rate: f64,
    rng: ChaCha8Rng,
    cache: [(u64, [f64; BLOCK]); 2],
}

impl BandLimitedNoise {
    /// Noise of RMS `std` (mm/s^2) and `bandwidth` (Hz) on sub-stream `id` of `streams`.
    /// Both must be finite, `std >= 0`, `bandwidth > 0` (use [`DisturbanceConfig::build`] for
    /// validation).
    pub fn new(std: f64, bandwidth: f64, streams: &RandomStreams, id: StreamId) -> Self {
        Self {
            scale: std / BSPLINE_MEAN_VARIANCE.sqrt(),
            rate: KNOTS_PER_HZ * bandwidth,
            rng: streams.stream(id),
            cache: [(u64::MAX, [0.0; BLOCK]); 2],
        }
    }

    /// Knot rate (1/s).
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// The unscaled knot `N_(j-1)` (standard normal), `j >= 0`.
    fn knot(&mut self, j: u64) -> f64 {
        let block = j / BLOCK as u64;
        let slot = (block % 2) as usize;
        if self.cache[slot].0 != block {
            self.rng
                .set_word_pos(u128::from(block) * (BLOCK as u128) * 4);
            let mut values = [0.0; BLOCK];
            for v in &mut values {
                let a = self.rng.next_u64();
                let b = self.rng.next_u64();
                *v = box_muller(a, b).0;
            }
            self.cache[slot] = (block, values);
        }
        self.cache[slot].1[(j % BLOCK as u64) as usize]
    }

    /// `d(t)` (mm/s^2).
    pub fn value(&mut self, t: f64) -> f64 {
        if self.scale == 0.0 {
            return 0.0;
        }
        let s = if t > 0.0 { t * self.rate } else { 0.0 };
        let fl = s.floor();
        let u = s - fl;
        // knot c_(i-1) has index j = i (j = n + 1)
        let j = fl as u64;
        // saturating: a non-finite or huge t must not overflow the index
        let (c0, c1, c2, c3) = (
            self.knot(j),
            self.knot(j.saturating_add(1)),
            self.knot(j.saturating_add(2)),
            self.knot(j.saturating_add(3)),
        );
        let u2 = u * u;
        let u3 = u2 * u;
        let one_u = 1.0 - u;
        // cubic B-spline basis
        let b0 = one_u * one_u * one_u / 6.0;
        let b1 = (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0;
        let b2 = (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0;
        let b3 = u3 / 6.0;
        self.scale * (b0 * c0 + b1 * c1 + b2 * c2 + b3 * c3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knots_constant_is_the_3db_point() {
        let x = 1.0 / KNOTS_PER_HZ;
        let sinc = (core::f64::consts::PI * x).sin() / (core::f64::consts::PI * x);
        assert!((sinc.powi(8) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn bspline_mean_variance_by_quadrature() {
        let n = 100_000;
        let mut acc = 0.0;
        for k in 0..n {
            let u = (k as f64 + 0.5) / n as f64;
            let b = [
                (1.0 - u).powi(3) / 6.0,
                (3.0 * u.powi(3) - 6.0 * u * u + 4.0) / 6.0,
                (-3.0 * u.powi(3) + 3.0 * u * u + 3.0 * u + 1.0) / 6.0,
                u.powi(3) / 6.0,
            ];
            acc += b.iter().map(|x| x * x).sum::<f64>();
        }
        assert!((acc / n as f64 - BSPLINE_MEAN_VARIANCE).abs() < 1e-9);
    }

    #[test]
    fn noise_rms_and_query_order_independence() {
        let streams = RandomStreams::new(42);
        let mut a = BandLimitedNoise::new(2.0, 100.0, &streams, StreamId(300));
        let mut b = BandLimitedNoise::new(2.0, 100.0, &streams, StreamId(300));
        // a sweeps forward; b is queried backwards: the same function of t.
        let ts: Vec<f64> = (0..20_000).map(|k| k as f64 * 1.37e-3).collect();
        let fwd: Vec<f64> = ts.iter().map(|&t| a.value(t)).collect();
        for (i, &t) in ts.iter().enumerate().rev() {
            assert_eq!(b.value(t), fwd[i]);
        }
        // RMS over ~12000 knots: within a few percent of std = 2.
        let rms = (fwd.iter().map(|x| x * x).sum::<f64>() / fwd.len() as f64).sqrt();
        assert!((rms - 2.0).abs() < 0.1, "rms {rms}");
    }

    #[test]
    fn sum_error_names_the_term() {
        let cfg = DisturbanceConfig::Sum(SumDisturbance {
            terms: vec![
                DisturbanceConfig::Constant(ConstantDisturbance { value: 1.0 }),
                DisturbanceConfig::Noise(NoiseDisturbance {
                    std: 1.0,
                    bandwidth: 0.0,
                }),
            ],
        });
        let err = cfg.validate().expect_err("bandwidth 0 is invalid");
        assert_eq!(err.param(), Some("terms[1].bandwidth"));
    }
}
