//! Sensor and actuator faults, injected at chosen times or at seeded random samples:
//! `[sensor.faults]` (a stuck encoder, spikes, dropouts) and `[actuator.faults]` (an actuator
//! stuck at a voltage, a dead actuator).
//!
//! Faults act on controller samples `k` (`t_k = k Ts`). An interval `{ t0, duration }` covers
//! the samples `k0 <= k < k0 + n` with `k0 = round(t0 / Ts)` and `n = round(duration / Ts)`,
//! so it lasts exactly `n` samples. Random faults draw one 64-bit word per sample each, from
//! their own sub-stream of the scenario's seed ([`StreamId::SENSOR_SPIKES`],
//! [`StreamId::SENSOR_DROPOUTS`]), whatever happens at that sample: the same seed gives the
//! same faults, and enabling one kind never moves another's.

use rand_chacha::ChaCha8Rng;
use rand_core::Rng;

use crate::error::{ConfigError, finite, non_negative, positive};
use crate::measurement::Measurement;
use crate::rng::{RandomStreams, StreamId, unit_open0};

/// A time interval `[t0, t0 + duration)` of a run.
///
/// ```toml
/// stuck = [{ t0 = 1.0, duration = 0.02 }]   # s, s
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        expecting = "an interval { t0 = ..., duration = ... } in seconds"
    )
)]
pub struct Interval {
    /// Start (s), finite and `>= 0`; rounded to the nearest controller sample.
    pub t0: f64,
    /// Length (s), finite and at least one controller sample; rounded to whole samples.
    /// The interval must end by the end of the run.
    pub duration: f64,
}

/// An actuator stuck at one voltage over an interval (a saturated or latched amplifier).
///
/// ```toml
/// saturated = [{ t0 = 2.0, duration = 0.01, u = 10.0 }]   # s, s, V
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        expecting = "an interval with a voltage { t0 = ..., duration = ..., u = ... } in s, s, V"
    )
)]
pub struct StuckOutput {
    /// Start (s), as [`Interval::t0`].
    pub t0: f64,
    /// Length (s), as [`Interval::duration`].
    pub duration: f64,
    /// The voltage applied to the plant throughout (V), finite and inside the actuator's limits
    /// `[u_min, u_max]` where they are set (`u = u_max` is an amplifier saturated high).
    pub u: f64,
}

/// Position spikes: at each sample, with probability `rate`, `+amplitude` or `-amplitude`
/// (equally likely) is added to the measured position.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        expecting = "spikes { rate = ..., amplitude = ... }: a probability per sample and mm"
    )
)]
pub struct Spikes {
    /// Probability of a spike at each sample (dimensionless), in `[0, 1]`.
    pub rate: f64,
    /// Size of a spike (mm), finite and `> 0`.
    pub amplitude: f64,
}

/// Lost samples: at each sample, with probability `nan_rate` the measurement arrives as NaN
/// (position and velocity), and with probability `missing_rate` no measurement arrives at all.
/// The two are exclusive: `nan_rate + missing_rate <= 1`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        default,
        expecting = "dropouts { nan_rate = ..., missing_rate = ... }: probabilities per sample"
    )
)]
pub struct Dropouts {
    /// Probability that a sample's measurement is NaN (dimensionless), in `[0, 1]`; default 0.
    pub nan_rate: f64,
    /// Probability that a sample has no measurement (dimensionless), in `[0, 1]`; default 0.
    pub missing_rate: f64,
}

/// `[sensor.faults]`; every field optional, the default is a sensor without faults. Faults act
/// on the measurement as the controller receives it (after the sensor's delay).
///
/// ```toml
/// [sensor.faults]
/// stuck = [{ t0 = 1.0, duration = 0.02 }]          # the encoder holds its last reading
/// spikes = { rate = 1e-3, amplitude = 0.05 }       # mm
/// dropouts = { nan_rate = 1e-3, missing_rate = 1e-3 }
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        default,
        expecting = "a table of sensor faults: stuck, spikes, dropouts"
    )
)]
pub struct SensorFaults {
    /// Intervals over which the position reading holds the value it had at the sample before
    /// the interval (the first reading, for an interval from `t = 0`); the measured velocity,
    /// a separate channel, is not affected. In time order, not overlapping.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Vec::is_empty"))]
    pub stuck: Vec<Interval>,
    /// Random position spikes; default none.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub spikes: Option<Spikes>,
    /// Random lost samples; default none.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub dropouts: Option<Dropouts>,
}

