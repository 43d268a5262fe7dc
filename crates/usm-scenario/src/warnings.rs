//! Warnings on a scenario: settings that are legal, and run, but are almost surely a mistake.
//!
//! Each names the key it is about and says why; the binary prints them on stderr, prefixed
//! `warning:`, before it runs (never on stdout, so that `--json` stays clean). They are:
//!
//! - a point-to-point move that ends after the run's `duration` (it never reaches its target);
//! - a staircase whose first cycle of round trips ends after the run's `duration` (the run
//!   never completes the round trips at its later speeds);
//! - `metrics.t_settle >= duration` (`e_ss` is scored over one sample or none);
//! - a controller's `u_min` / `u_max` wider than the actuator's (its anti-windup never acts
//!   while the amplifier limits the drive);
//! - friction levels below 1 mV of drive, `level / |b0| < 1e-3` V, where the level is the larger
//!   of the static level `alpha0 + alpha1` and the sliding level `alpha0 + alpha2` of eq. (2):
//!   a real USM stage needs tens to hundreds of mV to move. The paper's own model (section IV,
//!   `model = "stribeck"`, `sign = "paper"` and the paper's five parameters, 0.2 to 0.4 mV) is
//!   what the paper simulates and is not warned about;
//! - an encoder `resolution` coarser than 1/100 of the reference's amplitude (half the range
//!   of `x_d` over the run): the motion is read in fewer than 100 counts per amplitude;
//! - a reference the drive cannot follow: the drive that eq. (1) needs to follow it exactly,
//!   `u_d = (x_d'' + a1 x_d' + a0 x_d - F(x_d')) / b0` with the plant's own friction while it
//!   slides (disturbance left out), beyond the actuator's `u_min`/`u_max` at some sample;
//! - a composite law that stays (nearly) off for the whole run: its filter's time constant
//!   `1 / (2 pi filter_hz)` longer than `duration` (the filtered residual and regressor barely
//!   rise), or a `gate_threshold` that `lambda_min(Q)` cannot reach by the run's end
//!   ([`ismc_nn::composite::lambda_min_reach`]).

use ismc_nn::Number;
use std::fmt;
use std::path::Path;

use usm_plant::reference::Reference as _;
use usm_plant::{FrictionConfig, FrictionSign, ReferenceConfig, StribeckParams};

use crate::scenario::{ControllerKind, Scenario};

/// The drive (V) below which friction levels are warned about: 1 mV.
pub const MIN_FRICTION_DRIVE: f64 = 1e-3;

/// The fewest encoder counts per amplitude of the reference that are not warned about.
pub const MIN_COUNTS_PER_AMPLITUDE: f64 = 100.0;

/// Points at which the reference is sampled over the run to find its range.
const REFERENCE_POINTS: u32 = 10_000;

/// A setting that is legal but almost surely a mistake.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// The key path it is about, e.g. `metrics.t_settle`.
    pub key: String,
    /// What is suspicious, why, and what would be right.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.key, self.message)
    }
}

impl Warning {
    fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
        }
    }
}

/// The warnings for `scenario` run with the controllers `kinds`; `base_dir` is where a CSV
/// reference's relative path starts. A setting that is invalid is left to the scenario's check,
/// which refuses it: no warning is made from it.
pub fn warnings(scenario: &Scenario, kinds: &[ControllerKind], base_dir: &Path) -> Vec<Warning> {
    let mut out = Vec::new();
    let duration = scenario.duration;
    let finite_duration = duration.is_finite() && duration > 0.0;
    if finite_duration
        && let ReferenceConfig::PointToPoint(p) = &scenario.reference
        && let Ok(plan) = p.build()
        && plan.t_end() > duration
    {
        out.push(Warning::new(
            "reference",
            format!(
                "the move to target = {} mm ends at t = {} s, after the run's duration = {} s: \
                 the run never sees it reach its target (make duration longer than {} s, or \
                 the move faster with v_max, a_max, j_max, or start it earlier with t_start)",
                Number(p.target),
                round(plan.t_end()),
                Number(duration),
                round(plan.t_end()),
            ),
        ));
    }
    if finite_duration
        && let ReferenceConfig::Staircase(p) = &scenario.reference
        && let Ok(plan) = p.build()
    {
        out.extend(staircase_warning(&p.speeds, &plan, duration));
    }
    let t_settle = scenario.metrics.t_settle;
    if finite_duration && t_settle >= duration {
        out.push(Warning::new(
            "metrics.t_settle",
            format!(
                "t_settle = {} s is not before the end of the run (duration = {} s): e_ss, the \
                 error band from t_settle on, is scored over {} (set t_settle below duration, \
                 after the start-up transient)",
                Number(t_settle),
                Number(duration),
                if t_settle == duration {
                    "the last sample alone"
                } else {
                    "no sample and is omitted"
                }
            ),
        ));
    }
    let ismc = kinds
        .iter()
        .any(|k| matches!(k, ControllerKind::IsmcNn | ControllerKind::Ismc));
    let pid = kinds.contains(&ControllerKind::Pid);
    let sections = [
        (
            "controller.ismc-nn",
            scenario
                .controller
                .ismc_nn
                .as_ref()
                .filter(|_| ismc)
                .map(|c| c.limits()),
        ),
        (
            "controller.pid",
            scenario
                .controller
                .pid
                .filter(|_| pid)
                .map(|c| (c.u_min, c.u_max)),
        ),
    ];
    for (section, limits) in sections {
        if let Some(limits) = limits {
            out.extend(limit_warnings(section, limits, scenario));
        }
    }
    out.extend(friction_warning(scenario));
    out.extend(resolution_warning(scenario, base_dir));
    out.extend(drive_warning(scenario, base_dir));
    if ismc && finite_duration {
        out.extend(composite_warnings(scenario));
    }
    out
}

