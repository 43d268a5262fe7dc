//! The metrics of docs/design.md §5, accumulated sample by sample so that memory does not grow with
//! the simulated duration.

use serde::{Deserialize, Serialize};

use usm_scenario::ControllerKind;
use usm_scenario::plan::Move;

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
    /// The scores of the move, when the reference is one ([`Move::detect`]): `"move"` in
    /// `--json` and the trace; omitted for a reference that does not hold still at the end.
    #[serde(rename = "move", default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<MoveMetrics>,
}

/// The scores of a move (docs/design.md §5): how the true position `x` reaches and holds the
/// position the reference moves to. Times are counted from the reference's departure
/// (`t_start`), so that `settling_time - move_time` is the time the loop needs after the
/// reference has arrived: negative when it is within the band before the reference arrives.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveMetrics {
    /// The reference's position at `t = 0` (mm).
    pub start: f64,
    /// The position the reference moves to and holds until the end of the run (mm).
    pub target: f64,
    /// The settling band (mm): `[metrics] band`, or 1 % of `|target - start|` without it.
    pub band: f64,
    /// The reference's departure (s): the last sample before the first at which `x_d`, `x_d'`
    /// or `x_d''` differs from its value at `t = 0`.
    pub t_start: f64,
    /// Move time (s): from `t_start` to the first sample from which the reference holds
    /// `target` at rest (`x_d = target`, `x_d' = x_d'' = 0`) to the end of the run.
    pub move_time: f64,
    /// Settling time (s): from `t_start` to the first sample from which `|x - target| <= band`
    /// holds to the end of the run (0 if it holds throughout); `null` when the last sample is
    /// outside the band: the loop has not settled by the end of the run.
    pub settling_time: Option<f64>,
    /// Overshoot (mm): the farthest `x` goes past `target` in the direction of the move,
    /// `max((x - target) sign(target - start))`, and 0 if it never passes it.
    pub overshoot: f64,
    /// The overshoot as a percentage of the move's length `|target - start|` (%).
    pub overshoot_pct: f64,
    /// Final error `x - target` at the run's last sample (mm), signed.
    pub final_error: f64,
}

/// The running state of a move's scores.
#[derive(Clone, Copy, Debug)]
struct MoveAccumulator {
    spec: Move,
    /// Time of the latest sample at which the reference was still at its state at `t = 0`,
    /// until it first left it.
    t_start: f64,
    departed: bool,
    /// First sample of the current run of samples with the reference at rest at `target`.
    arrived: Option<f64>,
    /// First sample of the current run of samples with `|x - target| <= band`.
    settled: Option<f64>,
    overshoot: f64,
    final_error: f64,
}

impl MoveAccumulator {
    fn new(spec: Move) -> Self {
        Self {
            spec,
            t_start: 0.0,
            departed: false,
            arrived: None,
            settled: None,
            overshoot: 0.0,
            final_error: 0.0,
        }
    }

    #[inline]
    fn push(&mut self, t: f64, x: f64, reference: [f64; 3]) {
        let s = &self.spec;
        let [x_d, v_d, a_d] = reference;
        if !self.departed {
            if x_d == s.start && (v_d, a_d) == s.start_rates {
                self.t_start = t;
            } else {
                self.departed = true;
            }
        }
        let at_target = x_d == s.target && v_d == 0.0 && a_d == 0.0;
        self.arrived = if at_target {
            self.arrived.or(Some(t))
        } else {
            None
        };
        let off = x - s.target;
        self.settled = if off.abs() <= s.band {
            self.settled.or(Some(t))
        } else {
            None
        };
        let past = if s.target >= s.start { off } else { -off };
        self.overshoot = self.overshoot.max(past);
        self.final_error = off;
    }