/// `[actuator.faults]`; every field optional, the default is an actuator without faults. Faults
/// replace the voltage applied to the plant (after the actuator's limits and delay); the
/// controller does not see them.
///
/// ```toml
/// [actuator.faults]
/// saturated = [{ t0 = 2.0, duration = 0.01, u = 10.0 }]   # s, s, V
/// dead = [{ t0 = 3.0, duration = 0.01 }]                  # u = 0 V
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        default,
        expecting = "a table of actuator faults: saturated, dead"
    )
)]
pub struct ActuatorFaults {
    /// Intervals over which the applied voltage is stuck at a given `u`. In time order, not
    /// overlapping each other or `dead`.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Vec::is_empty"))]
    pub saturated: Vec<StuckOutput>,
    /// Intervals over which the applied voltage is 0 V (a dead amplifier). In time order, not
    /// overlapping each other or `saturated`.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Vec::is_empty"))]
    pub dead: Vec<Interval>,
}

impl SensorFaults {
    /// Whether no fault is configured.
    pub fn is_none(&self) -> bool {
        *self == Self::default()
    }

    /// Validates the faults for a run of `samples` samples of `ts` s (errors name
    /// `stuck[i].t0`, `spikes.rate`, ...) and builds their injector on `streams`.
    pub fn build(
        &self,
        ts: f64,
        samples: u64,
        streams: &RandomStreams,
    ) -> Result<SensorFaultInjector, ConfigError> {
        let stuck = windows(
            "stuck",
            self.stuck.iter().map(|i| (i.t0, i.duration)),
            ts,
            samples,
        )?;
        let spikes = match &self.spikes {
            Some(s) => {
                probability("spikes.rate", s.rate)?;
                positive("spikes.amplitude", s.amplitude)?;
                Some((*s, streams.stream(StreamId::SENSOR_SPIKES)))
            }
            None => None,
        };
        let dropouts = match &self.dropouts {
            Some(d) => {
                probability("dropouts.nan_rate", d.nan_rate)?;
                probability("dropouts.missing_rate", d.missing_rate)?;
                if d.nan_rate + d.missing_rate > 1.0 {
                    return Err(ConfigError::invalid(
                        "dropouts.missing_rate",
                        d.missing_rate,
                        format!(
                            "at most 1 - nan_rate = {} (the two rates are probabilities of \
                             exclusive events at one sample)",
                            1.0 - d.nan_rate
                        ),
                    ));
                }
                Some((*d, streams.stream(StreamId::SENSOR_DROPOUTS)))
            }
            None => None,
        };
        Ok(SensorFaultInjector {
            stuck,
            spikes,
            dropouts,
            last_x: None,
            held: None,
        })
    }
}

impl ActuatorFaults {
    /// Whether no fault is configured.
    pub fn is_none(&self) -> bool {
        *self == Self::default()
    }

    /// Validates the faults for a run of `samples` samples of `ts` s, with the actuator's
    /// limits `u_min`, `u_max` (V, `None` = unlimited; errors name `saturated[i].u`, ...), and
    /// builds their injector.
    pub fn build(
        &self,
        ts: f64,
        samples: u64,
        u_min: Option<f64>,
        u_max: Option<f64>,
    ) -> Result<ActuatorFaultInjector, ConfigError> {
        let saturated = windows(
            "saturated",
            self.saturated.iter().map(|s| (s.t0, s.duration)),
            ts,
            samples,
        )?;
        for (i, s) in self.saturated.iter().enumerate() {
            let key = format!("saturated[{i}].u");
            finite(&key, s.u)?;
            let lo = u_min.unwrap_or(f64::NEG_INFINITY);
            let hi = u_max.unwrap_or(f64::INFINITY);
            if !(lo..=hi).contains(&s.u) {
                return Err(ConfigError::invalid(
                    key,
                    s.u,
                    format!(
                        "a voltage inside the actuator's limits [{}, {}] V",
                        shown(lo),
                        shown(hi)
                    ),
                ));
            }
        }
        let dead = windows(
            "dead",
            self.dead.iter().map(|i| (i.t0, i.duration)),
            ts,
            samples,
        )?;
        // The two kinds must not overlap either: at one sample the applied voltage is one value.
        for (i, &(a0, a1)) in saturated.iter().enumerate() {
            if let Some(j) = dead.iter().position(|&(b0, b1)| a0 < b1 && b0 < a1) {
                return Err(ConfigError::invalid(
                    format!("dead[{j}].t0"),
                    self.dead[j].t0,
                    format!(
                        "an interval that does not overlap saturated[{i}] \
                         ([{}, {}) s): the actuator cannot be dead and stuck at once",
                        seconds(a0 as f64 * ts),
                        seconds(a1 as f64 * ts)
                    ),
                ));
            }
        }
        Ok(ActuatorFaultInjector {
            saturated: saturated
                .into_iter()
                .zip(self.saturated.iter().map(|s| s.u))
                .collect(),
            dead,
        })
    }
}