/// A composite law that cannot act within the run: a filter slower than the run, or a gate
/// that cannot open fully before it ends.
fn composite_warnings(scenario: &Scenario) -> Vec<Warning> {
    let mut out = Vec::new();
    let Some(section) = scenario.controller.ismc_nn.as_ref() else {
        return out;
    };
    let Some(composite) = section.composite() else {
        return out;
    };
    let (ts, duration) = (section.ts(), scenario.duration);
    let key = "controller.ismc-nn.composite";
    let tau = 1.0 / (2.0 * std::f64::consts::PI * composite.filter_hz);
    if composite.filter_hz > 0.0 && tau > duration {
        out.push(Warning::new(
            format!("{key}.filter_hz"),
            format!(
                "filter_hz = {} Hz: the filter's time constant 1/(2 pi filter_hz) = {} s is \
                 longer than the run (duration = {} s), so the filtered residual and regressor \
                 barely rise and the composite law stays nearly off (the recommended cutoff is \
                 {} Hz)",
                Number(composite.filter_hz),
                round(tau),
                Number(duration),
                Number(ismc_nn::composite::CompositeConfig::<f64>::recommended().filter_hz),
            ),
        ));
    }
    if !(ts.is_finite() && ts > 0.0 && composite.forgetting >= 0.0) {
        return out;
    }
    let decay = (-composite.forgetting * ts).exp();
    let samples = (duration / ts).floor().min(u64::MAX as f64) as u64;
    let most = ismc_nn::composite::lambda_min_reach(ts, decay, section.count(), Some(samples));
    // a threshold never reached at all is the controller's error, not a warning
    let ever = ismc_nn::composite::lambda_min_reach(ts, decay, section.count(), None);
    if composite.gate_threshold > most && composite.gate_threshold <= ever {
        out.push(Warning::new(
            format!("{key}.gate_threshold"),
            format!(
                "gate_threshold = {} s: by the run's end (duration = {} s) lambda_min(Q) is at \
                 most {} s (each node of eq. (3) is at most 1), so the excitation gate never \
                 opens fully and the composite law's data term stays (nearly) off (lower \
                 gate_threshold, or run longer)",
                Number(composite.gate_threshold),
                Number(duration),
                round(most),
            ),
        ));
    }
    out
}

/// A staircase whose first cycle of round trips ends after the run: the run never completes
/// the round trips at its later speeds (a speed in the wrong unit, or too many speeds).
fn staircase_warning(
    speeds: &[f64],
    plan: &usm_plant::reference::Staircase,
    duration: f64,
) -> Option<Warning> {
    let ends: Vec<f64> = plan.round_trip_ends().collect();
    let first_cut = ends.iter().position(|&end| end > duration)?;
    let last = ends.last().copied().unwrap_or(duration);
    let cut = if first_cut + 1 == speeds.len() {
        format!("speeds[{first_cut}] = {} mm/s", round(speeds[first_cut]))
    } else {
        format!(
            "speeds[{first_cut}] to speeds[{}] ({} mm/s to {} mm/s)",
            speeds.len() - 1,
            round(speeds[first_cut]),
            round(speeds[speeds.len() - 1])
        )
    };
    Some(Warning::new(
        "reference.speeds",
        format!(
            "the staircase's round trips end at t = {} s, after the run's duration = {} s: the \
             run never completes the round trip at {cut} (the round trip at speed v \
             takes 2 (2 T_a + cruise + hold), T_a >= v / a_max the time to reach v; make \
             duration at least {} s, or use fewer or lower speeds, a shorter cruise or hold)",
            round(last),
            Number(duration),
            round(last),
        ),
    ))
}

