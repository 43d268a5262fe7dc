//! What a fit reads: a scenario's friction and network, or a trace's velocities and learned
//! weights.

use super::error::FitError;
use super::lsq::PAPER_VS;
use std::path::Path;
use usm_plant::friction::FrictionConfig;
use usm_scenario::MAX_NODES;
use usm_scenario::parse::{self, Format, Override};
use usm_sim::trace::read::{ReadTraceError, TraceFile, read_trace};

/// A scenario's friction, its network's node count and `v_s` (if it has ISMC-NN settings).
pub(super) type FromScenario = (
    FrictionConfig,
    Option<(usize, f64)>,
    Option<ReferenceSpeeds>,
);

/// The velocities `x_d'` (mm/s) of a scenario's reference at the times `t` (s) of its run's
/// samples (at most [`MAX_REFERENCE_POINTS`] + 1 of them, evenly spaced over `duration`).
pub(super) struct ReferenceSpeeds {
    pub(super) t: Vec<f64>,
    pub(super) v: Vec<f64>,
}

/// The most intervals over which a scenario's reference speeds are taken.
const MAX_REFERENCE_POINTS: f64 = 100_000.0;

/// The reference speeds of `scenario` (a relative CSV path read from `base_dir`), or `None`
/// when its duration, sample time or reference do not give them (the fit then falls back to
/// the paper's sine).
fn reference_speeds(scenario: &usm_scenario::Scenario, base_dir: &Path) -> Option<ReferenceSpeeds> {
    use usm_plant::reference::Reference as _;
    let duration = scenario.duration;
    let ts = scenario.sample_time()?;
    if !(duration.is_finite() && duration > 0.0 && ts.is_finite() && ts > 0.0) {
        return None;
    }
    let reference = scenario.reference.build_with_base(base_dir).ok()?;
    let points = (duration / ts).clamp(1.0, MAX_REFERENCE_POINTS) as usize;
    let t: Vec<f64> = (0..=points)
        .map(|i| duration * i as f64 / points as f64)
        .collect();
    let v: Vec<f64> = t.iter().map(|&t| reference.sample(t).v).collect();
    v.iter()
        .all(|v| v.is_finite())
        .then_some(ReferenceSpeeds { t, v })
}

/// Reads `path` (with `set`) as a scenario: its friction and network.
pub(super) fn read_scenario(path: &Path, set: &[Override]) -> Result<FromScenario, FitError> {
    let bytes = parse::read_scenario_file(path).map_err(|e| FitError {
        code: if matches!(e, parse::ReadError::TooLarge) {
            2
        } else {
            1
        },
        message: format!("cannot read the scenario {}: {e}", path.display()),
    })?;
    let scenario = parse::parse(&bytes, Format::from_path(path), set)
        .map_err(|e| FitError::usage(e.in_file(path.display().to_string()).to_string()))?
        .scenario;
    let net = scenario
        .controller
        .ismc_nn
        .as_ref()
        .map(|c| (c.count(), c.v_s()));
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let speeds = reference_speeds(&scenario, base_dir);
    Ok((scenario.plant.friction, net, speeds))
}

/// What a trace gives a fit: its friction, its velocities, the learned network.
pub(super) struct FromTrace {
    pub(super) friction: FrictionConfig,
    pub(super) t: Vec<f64>,
    pub(super) v: Vec<f64>,
    pub(super) controller: String,
    pub(super) learned: Vec<f64>,
    pub(super) vs: f64,
    /// W at each of the samples `t`, `v` (`None` where the trace has none).
    pub(super) w: Vec<Option<Vec<f64>>>,
    /// The time of the sample scored (s).
    pub(super) t_scored: f64,
    /// The samples left out for want of a finite time or velocity (a `null` in the trace).
    pub(super) skipped: usize,
}