/// A time (s) as a person reads it: `k Ts` to 12 significant digits (2.502, not
/// 2.5020000000000002).
fn seconds(t: f64) -> f64 {
    format!("{t:.11e}").parse().unwrap_or(t)
}

/// A number as a person reads it in a message: plain in a moderate range, in exponent form
/// outside it (`1e300`, not three hundred digits), as `ismc_nn::Number` shows them.
fn shown(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Checks that `p` is a probability.
fn probability(param: &str, p: f64) -> Result<f64, ConfigError> {
    if (0.0..=1.0).contains(&p) {
        Ok(p)
    } else {
        Err(ConfigError::invalid(
            param,
            p,
            "a probability per sample in [0, 1]",
        ))
    }
}

/// The sample windows `[k0, k1)` of intervals `(t0, duration)` (s) under `key`, checked: start
/// `>= 0`, at least one sample long, inside the run of `samples` samples, in time order and
/// not overlapping.
fn windows(
    key: &str,
    intervals: impl Iterator<Item = (f64, f64)>,
    ts: f64,
    samples: u64,
) -> Result<Vec<(u64, u64)>, ConfigError> {
    let end = seconds(samples as f64 * ts);
    let last = seconds(samples.saturating_sub(1) as f64 * ts);
    let mut out: Vec<(u64, u64)> = Vec::new();
    for (i, (t0, duration)) in intervals.enumerate() {
        let name = |field: &str| format!("{key}[{i}].{field}");
        non_negative(&name("t0"), t0)?;
        finite(&name("duration"), duration)?;
        let k0 = (t0 / ts).round();
        let n = (duration / ts).round();
        if n < 1.0 {
            return Err(ConfigError::invalid(
                name("duration"),
                duration,
                format!("at least one controller sample, ts = {ts} s"),
            ));
        }
        if k0 + n > samples as f64 {
            return Err(ConfigError::invalid(
                name("duration"),
                duration,
                format!(
                    "an interval that ends by the end of the run: t0 + duration <= {end} s \
                     (t0 = {} s; the last sample is at {last} s)",
                    shown(t0)
                ),
            ));
        }
        let (k0, k1) = (k0 as u64, (k0 + n) as u64);
        if let Some(&(_, prev_end)) = out.last()
            && k0 < prev_end
        {
            return Err(ConfigError::invalid(
                name("t0"),
                t0,
                format!(
                    "a start at or after the end of {key}[{}] ({} s): intervals in time order, \
                     not overlapping",
                    i - 1,
                    seconds(prev_end as f64 * ts)
                ),
            ));
        }
        out.push((k0, k1));
    }
    Ok(out)
}

/// Whether sample `k` is inside one of `windows` (sorted, disjoint).
fn inside(windows: &[(u64, u64)], k: u64) -> Option<usize> {
    windows.iter().position(|&(k0, k1)| (k0..k1).contains(&k))
}

/// What the sensor's faults did at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SensorFaultEvents {
    /// The position reading was held (a stuck encoder).
    pub stuck: bool,
    /// A spike was added to the position.
    pub spike: bool,
    /// The measurement arrived as NaN.
    pub nan: bool,
    /// No measurement arrived.
    pub missing: bool,
}

/// The sensor's faults at work over one run, built by [`SensorFaults::build`].
#[derive(Debug, Clone)]
pub struct SensorFaultInjector {
    stuck: Vec<(u64, u64)>,
    spikes: Option<(Spikes, ChaCha8Rng)>,
    dropouts: Option<(Dropouts, ChaCha8Rng)>,
    /// The last position reading before faults (mm).
    last_x: Option<f64>,
    /// The reading a stuck encoder holds (mm).
    held: Option<f64>,
}