/// A number for a message: six significant digits, in exponent form outside 1e-4 to 1e7.
fn round(x: f64) -> Number {
    Number(format!("{x:.6e}").parse().unwrap_or(x))
}

/// A controller's limits against the actuator's (when the controller sets neither, it takes the
/// actuator's: nothing to warn about).
fn limit_warnings(
    section: &str,
    (u_min, u_max): (Option<f64>, Option<f64>),
    scenario: &Scenario,
) -> Vec<Warning> {
    let actuator = &scenario.actuator;
    if u_min.is_none() && u_max.is_none() {
        return Vec::new();
    }
    let mut out = Vec::new();
    let sides = [
        ("u_min", u_min, actuator.u_min, "below", -1.0),
        ("u_max", u_max, actuator.u_max, "above", 1.0),
    ];
    for (key, mine, theirs, beyond, direction) in sides {
        let Some(theirs) = theirs.filter(|x| x.is_finite()) else {
            continue;
        };
        let what = match mine {
            None => format!("no {key} (unlimited)"),
            Some(m) if m.is_finite() && (m - theirs) * direction > 0.0 => {
                format!("{key} = {m} V, {beyond} the actuator's")
            }
            Some(_) => continue,
        };
        out.push(Warning::new(
            format!("{section}.{key}"),
            format!(
                "{what} while the actuator limits at actuator.{key} = {theirs} V: the \
                 controller's anti-windup does not act while the amplifier limits the drive, \
                 so its integral winds up (set {key} = {theirs}, or leave out both u_min and \
                 u_max: they then default to the actuator's)"
            ),
        ));
    }
    out
}

/// The paper's model of section IV: eq. (2) with the paper's literal sign and parameters.
fn is_papers_friction(p: &StribeckParams) -> bool {
    let paper = StribeckParams::default();
    p.sign == FrictionSign::Paper
        && (p.alpha0, p.alpha1, p.alpha2, p.beta1, p.beta2)
            == (
                paper.alpha0,
                paper.alpha1,
                paper.alpha2,
                paper.beta1,
                paper.beta2,
            )
}

/// Friction levels below [`MIN_FRICTION_DRIVE`] of drive.
fn friction_warning(scenario: &Scenario) -> Option<Warning> {
    let (model, alpha0, alpha1, alpha2) = match &scenario.plant.friction {
        FrictionConfig::None => return None,
        FrictionConfig::Stribeck(p) if is_papers_friction(p) => return None,
        FrictionConfig::Stribeck(p) => ("stribeck", p.alpha0, p.alpha1, p.alpha2),
        FrictionConfig::Karnopp(p) => ("karnopp", p.alpha0, p.alpha1, p.alpha2),
        FrictionConfig::Lugre(p) => ("lugre", p.alpha0, p.alpha1, p.alpha2),
    };
    let b0 = scenario.plant.b0.abs();
    let level = (alpha0 + alpha1).max(alpha0 + alpha2);
    if !(b0.is_finite() && b0 > 0.0 && level.is_finite() && level >= 0.0) {
        return None;
    }
    let drive = level / b0;
    if drive >= MIN_FRICTION_DRIVE {
        return None;
    }
    let needed = MIN_FRICTION_DRIVE * b0;
    Some(Warning::new(
        "plant.friction",
        format!(
            "model = \"{model}\" with levels of at most {level} mm/s^2 (the larger of \
             alpha0 + alpha1 and alpha0 + alpha2) is {} mV of drive at b0 = {} mm/(V s^2), \
             below 1 mV: a real USM stage needs tens to hundreds of mV to move (1 mV is \
             {} mm/s^2 here; configs/realistic.toml uses 500 mm/s^2, about 100 mV), and the \
             paper's levels are 0.2 to 0.4 mV",
            round(drive * 1e3),
            scenario.plant.b0,
            round(needed),
        ),
    ))
}