    fn finish(&self) -> MoveMetrics {
        let s = &self.spec;
        let since_start = |t: f64| (t - self.t_start).max(0.0);
        MoveMetrics {
            start: s.start,
            target: s.target,
            band: s.band,
            t_start: self.t_start,
            move_time: self.arrived.map_or(0.0, since_start),
            settling_time: self.settled.map(since_start),
            overshoot: self.overshoot,
            overshoot_pct: 100.0 * self.overshoot / (s.target - s.start).abs(),
            final_error: self.final_error,
        }
    }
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
    motion: Option<MoveAccumulator>,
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
            motion: None,
        }
    }

    /// Also scores `spec`, the move the reference makes ([`Move::detect`]), from the samples
    /// given to [`MetricsAccumulator::push_move`].
    #[must_use]
    pub fn with_move(mut self, spec: Move) -> Self {
        self.motion = Some(MoveAccumulator::new(spec));
        self
    }

    /// Scores sample `k` at time `t` (s) for the move, if there is one: the true position `x`
    /// (mm) and the reference `[x_d, x_d', x_d'']` (mm, mm/s, mm/s^2) at `t`.
    #[inline]
    pub fn push_move(&mut self, t: f64, x: f64, reference: [f64; 3]) {
        if let Some(m) = self.motion.as_mut() {
            m.push(t, x, reference);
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
    pub fn push_injected(&mut self, f: crate::faults::Faults) {
        use crate::faults::Faults as F;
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
            motion: self
                .motion
                .as_ref()
                .filter(|_| self.n > 0)
                .map(MoveAccumulator::finish),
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

    /// A reference that steps from 0 to 1 mm after t = 0.1 s and a plant that follows it as a
    /// first-order lag, x = 1 - exp(-(t - 0.1) / tau), tau = 0.05 s, sampled at Ts = 1 ms.
    /// By hand: the reference leaves its start after the sample at 0.1 s and is at its target
    /// from the next one (move time 1 ms); |x - 1| = exp(-(t - 0.1) / tau) <= 0.02 from
    /// t - 0.1 = tau ln 50 = 0.19560 s on, so from the first sample after that, 0.196 s; no
    /// overshoot; at the last sample (t = 0.5 s) the error is -exp(-8).
    #[test]
    fn first_order_move_settles_when_the_exponential_enters_the_band() {
        let (ts, tau) = (1e-3, 0.05);
        let spec = Move::detect([0.0; 3], [1.0, 0.0, 0.0], Some(0.02)).expect("a move");
        let mut acc = MetricsAccumulator::new(ts, 0.0).with_move(spec);
        for k in 0..=500 {
            let t = k as f64 * ts;
            let (x_d, x) = if k <= 100 {
                (0.0, 0.0)
            } else {
                (1.0, 1.0 - (-(t - 0.1) / tau).exp())
            };
            acc.push(t, x - x_d, 0.0, false, false);
            acc.push_move(t, x, [x_d, 0.0, 0.0]);
        }
        let m = acc.finish(None, None).motion.expect("move metrics");
        let settle = tau * 50f64.ln();
        assert!((settle - 0.19560).abs() < 1e-5);
        let first_inside = (settle / ts).ceil() * ts;
        assert!((m.t_start - 0.1).abs() < 1e-12, "{m:?}");
        assert!((m.move_time - 1e-3).abs() < 1e-12, "{m:?}");
        let settling = m.settling_time.expect("settled");
        assert!(
            (settling - first_inside).abs() < 1e-9,
            "{settling} {first_inside}"
        );
        assert_eq!(m.overshoot, 0.0);
        assert_eq!(m.overshoot_pct, 0.0);
        assert!((m.final_error + (-8.0f64).exp()).abs() < 1e-12, "{m:?}");
        assert_eq!((m.start, m.target, m.band), (0.0, 1.0, 0.02));
    }

    /// A second-order step response, zeta = 0.5, wn = 50 rad/s, over a move of 2 mm each way
    /// (1 -> 3 mm and 3 -> 1 mm): its overshoot is exp(-pi zeta / sqrt(1 - zeta^2)) of the
    /// move, 16.30 %, 0.3261 mm, the same in both directions.
    #[test]
    fn second_order_overshoot_is_the_closed_form_in_both_directions() {
        let (zeta, wn, ts) = (0.5_f64, 50.0_f64, 1e-5);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let fraction = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!((fraction - 0.16303).abs() < 1e-5);
        for (start, target) in [(1.0, 3.0), (3.0, 1.0)] {
            let spec = Move::detect([start, 0.0, 0.0], [target, 0.0, 0.0], None).expect("move");
            assert!((spec.band - 0.02).abs() < 1e-15, "1 % of 2 mm");
            let mut acc = MetricsAccumulator::new(ts, 0.0).with_move(spec);
            for k in 0..=50_000 {
                let t = k as f64 * ts;
                let (x_d, x) = if k == 0 {
                    (start, start)
                } else {
                    let y = 1.0
                        - (-zeta * wn * t).exp()
                            * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin());
                    (target, start + (target - start) * y)
                };
                acc.push_move(t, x, [x_d, 0.0, 0.0]);
            }
            acc.push(0.0, 0.0, 0.0, false, false);
            let m = acc.finish(None, None).motion.expect("move metrics");
            assert!((m.overshoot_pct - 100.0 * fraction).abs() < 1e-4, "{m:?}");
            assert!((m.overshoot - 2.0 * fraction).abs() < 2e-6, "{m:?}");
            assert!(m.settling_time.is_some_and(|s| s > 0.0 && s < 0.5), "{m:?}");
        }
    }

    /// Which references are moves: one that ends at rest elsewhere than its start; not one
    /// still moving at the end, nor one back at its start. A loop outside its band at the last
    /// sample has no settling time.
    #[test]
    fn a_move_ends_at_rest_away_from_its_start() {
        assert!(Move::detect([0.0; 3], [1.0, 0.0, 0.0], None).is_some());
        assert!(Move::detect([0.0; 3], [1.0, 1e-12, 0.0], None).is_none());
        assert!(Move::detect([0.0; 3], [1.0, 0.0, -1e-9], None).is_none());
        assert!(Move::detect([0.5, 0.0, 0.0], [0.5, 0.0, 0.0], None).is_none());
        let spec = Move::detect([0.0; 3], [1.0, 0.0, 0.0], Some(1e-3)).expect("move");
        let mut acc = MetricsAccumulator::new(0.1, 0.0).with_move(spec);
        for (k, x) in [0.0, 0.5, 1.0, 1.0005, 1.002].into_iter().enumerate() {
            acc.push(k as f64 * 0.1, 0.0, 0.0, false, false);
            acc.push_move(
                k as f64 * 0.1,
                x,
                [if k == 0 { 0.0 } else { 1.0 }, 0.0, 0.0],
            );
        }
        let m = acc.finish(None, None).motion.expect("move");
        assert_eq!(m.settling_time, None);
        assert!((m.overshoot - 0.002).abs() < 1e-12);
        assert!((m.final_error - 0.002).abs() < 1e-12);
        // Without a move, no move metrics.
        let mut plain = MetricsAccumulator::new(0.1, 0.0);
        plain.push(0.0, 0.0, 0.0, false, false);
        plain.push_move(0.0, 1.0, [0.0; 3]);
        assert_eq!(plain.finish(None, None).motion, None);
    }
}