/// The samples of `steps` at or before `at` (s), if given, refused when `at` lies outside
/// the trace's times.
fn samples_up_to<'a>(
    steps: &'a [usm_sim::trace::read::TraceStep],
    at: Option<f64>,
    shown: &std::path::Display<'_>,
) -> Result<&'a [usm_sim::trace::read::TraceStep], FitError> {
    let Some(at) = at else {
        return Ok(steps);
    };
    let (first, last) = match (steps.first(), steps.last()) {
        (Some(a), Some(b)) => (a.t, b.t),
        _ => {
            return Err(FitError::usage(format!(
                "--from {shown}: the trace holds no samples, so --at {at} has nothing to score"
            )));
        }
    };
    if !(first..=last).contains(&at) {
        return Err(FitError::usage(format!(
            "--at {at}: the trace {shown} runs from t = {first} s to t = {last} s: expected a \
             time in that span"
        )));
    }
    let n = steps.partition_point(|s| s.t <= at);
    if n < 2
        && let Some(second) = steps.get(1)
    {
        return Err(FitError::usage(format!(
            "--at {at}: up to t = {at} s the trace {shown} holds only its first sample (t = \
             {first} s), and a fit needs the velocities of two or more: expected --at {} or \
             later (its second sample)",
            second.t
        )));
    }
    Ok(&steps[..n])
}

pub(super) fn read_from(path: &Path, at: Option<f64>) -> Result<FromTrace, FitError> {
    let trace: TraceFile = read_trace(path).map_err(|e| FitError {
        code: match e {
            ReadTraceError::Io { .. } => 1,
            _ => 2,
        },
        message: format!("--from: {e}"),
    })?;
    let shown = path.display();
    let controller = trace.controller().unwrap_or("unknown").to_owned();
    let friction = trace
        .scenario
        .get("plant")
        .and_then(|p| p.get("friction"))
        .cloned()
        .unwrap_or(serde_json::json!({ "model": "none" }));
    let friction: FrictionConfig = serde_json::from_value(friction).map_err(|e| {
        FitError::usage(format!(
            "--from {shown}: the trace's `plant.friction` cannot be read: {e}"
        ))
    })?;
    let steps = samples_up_to(&trace.steps, at, &shown)?;
    if let (Some(at), Some(s)) = (at, steps.last())
        && !s
            .w
            .as_ref()
            .is_some_and(|w| w.iter().all(|x| x.is_finite()))
    {
        return Err(FitError::usage(format!(
            "--at {at}: the trace's sample at t = {} s has no finite network weights W (its \
             controller is {controller}): expected the trace of an ismc-nn run",
            s.t
        )));
    }
    let (learned, t_scored) = steps
        .iter()
        .rev()
        .find_map(|s| {
            s.w.clone()
                .filter(|w| w.iter().all(|x| x.is_finite()))
                .map(|w| (w, s.t))
        })
        .ok_or_else(|| {
            FitError::usage(format!(
                "--from {shown}: the trace holds no network weights W (its controller is \
                 {controller}): expected the trace of an ismc-nn run, whose learned W the fit \
                 is compared with"
            ))
        })?;
    if !(1..=MAX_NODES).contains(&learned.len()) {
        return Err(FitError::usage(format!(
            "--from {shown}: the trace's W has {} values, expected 1 to {MAX_NODES}",
            learned.len()
        )));
    }
    let vs = match trace
        .scenario
        .pointer("/controller/ismc-nn/v_s")
        .and_then(serde_json::Value::as_f64)
    {
        Some(vs) if vs.is_finite() && vs > 0.0 => vs,
        None => PAPER_VS,
        Some(vs) => {
            return Err(FitError::usage(format!(
                "--from {shown}: the trace's `controller.ismc-nn.v_s` = {vs} is not a velocity \
                 scale (expected a finite number > 0, mm/s)"
            )));
        }
    };
    let (t, v): (Vec<f64>, Vec<f64>) = steps
        .iter()
        .filter(|s| s.t.is_finite() && s.v.is_finite())
        .map(|s| (s.t, s.v))
        .unzip();
    let w = steps
        .iter()
        .filter(|s| s.t.is_finite() && s.v.is_finite())
        .map(|s| s.w.clone())
        .collect();
    let skipped = steps.len() - t.len();
    if t.len() < 2 && at.is_none() {
        let every = trace
            .scenario
            .pointer("/trace/every")
            .and_then(serde_json::Value::as_u64)
            .map_or(String::new(), |every| {
                format!(" (trace.every = {every}: one sample in {every} kept)")
            });
        return Err(FitError::usage(format!(
            "--from {shown}: the trace holds {} sample(s){every}, {} with a finite time and \
             velocity, and a fit needs the velocities of two or more: expected a trace of more \
             samples (run again with a smaller `trace.every`, or a longer `duration`)",
            steps.len(),
            t.len()
        )));
    }
    Ok(FromTrace {
        skipped,
        friction,
        t,
        v,
        controller,
        learned,
        vs,
        w,
        t_scored,
    })
}