impl SensorFaultInjector {
    /// Applies the faults of sample `k` to the measurement `m`: `None` when no measurement
    /// arrives. Call once per sample, in order.
    pub fn apply(&mut self, k: u64, m: Measurement) -> (Option<Measurement>, SensorFaultEvents) {
        let mut events = SensorFaultEvents::default();
        let mut out = m;
        if inside(&self.stuck, k).is_some() {
            let held = *self.held.get_or_insert(self.last_x.unwrap_or(m.x));
            out.x = held;
            events.stuck = true;
        } else {
            self.held = None;
        }
        self.last_x = Some(m.x);
        // One word per sample for each random kind, whatever happens.
        if let Some((s, rng)) = &mut self.spikes {
            let bits = rng.next_u64();
            if unit_open0(bits) <= s.rate {
                // The lowest bit, which unit_open0 does not use, gives the sign.
                out.x += if bits & 1 == 1 {
                    s.amplitude
                } else {
                    -s.amplitude
                };
                events.spike = true;
            }
        }
        if let Some((d, rng)) = &mut self.dropouts {
            let u = unit_open0(rng.next_u64());
            if u <= d.nan_rate {
                events = SensorFaultEvents {
                    nan: true,
                    spike: false,
                    ..events
                };
                return (
                    Some(Measurement {
                        x: f64::NAN,
                        v: m.v.map(|_| f64::NAN),
                    }),
                    events,
                );
            } else if u <= d.nan_rate + d.missing_rate {
                events = SensorFaultEvents {
                    missing: true,
                    spike: false,
                    ..events
                };
                return (None, events);
            }
        }
        (Some(out), events)
    }
}

/// What the actuator's faults did at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ActuatorFaultEvents {
    /// The applied voltage was stuck at a configured value.
    pub saturated: bool,
    /// The applied voltage was 0 V (a dead actuator).
    pub dead: bool,
}

/// The actuator's faults at work over one run, built by [`ActuatorFaults::build`].
#[derive(Debug, Clone)]
pub struct ActuatorFaultInjector {
    saturated: Vec<((u64, u64), f64)>,
    dead: Vec<(u64, u64)>,
}

