//! The metrics of docs/design.md §5, accumulated sample by sample so that memory does not grow with
//! the simulated duration.

use serde::{Deserialize, Serialize};

use crate::scenario::ControllerKind;

/// The scores of one run, over the controller samples `k = 0..n` (error `e = x - x_d` in mm,
/// control `u` in V, sample time `Ts` in s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metrics {
    /// The controller that ran; none for metrics not made by a run (e.g. accumulated by hand).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerKind>,
    /// Number of controller samples scored.
    pub samples: u64,
    /// Root mean square error `sqrt(sum e_k^2 / n)` (mm).
    pub e_rms: f64,
    /// Largest error `max |e_k|` (mm).
    pub e_max: f64,
    /// Steady-state error band `max |e_k|` over `t_k >= t_settle` (mm): the paper's "stable
    /// range". None (omitted) when the run ends before `t_settle`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e_ss: Option<f64>,
    /// Integral of the absolute error `sum |e_k| Ts` (mm s).
    pub iae: f64,
    /// Root mean square control `sqrt(sum u_k^2 / n)` (V).
    pub u_rms: f64,
    /// Largest control magnitude `max |u_k|` (V).
    pub u_max: f64,
    /// Total variation of the control per second, `sum |u_k - u_(k-1)| / (n Ts)` (V/s): chattering.
    pub u_tv: f64,
    /// Fraction of samples at which `u` was limited, by the controller or the actuator (0..1).
    pub sat_frac: f64,
    /// Samples at which the controller output its safe value instead of the law's (a
    /// non-finite or missing input, or a numeric fault).
    pub faults: u64,
    /// Samples at which each injected sensor or actuator fault acted (`[sensor.faults]`,
    /// `[actuator.faults]`); all zero without faults.
    #[serde(default)]
    pub fault_samples: FaultCounts,
    /// The network weights at the end (mm/s^2), for controllers that have them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w: Option<Vec<f64>>,
    /// The robust gain `km` at the end (mm/s^2), for controllers that have it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub km: Option<f64>,
}

/// Samples at which each kind of injected fault acted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultCounts {
    /// Samples at which the encoder held its last reading (`stuck`).
    pub stuck_samples: u64,
    /// Spikes added to the measured position (`spikes`).
    pub spikes: u64,
    /// Samples whose measurement arrived as NaN (`dropouts.nan_rate`).
    pub sensor_nan: u64,
    /// Samples without a measurement (`dropouts.missing_rate`).
    pub sensor_missing: u64,
    /// Samples at which the applied voltage was stuck at a set value (`saturated`).
    pub actuator_saturated: u64,
    /// Samples at which the applied voltage was 0 V (`dead`).
    pub actuator_dead: u64,
}

impl FaultCounts {
    /// Each count with its name, as the table and `--json` give them.
    pub fn named(&self) -> [(&'static str, u64); 6] {
        [
            ("stuck_samples", self.stuck_samples),
            ("spikes", self.spikes),
            ("sensor_nan", self.sensor_nan),
            ("sensor_missing", self.sensor_missing),
            ("actuator_saturated", self.actuator_saturated),
            ("actuator_dead", self.actuator_dead),
        ]
    }
}

/// Accumulates [`Metrics`] one sample at a time, in constant memory.
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    ts: f64,
    t_settle: f64,
    n: u64,
    sum_e2: f64,
    e_max: f64,
    e_ss: Option<f64>,
    sum_abs_e: f64,
    sum_u2: f64,
    u_max: f64,
    tv: f64,
    u_prev: Option<f64>,
    saturated: u64,
    faults: u64,
    fault_samples: FaultCounts,
}

impl MetricsAccumulator {
    /// An empty accumulator for sample time `ts` (s) and settling time `t_settle` (s).
    pub fn new(ts: f64, t_settle: f64) -> Self {
        Self {
            ts,
            t_settle,
            n: 0,
            sum_e2: 0.0,
            e_max: 0.0,
            e_ss: None,
            sum_abs_e: 0.0,
            sum_u2: 0.0,
            u_max: 0.0,
            tv: 0.0,
            u_prev: None,
            saturated: 0,
            faults: 0,
            fault_samples: FaultCounts::default(),
        }
    }

