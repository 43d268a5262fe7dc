//! The position sensor (and optional velocity measurement), sampled once per controller sample.

use crate::delay::DelayLine;
use crate::error::{ConfigError, non_negative};
use crate::faults::SensorFaults;
pub use crate::measurement::Measurement;
use crate::rng::{Gaussian, RandomStreams, StreamId};

/// Sensor parameters, `[sensor]`; every field optional. The defaults are an ideal sensor that
/// also measures velocity exactly (the paper's scenario).
///
/// ```toml
/// [sensor]
/// resolution = 1e-4        # mm (0.1 um encoder)
/// noise_std = 2e-5         # mm
/// delay = 1                # samples
/// measure_velocity = true
/// velocity_noise_std = 0.0 # mm/s
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct SensorParams {
    /// Position quantisation step (mm), finite and `>= 0`; 0 = none; default 0.
    pub resolution: f64,
    /// Standard deviation of the Gaussian position noise (mm), finite and `>= 0`; default 0.
    pub noise_std: f64,
    /// Delay of the measurement (controller samples); default 0.
    pub delay: usize,
    /// Whether the velocity is measured too; default true.
    pub measure_velocity: bool,
    /// Standard deviation of the Gaussian velocity noise (mm/s), finite and `>= 0`; default 0.
    pub velocity_noise_std: f64,
    /// `[sensor.faults]`: a stuck encoder, spikes, lost samples; default none. Checked and
    /// applied by [`SensorFaults::build`], which needs the run's sample time and length.
    #[cfg_attr(
        feature = "serde",
        serde(
            skip_serializing_if = "SensorFaults::is_none",
            deserialize_with = "crate::serde_table::table"
        )
    )]
    pub faults: SensorFaults,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            resolution: 0.0,
            noise_std: 0.0,
            delay: 0,
            measure_velocity: true,
            velocity_noise_std: 0.0,
            faults: SensorFaults::default(),
        }
    }
}

impl SensorParams {
    /// Validates every field, naming it relative to `[sensor]`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::delay::check_delay("delay", self.delay)?;
        non_negative("resolution", self.resolution)?;
        non_negative("noise_std", self.noise_std)?;
        non_negative("velocity_noise_std", self.velocity_noise_std)?;
        if self.velocity_noise_std > 0.0 && !self.measure_velocity {
            return Err(ConfigError::invalid(
                "velocity_noise_std",
                self.velocity_noise_std,
                "0 when measure_velocity = false",
            ));
        }
        Ok(())
    }
}

/// The sensor, applied once per controller sample:
///
/// ```text
/// x_m[k] = Q(x[k - n] + e_x[k - n]),   Q(y) = q round(y / q)  (q = resolution; Q = id for q = 0)
/// v_m[k] = v[k - n] + e_v[k - n]
/// ```
///
/// with `n = delay`, `e_x ~ N(0, noise_std^2)` on stream [`StreamId::SENSOR_POSITION`] and
/// `e_v ~ N(0, velocity_noise_std^2)` on [`StreamId::SENSOR_VELOCITY`], one draw per sample
/// each (none when its std is 0). Until `n` samples have been taken, the first measurement is
/// repeated (the mover was at rest before `t = 0`). Quantisation rounds to the nearest level
/// (error within `+- q/2`).
#[derive(Debug, Clone)]
pub struct Sensor {
    resolution: f64,
    noise_std: f64,
    velocity_noise_std: f64,
    measure_velocity: bool,
    pos_noise: Gaussian,
    vel_noise: Gaussian,
    delay: DelayLine<Measurement>,
}

impl Sensor {
    /// Validates `params` (errors name `sensor.<param>`) and builds the sensor on `streams`.
    pub fn new(params: &SensorParams, streams: &RandomStreams) -> Result<Self, ConfigError> {
        params.validate().map_err(|e| e.within("sensor"))?;
        Ok(Self {
            resolution: params.resolution,
            noise_std: params.noise_std,
            velocity_noise_std: params.velocity_noise_std,
            measure_velocity: params.measure_velocity,
            pos_noise: Gaussian::new(streams, StreamId::SENSOR_POSITION),
            vel_noise: Gaussian::new(streams, StreamId::SENSOR_VELOCITY),
            delay: DelayLine::new(params.delay, None),
        })
    }

    /// Measures the true position `x` (mm) and velocity `v` (mm/s) of this sample and returns
    /// the (delayed) measurement.
    pub fn measure(&mut self, x: f64, v: f64) -> Measurement {
        // x_n = x + e_x
        let mut xm = x;
        if self.noise_std > 0.0 {
            xm += self.noise_std * self.pos_noise.sample();
        }
        // Q(y) = q round(y / q)
        if self.resolution > 0.0 {
            xm = self.resolution * (xm / self.resolution).round();
        }
        let vm = if self.measure_velocity {
            // v_n = v + e_v
            let mut vm = v;
            if self.velocity_noise_std > 0.0 {
                vm += self.velocity_noise_std * self.vel_noise.sample();
            }
            Some(vm)
        } else {
            None
        };
        self.delay.push(Measurement { x: xm, v: vm })
    }
}