/// An encoder coarser than 1/[`MIN_COUNTS_PER_AMPLITUDE`] of the reference's amplitude.
fn resolution_warning(scenario: &Scenario, base_dir: &Path) -> Option<Warning> {
    let resolution = scenario.sensor.resolution;
    let duration = scenario.duration;
    if !(resolution.is_finite() && resolution > 0.0 && duration.is_finite() && duration > 0.0) {
        return None;
    }
    let reference = scenario.reference.build_with_base(base_dir).ok()?;
    let (lo, hi) = (0..=REFERENCE_POINTS)
        .map(|i| {
            use usm_plant::Reference;
            reference
                .sample(duration * f64::from(i) / f64::from(REFERENCE_POINTS))
                .x
        })
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    let amplitude = (hi - lo) / 2.0;
    if !(amplitude.is_finite() && amplitude > 0.0)
        || resolution <= amplitude / MIN_COUNTS_PER_AMPLITUDE
    {
        return None;
    }
    Some(Warning::new(
        "sensor.resolution",
        format!(
            "resolution = {resolution} mm is coarser than 1/100 of the reference's amplitude \
             ({} mm, half the range of x_d over the run): the motion is read in {} counts per \
             amplitude, and the error is mostly quantisation (expected at most {} mm; a \
             resolution is in mm: 1e-4 is 0.1 um)",
            round(amplitude),
            round(amplitude / resolution),
            round(amplitude / MIN_COUNTS_PER_AMPLITUDE),
        ),
    ))
}

/// The drive eq. (1) needs to follow the reference exactly, at every sample of the run (at
/// most [`REFERENCE_POINTS`] times 10): `u_d = (x_d'' + a1 x_d' + a0 x_d - F(x_d')) / b0`, with
/// the plant's friction while it slides ([`usm_plant::FrictionModel::steady`]) and without the
/// disturbance. A warning when it leaves the actuator's range: the plant cannot follow the
/// reference there, whatever the controller (a necessary condition, not a sufficient one: a
/// controller needs some margin of drive to correct errors).
fn drive_warning(scenario: &Scenario, base_dir: &Path) -> Option<Warning> {
    let (lo, hi) = (scenario.actuator.u_min, scenario.actuator.u_max);
    if lo.is_none() && hi.is_none() {
        return None;
    }
    let (lo, hi) = (lo.unwrap_or(f64::NEG_INFINITY), hi.unwrap_or(f64::INFINITY));
    let plant = &scenario.plant;
    let (a1, a0, b0) = (plant.a1, plant.a0, plant.b0);
    let duration = scenario.duration;
    let ts = scenario.sample_time()?;
    if !(duration.is_finite() && duration > 0.0 && ts.is_finite() && ts > 0.0 && b0 != 0.0) {
        return None;
    }
    let reference = scenario.reference.build_with_base(base_dir).ok()?;
    let friction_model = plant.friction.build().ok()?;
    let points = (duration / ts).clamp(1.0, f64::from(REFERENCE_POINTS) * 10.0) as u64;
    // the sample whose drive is the furthest beyond its limit, as a fraction of the limit
    let mut worst: Option<(f64, f64, [f64; 5])> = None;
    let mut peak_speed: f64 = 0.0;
    for i in 0..=points {
        let t = duration * i as f64 / points as f64;
        let r = reference.sample(t);
        peak_speed = peak_speed.max(r.v.abs());
        let friction = friction_model.steady(r.v);
        let u = (r.a + a1 * r.v + a0 * r.x - friction) / b0;
        let beyond = if u > hi {
            u / hi
        } else if u < lo {
            u / lo
        } else {
            continue;
        };
        if !beyond.is_finite() || worst.is_some_and(|(b, _, _)| b >= beyond) {
            continue;
        }
        worst = Some((beyond, t, [u, r.a, a1 * r.v, a0 * r.x, friction]));
    }
    let (_, t, [u, a, viscous, spring, friction]) = worst?;
    let (limit, name) = if u > hi { (hi, "u_max") } else { (lo, "u_min") };
    let top = (b0 * limit / a1).abs();
    Some(Warning::new(
        "reference",
        format!(
            "the plant cannot follow the reference: at t = {} s eq. (1) needs u = (x_d'' + \
             a1 x_d' + a0 x_d - F) / b0 = {} V (x_d'' = {}, a1 x_d' = {}, a0 x_d = {}, the \
             friction F = {} mm/s^2, b0 = {} mm/(V s^2)), beyond the actuator's {name} = {} V; \
             at that limit the plant's speed tops out near \
             b0 {name} / a1 = {} mm/s, and the reference runs at up to {} mm/s. Make the \
             reference slower or shorter (amplitude, frequency, v_max, a_max), or give the \
             drive a wider range",
            round(t),
            round(u),
            round(a),
            round(viscous),
            round(spring),
            round(friction),
            Number(b0),
            Number(limit),
            round(top),
            round(peak_speed),
        ),
    ))
}