    /// Scores sample `k` at time `t` (s): error `e` (mm), control `u` (V), whether `u` was
    /// limited, and whether the controller faulted.
    pub fn push(&mut self, t: f64, e: f64, u: f64, saturated: bool, fault: bool) {
        let abs_e = e.abs();
        self.n += 1;
        self.sum_e2 += e * e;
        self.e_max = self.e_max.max(abs_e);
        if t >= self.t_settle {
            self.e_ss = Some(self.e_ss.map_or(abs_e, |m| m.max(abs_e)));
        }
        self.sum_abs_e += abs_e;
        self.sum_u2 += u * u;
        self.u_max = self.u_max.max(u.abs());
        if let Some(prev) = self.u_prev {
            self.tv += (u - prev).abs();
        }
        self.u_prev = Some(u);
        self.saturated += u64::from(saturated);
        self.faults += u64::from(fault);
    }

    /// Counts the injected faults of one sample: the encoder stuck, a spike, a NaN or missing
    /// measurement, the actuator stuck at a voltage or dead.
    pub fn push_injected(&mut self, f: crate::trace::Faults) {
        use crate::trace::Faults as F;
        let c = &mut self.fault_samples;
        c.stuck_samples += u64::from(f.contains(F::STUCK));
        c.spikes += u64::from(f.contains(F::SPIKE));
        c.sensor_nan += u64::from(f.contains(F::SENSOR_NAN));
        c.sensor_missing += u64::from(f.contains(F::SENSOR_MISSING));
        c.actuator_saturated += u64::from(f.contains(F::ACTUATOR_SATURATED));
        c.actuator_dead += u64::from(f.contains(F::ACTUATOR_DEAD));
    }

    /// The metrics so far, with the final weights and robust gain if the controller has them.
    pub fn finish(&self, w: Option<Vec<f64>>, km: Option<f64>) -> Metrics {
        let n = self.n.max(1) as f64;
        Metrics {
            controller: None,
            samples: self.n,
            e_rms: (self.sum_e2 / n).sqrt(),
            e_max: self.e_max,
            e_ss: self.e_ss,
            iae: self.sum_abs_e * self.ts,
            u_rms: (self.sum_u2 / n).sqrt(),
            u_max: self.u_max,
            u_tv: self.tv / (n * self.ts),
            sat_frac: self.saturated as f64 / n,
            faults: self.faults,
            fault_samples: self.fault_samples,
            w,
            km,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// e_k = sin(2 pi k / 100) over 1000 samples at Ts = 1e-3 (10 whole periods):
    /// sum e^2 / n = 1/2 exactly for whole periods, so e_rms = 1/sqrt(2); max |e| = 1 (k = 25);
    /// sum |e| Ts -> (2/pi) n Ts = 0.6366 (the mean of |sin|), to O(1/100^2).
    /// u_k = (-1)^k: |u_k - u_(k-1)| = 2 at 999 steps over n Ts = 1 s: u_tv = 1998 V/s.
    #[test]
    fn metrics_of_known_signals() {
        let ts = 1e-3;
        let mut acc = MetricsAccumulator::new(ts, 0.5);
        for k in 0..1000 {
            let t = k as f64 * ts;
            let e = (2.0 * std::f64::consts::PI * k as f64 / 100.0).sin();
            let u = if k % 2 == 0 { 1.0 } else { -1.0 };
            acc.push(t, e, u, k % 4 == 0, k == 7);
        }
        let m = acc.finish(Some(vec![1.0]), Some(0.5));
        assert_eq!(m.samples, 1000);
        assert!((m.e_rms - 0.5f64.sqrt()).abs() < 1e-12);
        assert!((m.e_max - 1.0).abs() < 1e-12);
        assert!((m.e_ss.expect("t reaches 0.5 s") - 1.0).abs() < 1e-12);
        assert!((m.iae - 2.0 / std::f64::consts::PI).abs() < 1e-3);
        assert_eq!(m.u_rms, 1.0);
        assert_eq!(m.u_max, 1.0);
        assert!((m.u_tv - 1998.0).abs() < 1e-9);
        assert_eq!(m.sat_frac, 0.25);
        assert_eq!(m.faults, 1);
    }

    /// e_ss takes only the samples at or after t_settle: a transient of 5 mm before 1 s does not
    /// count, a band of 0.01 mm after it does; and a run shorter than t_settle has no e_ss.
    #[test]
    fn steady_state_band_ignores_the_transient() {
        let mut acc = MetricsAccumulator::new(0.1, 1.0);
        for k in 0..20 {
            let t = k as f64 * 0.1;
            acc.push(
                t,
                if t < 1.0 - 1e-9 { 5.0 } else { 0.01 },
                0.0,
                false,
                false,
            );
        }
        let m = acc.finish(None, None);
        assert_eq!(m.e_max, 5.0);
        assert_eq!(m.e_ss, Some(0.01));

        let mut short = MetricsAccumulator::new(0.1, 1.0);
        short.push(0.0, 1.0, 0.0, false, false);
        assert_eq!(short.finish(None, None).e_ss, None);
    }
}