impl ActuatorFaultInjector {
    /// The voltage (V) applied to the plant at sample `k` in place of `u` (V), and what the
    /// faults did.
    pub fn apply(&self, k: u64, u: f64) -> (f64, ActuatorFaultEvents) {
        if let Some(&(_, stuck)) = self
            .saturated
            .iter()
            .find(|((k0, k1), _)| (*k0..*k1).contains(&k))
        {
            return (
                stuck,
                ActuatorFaultEvents {
                    saturated: true,
                    dead: false,
                },
            );
        }
        if inside(&self.dead, k).is_some() {
            return (
                0.0,
                ActuatorFaultEvents {
                    saturated: false,
                    dead: true,
                },
            );
        }
        (u, ActuatorFaultEvents::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TS: f64 = 1e-3;

    fn interval(t0: f64, duration: f64) -> Interval {
        Interval { t0, duration }
    }

    #[test]
    fn a_stuck_encoder_holds_the_reading_before_the_interval_for_whole_samples() {
        let faults = SensorFaults {
            stuck: vec![interval(0.010, 0.005)],
            ..SensorFaults::default()
        };
        let mut f = faults
            .build(TS, 100, &RandomStreams::new(1))
            .expect("valid");
        let mut held = Vec::new();
        for k in 0..100u64 {
            let x = k as f64; // a reading that changes every sample
            let (m, ev) = f.apply(k, Measurement { x, v: Some(2.0) });
            let m = m.expect("a sample");
            assert_eq!(m.v, Some(2.0), "the velocity channel is not affected");
            if ev.stuck {
                held.push((k, m.x));
            } else {
                assert_eq!(m.x, x);
            }
        }
        // Samples 10..15, all holding the reading of sample 9.
        assert_eq!(held, (10..15).map(|k| (k, 9.0)).collect::<Vec<_>>());
    }

    #[test]
    fn random_faults_follow_their_rates_and_the_seed() {
        let faults = SensorFaults {
            spikes: Some(Spikes {
                rate: 0.1,
                amplitude: 0.5,
            }),
            dropouts: Some(Dropouts {
                nan_rate: 0.05,
                missing_rate: 0.02,
            }),
            ..SensorFaults::default()
        };
        let n = 100_000u64;
        let run = |seed| {
            let mut f = faults.build(TS, n, &RandomStreams::new(seed)).expect("ok");
            let mut counts = [0u64; 4];
            let mut spikes_up = 0u64;
            for k in 0..n {
                let (m, ev) = f.apply(k, Measurement { x: 1.0, v: None });
                counts[0] += u64::from(ev.spike);
                counts[1] += u64::from(ev.nan);
                counts[2] += u64::from(ev.missing);
                match m {
                    Some(m) if ev.nan => assert!(m.x.is_nan()),
                    Some(m) if ev.spike => {
                        assert!((m.x - 1.0).abs() == 0.5);
                        spikes_up += u64::from(m.x > 1.0);
                    }
                    Some(m) => assert_eq!(m.x, 1.0),
                    None => assert!(ev.missing),
                }
            }
            counts[3] = spikes_up;
            counts
        };
        let a = run(3);
        assert_eq!(a, run(3), "the same seed, the same faults");
        assert_ne!(a, run(4), "another seed, other faults");
        // Binomial counts: mean n p, standard deviation sqrt(n p (1 - p)); within 5 sigma.
        // A spike on a lost sample is not delivered: p_spike = 0.1 (1 - 0.07).
        for (count, p) in [(a[0], 0.1 * 0.93), (a[1], 0.05), (a[2], 0.02)] {
            let mean = n as f64 * p;
            let sigma = (n as f64 * p * (1.0 - p)).sqrt();
            assert!(
                (count as f64 - mean).abs() < 5.0 * sigma,
                "{count} vs {mean} +- {sigma}"
            );
        }
        // Signs: half of the spikes up.
        let half = a[0] as f64 / 2.0;
        assert!((a[3] as f64 - half).abs() < 5.0 * (a[0] as f64 / 4.0).sqrt());
    }

    #[test]
    fn actuator_faults_replace_the_applied_voltage() {
        let faults = ActuatorFaults {
            saturated: vec![StuckOutput {
                t0: 0.002,
                duration: 0.003,
                u: 10.0,
            }],
            dead: vec![interval(0.007, 0.001)],
        };
        let f = faults
            .build(TS, 10, Some(-10.0), Some(10.0))
            .expect("valid");
        let applied: Vec<f64> = (0..10).map(|k| f.apply(k, 1.5).0).collect();
        assert_eq!(
            applied,
            [1.5, 1.5, 10.0, 10.0, 10.0, 1.5, 1.5, 0.0, 1.5, 1.5]
        );
    }

    #[test]
    fn bad_settings_are_errors_that_name_the_key() {
        let streams = RandomStreams::new(0);
        let sensor = |f: SensorFaults| f.build(TS, 1000, &streams).expect_err("refused");
        let param = |e: ConfigError| e.param().expect("names a key").to_owned();
        let spikes = |rate, amplitude| SensorFaults {
            spikes: Some(Spikes { rate, amplitude }),
            ..SensorFaults::default()
        };
        assert_eq!(param(sensor(spikes(1.5, 1.0))), "spikes.rate");
        assert_eq!(param(sensor(spikes(f64::NAN, 1.0))), "spikes.rate");
        assert_eq!(
            param(sensor(spikes(0.1, f64::INFINITY))),
            "spikes.amplitude"
        );
        let drop = |nan_rate, missing_rate| SensorFaults {
            dropouts: Some(Dropouts {
                nan_rate,
                missing_rate,
            }),
            ..SensorFaults::default()
        };
        assert_eq!(param(sensor(drop(0.6, 0.6))), "dropouts.missing_rate");
        assert_eq!(param(sensor(drop(-0.1, 0.0))), "dropouts.nan_rate");
        let stuck = |list: Vec<Interval>| SensorFaults {
            stuck: list,
            ..SensorFaults::default()
        };
        let e = sensor(stuck(vec![interval(0.9, 0.2)]));
        assert_eq!(param(e.clone()), "stuck[0].duration");
        assert!(e.to_string().contains("end of the run"), "{e}");
        assert_eq!(
            param(sensor(stuck(vec![interval(-1.0, 0.1)]))),
            "stuck[0].t0"
        );
        assert_eq!(
            param(sensor(stuck(vec![interval(0.1, 1e-5)]))),
            "stuck[0].duration"
        );
        assert_eq!(
            param(sensor(stuck(vec![interval(0.1, 0.1), interval(0.15, 0.1)]))),
            "stuck[1].t0"
        );
        let actuator = |f: ActuatorFaults| {
            f.build(TS, 1000, Some(-5.0), Some(5.0))
                .expect_err("refused")
        };
        let sat = |u| ActuatorFaults {
            saturated: vec![StuckOutput {
                t0: 0.1,
                duration: 0.1,
                u,
            }],
            ..ActuatorFaults::default()
        };
        assert_eq!(param(actuator(sat(6.0))), "saturated[0].u");
        assert_eq!(param(actuator(sat(f64::NAN))), "saturated[0].u");
        let both = ActuatorFaults {
            dead: vec![interval(0.15, 0.1)],
            ..sat(5.0)
        };
        assert_eq!(param(actuator(both)), "dead[0].t0");
    }
}
