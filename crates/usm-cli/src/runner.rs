//! The runner: builds a scenario's parts, checks them all before simulating, then runs the
//! discrete loop of docs/design.md §2 and streams the trace.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use ismc_nn::{Controller, Measurement, Reference as Ref, Telemetry};
use usm_plant::{
    Actuator, ActuatorFaultInjector, ConfigError, Friction, RandomStreams, Reference, Sensor,
    SensorFaultInjector, SimError, Simulator, Specialised, Trajectory,
};

use crate::metrics::{Metrics, MetricsAccumulator, Move};
use crate::parse::{ScenarioError, Source, WithScenario};
use crate::scenario::{ControllerKind, Scenario};
use crate::trace::{
    CompletedTrace, Compression, Faults, McapOptions, Reported, StepRecord, TraceError,
    TraceWriter, Weights, Written, commit_together,
};

/// Where a run writes its traces.
#[derive(Clone, Debug, Default)]
pub struct TraceTargets {
    /// The MCAP file, if any.
    pub mcap: Option<PathBuf>,
    /// The CSV file, if any.
    pub csv: Option<PathBuf>,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The controller that ran.
    pub kind: ControllerKind,
    /// Its scores.
    pub metrics: Metrics,
    /// Trace records written (after decimation).
    pub records: u64,
    /// The MCAP file written, if any.
    pub mcap: Option<PathBuf>,
    /// The CSV file written, if any.
    pub csv: Option<PathBuf>,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario cannot be run (found before any simulation).
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// A trace file could not be written.
    #[error("{0}")]
    Trace(#[from] TraceError),
    /// The simulation diverged or was fed a non-finite input.
    #[error("the simulation failed: {0}{advice}", advice = sim_advice(.0))]
    Sim(#[from] SimError),
    /// The closed loop diverged: the plant's position or velocity became non-finite or left the
    /// bounds of [`DivergenceBounds`]. The run stops at that sample and writes no trace.
    #[error(
        "the closed loop diverged at t = {t} s: {quantity} = {value:.3e} {unit}, beyond the \
         bound {bound:.3e} {unit} (a million times the reference's peak plus the initial \
         state); {controller}{} with its sample time `controller.{section}.ts = {ts}` s is not \
         stable on this plant: try a smaller `controller.{section}.ts` or smaller gains \
         ({gains}){}",
        shared_settings(.controller),
        if *.trace { "; no trace was written" } else { "" }
    )]
    Diverged {
        /// Simulated time (s) of the sample at which the state was found out of bounds.
        t: f64,
        /// What diverged: "position x" or "velocity x'".
        quantity: &'static str,
        /// Its value (mm or mm/s): beyond the bound, infinite or NaN.
        value: f64,
        /// Its unit: "mm" or "mm/s".
        unit: &'static str,
        /// The bound it passed (mm or mm/s).
        bound: f64,
        /// The controller that ran.
        controller: ControllerKind,
        /// The scenario section of its settings ("ismc-nn" or "pid").
        section: &'static str,
        /// Its sample time (s).
        ts: f64,
        /// The gains to lower, as the scenario names them.
        gains: &'static str,
        /// Whether a trace was asked for (and so not written).
        trace: bool,
    },
    /// A metric's sum overflowed: the errors or voltages, finite, were too large for their
    /// squares or sums to be held in an `f64` (beyond about 1e154). No trace was written.
    #[error(
        "the metric `{metric}` overflowed to infinity: |{signal}| reached {largest:.3e} {unit}, \
         too large to be squared and summed; magnitudes like these are far beyond a real stage: \
         check the reference's amplitude and the units (mm, mm/s, V){}",
        if *.trace { "; no trace was written" } else { "" }
    )]
    Overflow {
        /// The metric that is not finite, as `--json` names it.
        metric: &'static str,
        /// The signal it sums: "e" or "u".
        signal: &'static str,
        /// The largest magnitude of that signal (mm or V).
        largest: f64,
        /// Its unit: "mm" or "V".
        unit: &'static str,
        /// Whether a trace was asked for (and so not written).
        trace: bool,
    },
    /// The run was stopped before its end; no trace was written.
    #[error(
        "interrupted at t = {t} s{}",
        if *.trace { ": no trace was written" } else { "" }
    )]
    Interrupted {
        /// Simulated time (s) of the sample at which the run stopped, to the ns as the trace
        /// logs it.
        t: f64,
        /// Whether a trace was asked for (and so not written).
        trace: bool,
    },
}

/// What to try after a simulation error: a state that became non-finite within one sample
/// comes from an integration too coarse for a stiff friction model, or from a closed loop so
/// unstable that it overflows before the next divergence check.
fn sim_advice(err: &SimError) -> &'static str {
    match err {
        SimError::NonFiniteState { .. } => {
            "; a stiff friction model may need more `sim.substeps`, a larger `sim.max_speed` \
             for the stiffness check, or `sim.integrator = \"dopri\"`; or the closed loop is \
             unstable: see the controller's gains and its sample time `ts`"
        }
        SimError::NonFiniteInput { .. } => "",
    }
}

/// ISMC has no section of its own: said in its divergence message, which points to
/// `controller.ismc-nn`.
fn shared_settings(kind: &ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Ismc => {
            " (ISMC uses the settings of [controller.ismc-nn], without the network)"
        }
        ControllerKind::IsmcNn | ControllerKind::Pid => "",
    }
}

/// Turns a plant-side configuration error into a scenario error at its key path.
fn plant_error(source: &Source, err: ConfigError) -> ScenarioError {
    match &err {
        ConfigError::Invalid {
            param,
            found,
            expected,
        } => {
            // Numbers as a person reads them (1e300, not three hundred digits).
            let found = match (found.parse::<i128>(), found.parse::<f64>()) {
                (Err(_), Ok(x)) => ismc_nn::Number(x).to_string(),
                _ => found.clone(),
            };
            source.error_at(param, format!("found {found}, expected {expected}"))
        }
        ConfigError::TooStiff {
            param,
            substeps,
            h,
            stiffness,
            max_speed,
            h_max,
            needed,
        } => source.error_at(
            param,
            format!(
                "found {substeps}, an RK4 substep of {h:e} s, but the plant and friction \
                 stiffness bound {stiffness:e} 1/s (at speeds up to {max_speed} mm/s) needs \
                 a substep <= {h_max:e} s: expected {needed} or more, or integrator = \"dopri\""
            ),
        ),
        ConfigError::Csv { .. } | ConfigError::Io { .. } => {
            source.error_at("reference.path", err.to_string())
        }
    }
}

/// Turns a controller settings error into a scenario error under `section`.
fn controller_error(source: &Source, section: &str, err: ismc_nn::ConfigError) -> ScenarioError {
    // Where the parameter sits in the section: the nominal model and the velocity source are
    // sub-tables.
    let key = match (section, err.parameter) {
        ("controller.ismc-nn", "a1" | "a0" | "b0") => format!("model.{}", err.parameter),
        ("controller.ismc-nn.composite", "delta") => "form.newton.delta".to_owned(),
        ("controller.pid", "a1" | "a0" | "b0") => format!("feedforward.{}", err.parameter),
        (_, "cutoff_hz") => "velocity.estimated.cutoff_hz".to_owned(),
        (_, p) => p.to_owned(),
    };
    let mut path = format!("{section}.{key}");
    if let Some(i) = err.index {
        path.push_str(&format!("[{i}]"));
    }
    let message = if matches!(
        err.problem,
        ismc_nn::Problem::Missing | ismc_nn::Problem::Requires { .. }
    ) {
        err.problem.to_string()
    } else {
        format!("found {}, {}", ismc_nn::Number(err.found), err.problem)
    };
    source.error_at(&path, message)
}

/// A controller set to use the measured velocity needs a sensor that measures it: otherwise
/// every sample would be a fault and the run would drive nothing.
fn check_velocity<const N: usize>(
    source: &Source,
    scenario: &Scenario<N>,
    section: &str,
    velocity: &ismc_nn::VelocitySource<f64>,
) -> Result<(), ScenarioError> {
    if matches!(velocity, ismc_nn::VelocitySource::Measured) && !scenario.sensor.measure_velocity {
        return Err(source.error_at(
            &format!("{section}.velocity"),
            "found \"measured\", but the sensor does not measure velocity \
             (sensor.measure_velocity = false): expected an estimate from position, \
             velocity = { estimated = { cutoff_hz = ... } }, or a sensor that measures it",
        ));
    }
    Ok(())
}

/// The bounds beyond which a run counts as diverged (docs/design.md §5): the plant's state must
/// stay finite with
///
/// ```text
/// |x| <= 1e6 (1 mm   + max |x_d| + |x0|)
/// |x'| <= 1e6 (1 mm/s + max |x_d'| + |v0|)
/// ```
///
/// the peaks taken over the run at 100 001 evenly spaced times. A loop that tracks
/// its reference stays orders of magnitude inside; one that does not grows without bound (an
/// unstable sample time or gain) and would otherwise overflow the metrics to `inf`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DivergenceBounds {
    /// Bound on `|x|` (mm).
    pub x: f64,
    /// Bound on `|x'|` (mm/s).
    pub v: f64,
}

/// How many times the reference's peak a state may reach before the run counts as diverged.
pub const DIVERGENCE_FACTOR: f64 = 1e6;

impl DivergenceBounds {
    /// The bounds for `reference` over `duration` (s), from the initial state `x0` (mm),
    /// `v0` (mm/s).
    pub fn new(reference: &Trajectory, duration: f64, x0: f64, v0: f64) -> Self {
        // Independent of the sample time, so that every controller of a scenario has the same
        // bounds.
        let points = 100_000_u64;
        let (mut x_peak, mut v_peak) = (0.0_f64, 0.0_f64);
        for i in 0..=points {
            let r = reference.sample(duration * i as f64 / points as f64);
            // f64::max ignores a NaN sample of the reference
            x_peak = x_peak.max(r.x.abs());
            v_peak = v_peak.max(r.v.abs());
        }
        Self {
            x: DIVERGENCE_FACTOR * (1.0 + x_peak + x0.abs()),
            v: DIVERGENCE_FACTOR * (1.0 + v_peak + v0.abs()),
        }
    }

    /// Which part of the state `(x, v)` is out of bounds, if any: its name, value and unit,
    /// and the bound.
    fn check(&self, x: f64, v: f64) -> Option<(&'static str, f64, &'static str, f64)> {
        // A NaN is out of bounds: it is not <= anything.
        let inside = |value: f64, bound: f64| value.abs() <= bound;
        if !inside(x, self.x) {
            Some(("position x", x, "mm", self.x))
        } else if !inside(v, self.v) {
            Some(("velocity x'", v, "mm/s", self.v))
        } else {
            None
        }
    }
}

/// The most records a trace may hold: 1e8. A run whose trace would hold more is refused before
/// it simulates ([`check_run`]), so that a long `duration` at a short sample time cannot fill
/// the disk: a run of 1e9 samples (the most a run may have) with `trace.every = 1` would write
/// about 160 GB of MCAP and 350 GB of CSV.
///
/// A record of configs/paper.toml (ISMC-NN with 3 nodes, 19 numbers) takes 163 bytes of MCAP
/// with zstd (the default), 288 with LZ4, 522 uncompressed, and 353 bytes of CSV; one of
/// configs/realistic.toml (20 numbers) 169, 295, 531 and 354; one of configs/paper-pid.toml
/// (12 numbers) 107, 180, 348 and 214 (each measured on 50 001 records). So 1e8 records of the
/// paper scenario are about 16 GB of MCAP (52 GB uncompressed) and 35 GB of CSV: 2.8 h of
/// samples at Ts = 1e-4 s with `trace.every = 1`, 28 h with `trace.every = 10`. The limit
/// applies only when a trace is written: not to `run --no-trace` without `--csv`, nor to
/// `compare`.
pub const MAX_TRACE_RECORDS: u64 = 100_000_000;

/// The records a trace of `samples` controller samples holds when it keeps every `every`-th
/// (`trace.every`): the samples k = 0, every, 2 every, ... below `samples`, that is
/// ceil(samples / every). An `every` of 0 (refused by the scenario's checks) counts as 1.
pub fn trace_records(samples: u64, every: u64) -> u64 {
    samples.div_ceil(every.max(1))
}

/// The smallest `trace.every` that keeps a trace of `samples` samples within `max` records
/// (`max` >= 1): ceil(samples / every) <= max exactly when every > (samples - 1) / max.
fn every_within(samples: u64, max: u64) -> u64 {
    samples.saturating_sub(1) / max.max(1) + 1
}

/// The numbers one trace record of `kind` holds: t, the reference's x, v, a, the plant's x and
/// v, the measured x, e, u, u_cmd, the friction and the disturbance; the velocity estimate when
/// the controller estimates one; ISMC's sigma1, theta and km; ISMC-NN's N weights and F_NN,
/// and with the composite law its lambda_min, gate and zeta (and da1, da0, db0 with its
/// model-error regressors, u_model with their compensation, rejected with a residual_limit).
fn record_numbers<const N: usize>(scenario: &Scenario<N>, kind: ControllerKind) -> u64 {
    let estimated = |velocity: Option<&ismc_nn::VelocitySource<f64>>| {
        u64::from(matches!(
            velocity,
            Some(ismc_nn::VelocitySource::Estimated { .. })
        ))
    };
    let ismc = scenario.controller.ismc_nn.as_ref().map(|c| &c.velocity);
    let pid = scenario.controller.pid.as_ref().map(|c| &c.velocity);
    12 + match kind {
        ControllerKind::IsmcNn => {
            let composite = scenario.controller.ismc_nn.and_then(|c| c.composite);
            let model_errors = composite.is_some_and(|c| c.model_errors);
            estimated(ismc)
                + 3
                + N as u64
                + 1
                + 3 * u64::from(composite.is_some())
                + 3 * u64::from(model_errors)
                + u64::from(composite.is_some_and(|c| c.compensate_model_errors))
        }
        ControllerKind::Ismc => estimated(ismc) + 3,
        ControllerKind::Pid => estimated(pid),
    }
}

/// Bytes a number of a record takes in an MCAP trace compressed with `compression`, and in a
/// CSV trace: the figures of [`MAX_TRACE_RECORDS`] per number, rounded up, for estimates.
fn bytes_per_number(compression: Option<Compression>) -> f64 {
    match compression {
        Some(Compression::Zstd) => 9.0,
        Some(Compression::Lz4) => 16.0,
        Some(Compression::None) => 30.0,
        // CSV
        None => 19.0,
    }
}

/// A trace of more than [`MAX_TRACE_RECORDS`] records is refused at `trace.every`, with its
/// records, its estimated sizes and what to do; without a trace there is no limit.
fn check_trace_size<const N: usize>(
    parts: &Parts<N>,
    source: &Source,
    kind: ControllerKind,
    targets: &TraceTargets,
) -> Result<(), ScenarioError> {
    let every = parts.resolved.trace.every;
    let records = trace_records(parts.samples, every);
    if records <= MAX_TRACE_RECORDS || (targets.mcap.is_none() && targets.csv.is_none()) {
        return Ok(());
    }
    let numbers = record_numbers(&parts.resolved, kind) as f64;
    let gb = |format| records as f64 * numbers * bytes_per_number(format) / 1e9;
    let compression = parts.mcap_options.compression;
    let mut sizes = Vec::new();
    if targets.mcap.is_some() {
        sizes.push(format!(
            "{:.0} GB as MCAP ({})",
            gb(Some(compression)),
            compression.name()
        ));
    }
    if targets.csv.is_some() {
        sizes.push(format!("{:.0} GB as CSV", gb(None)));
    }
    Err(source.error_at(
        "trace.every",
        format!(
            "found {every}, which keeps {records} records of the {samples} samples \
             (duration = {duration} s at ts = {ts} s), about {sizes}: a trace holds at most \
             {MAX_TRACE_RECORDS} records; expected trace.every = {needed} or more, a shorter \
             `duration`, or --no-trace (without --csv) to run without a trace",
            samples = parts.samples,
            duration = ismc_nn::Number(parts.resolved.duration),
            ts = parts.ts,
            sizes = sizes.join(" and "),
            needed = every_within(parts.samples, MAX_TRACE_RECORDS),
        ),
    ))
}

/// A built controller of any kind.
enum Built<const N: usize> {
    IsmcNn(ismc_nn::IsmcNn<f64, N>),
    /// ISMC-NN with the composite law of `[controller.ismc-nn.composite]`.
    Composite(Box<ismc_nn::CompositeIsmcNn<f64, N>>),
    Pid(ismc_nn::Pid<f64>),
}

/// Everything a run needs, built and checked.
struct Parts<const N: usize> {
    controller: Built<N>,
    mcap_options: McapOptions,
    ts: f64,
    sim: Simulator,
    reference: Trajectory,
    sensor: Sensor,
    actuator: Actuator,
    sensor_faults: SensorFaultInjector,
    actuator_faults: ActuatorFaultInjector,
    samples: u64,
    bounds: DivergenceBounds,
    /// The move the reference makes, if it is one.
    motion: Option<Move>,
    /// The scenario resolved for the controller that runs: what the trace stores.
    resolved: Scenario<N>,
}

/// Checks the scenario-level fields and builds every part of a run of `kind`, so that every
/// error is found before any simulation.
fn build<const N: usize>(
    scenario: &Scenario<N>,
    source: &Source,
    kind: ControllerKind,
    base_dir: &Path,
) -> Result<Parts<N>, ScenarioError> {
    // The run's controller is the resolved scenario's: the defaults that depend on its sample
    // time are its own, and the scenario stored in the trace re-runs what ran.
    let mut resolved = scenario.clone();
    resolved.controller.kind = kind;
    let name = resolved.name.clone();
    // The reference, built at most once: for a default of `resolve` and for the run.
    let built = std::cell::OnceCell::new();
    resolved.resolve_with(&name, || {
        built
            .get_or_init(|| scenario.reference.build_with_base(base_dir))
            .as_ref()
            .ok()
    });
    let scenario = &resolved;
    if !(scenario.duration.is_finite() && scenario.duration > 0.0) {
        return Err(source.error_at(
            "duration",
            format!(
                "found {}, expected a finite time > 0 s",
                ismc_nn::Number(scenario.duration)
            ),
        ));
    }
    if scenario.trace.every == 0 {
        return Err(source.error_at("trace.every", "found 0, expected an integer >= 1"));
    }
    let mcap_options = scenario
        .trace
        .mcap_options()
        .map_err(|(key, message)| source.error_at(&format!("trace.{key}"), message))?;
    let t_settle = scenario.metrics.t_settle;
    if !(t_settle.is_finite() && t_settle >= 0.0) {
        return Err(source.error_at(
            "metrics.t_settle",
            format!("found {t_settle}, expected a finite time >= 0 s"),
        ));
    }
    if let Some(band) = scenario.metrics.band
        && !(band.is_finite() && band > 0.0)
    {
        return Err(source.error_at(
            "metrics.band",
            format!(
                "found {}, expected a settling band > 0 mm (finite), or no `band` for 1 % of \
                 the move's length",
                ismc_nn::Number(band)
            ),
        ));
    }
    // The plant first: a controller's nominal model defaults to the plant's, so a bad plant must
    // be reported as the plant's.
    scenario
        .plant
        .validate()
        .map_err(|e| plant_error(source, e.within("plant")))?;
    // The actuator too: its limits are the controllers' defaults.
    scenario
        .actuator
        .validate()
        .map_err(|e| plant_error(source, e.within("actuator")))?;
    let missing = |section: &str| {
        source.error_at(
            &format!("controller.{section}"),
            format!("is missing: controller {kind} needs its settings in [controller.{section}]"),
        )
    };
    let (controller, ts) = match kind {
        ControllerKind::IsmcNn | ControllerKind::Ismc => {
            let section = scenario
                .controller
                .ismc_nn
                .ok_or_else(|| missing("ismc-nn"))?;
            let mut config = section.config;
            if kind == ControllerKind::Ismc {
                config = config.without_network();
            }
            let built = config
                .build()
                .map_err(|e| controller_error(source, "controller.ismc-nn", e))?;
            check_velocity(source, scenario, "controller.ismc-nn", &config.velocity)?;
            // the composite law, for ISMC-NN only (ISMC's weights never move)
            let built = match section.composite {
                Some(composite) if kind == ControllerKind::IsmcNn => Built::Composite(Box::new(
                    crate::composite_section::build(&config, &composite).map_err(|e| {
                        let note =
                            crate::composite_section::recommended_note(&composite, &e, config.ts);
                        let mut err = controller_error(source, "controller.ismc-nn.composite", e);
                        err.message.push_str(&note.unwrap_or_default());
                        err
                    })?,
                )),
                _ => Built::IsmcNn(built),
            };
            (built, config.ts)
        }
        ControllerKind::Pid => {
            let config = scenario.controller.pid.ok_or_else(|| missing("pid"))?;
            let built = config
                .build()
                .map_err(|e| controller_error(source, "controller.pid", e))?;
            check_velocity(source, scenario, "controller.pid", &config.velocity)?;
            (Built::Pid(built), config.ts)
        }
    };
    let steps = scenario.duration / ts;
    if steps > 1e9 {
        return Err(source.error_at(
            "duration",
            format!(
                "found {} s, which is {steps:e} samples at ts = {} s: at most 1e9 samples",
                ismc_nn::Number(scenario.duration),
                ismc_nn::Number(ts)
            ),
        ));
    }
    // The last sample is at the largest k Ts <= duration (up to rounding).
    let samples = (steps * (1.0 + 1e-12)).floor() as u64 + 1;
    // RK4 work: samples x substeps right-hand sides x 4; beyond 1e10 substeps a run takes hours.
    if let Some(substeps) = scenario.sim.substeps {
        let work = samples as f64 * f64::from(substeps);
        if work > 1e10 {
            return Err(source.error_at(
                "sim.substeps",
                format!(
                    "found {substeps}, which with {samples} samples is {work:e} RK4 steps: \
                     expected at most 1e10 in all (fewer substeps, a shorter duration, or \
                     integrator = \"dopri\")"
                ),
            ));
        }
    }
    // Dormand-Prince takes up to Ts / h_min steps a sample (every one at h_min when the
    // tolerances cannot be met): the same bound on the work.
    if scenario.sim.integrator == usm_plant::IntegratorKind::Dopri
        && let Some(h_min) = scenario.sim.h_min.filter(|h| *h > 0.0)
    {
        let work = samples as f64 * (ts / h_min);
        if work > 1e10 {
            return Err(source.error_at(
                "sim.h_min",
                format!(
                    "found {h_min} s, which with {samples} samples of {ts} s allows up to \
                     {work:e} Dormand-Prince steps: expected at most 1e10 in all (a larger \
                     h_min, or a shorter duration)"
                ),
            ));
        }
    }

    let streams = RandomStreams::new(scenario.seed);
    let sim = Simulator::new(
        &scenario.plant,
        &scenario.disturbance,
        &scenario.sim,
        ts,
        &streams,
    )
    .map_err(|e| plant_error(source, e))?;
    let reference = built
        .into_inner()
        .unwrap_or_else(|| scenario.reference.build_with_base(base_dir))
        .map_err(|e| plant_error(source, e.within("reference")))?;
    // Sensor::new and Actuator::new name their section themselves.
    let sensor = Sensor::new(&scenario.sensor, &streams).map_err(|e| plant_error(source, e))?;
    let actuator = Actuator::new(&scenario.actuator).map_err(|e| plant_error(source, e))?;
    // The move, from the reference at the first and the last sample's time (as the loop
    // computes it).
    let at = |t: f64| {
        let r = reference.sample(t);
        [r.x, r.v, r.a]
    };
    let motion = Move::detect(
        at(0.0),
        at(samples.saturating_sub(1) as f64 * ts),
        scenario.metrics.band,
    );
    let bounds = DivergenceBounds::new(
        &reference,
        scenario.duration,
        scenario.plant.x0,
        scenario.plant.v0,
    );
    let sensor_faults = scenario
        .sensor
        .faults
        .build(ts, samples, &streams)
        .map_err(|e| plant_error(source, e.within("sensor.faults")))?;
    let actuator_faults = scenario
        .actuator
        .faults
        .build(
            ts,
            samples,
            scenario.actuator.u_min,
            scenario.actuator.u_max,
        )
        .map_err(|e| plant_error(source, e.within("actuator.faults")))?;
    Ok(Parts {
        controller,
        mcap_options,
        ts,
        sim,
        reference,
        sensor,
        actuator,
        sensor_faults,
        actuator_faults,
        samples,
        bounds,
        motion,
        resolved,
    })
}

/// Checks that `scenario` can be run with `kind`, building every part, without simulating.
pub fn check<const N: usize>(
    scenario: &Scenario<N>,
    source: &Source,
    kind: ControllerKind,
    base_dir: &Path,
) -> Result<(), ScenarioError> {
    build(scenario, source, kind, base_dir).map(|_| ())
}

/// Checks everything [`run`] checks before its first sample, without simulating: [`check`],
/// and a trace to `targets` within [`MAX_TRACE_RECORDS`] (no limit when `targets` has no file).
pub fn check_run<const N: usize>(
    scenario: &Scenario<N>,
    source: &Source,
    kind: ControllerKind,
    base_dir: &Path,
    targets: &TraceTargets,
) -> Result<(), ScenarioError> {
    let parts = build(scenario, source, kind, base_dir)?;
    check_trace_size(&parts, source, kind, targets)
}

/// Runs `scenario` with controller `kind`, streaming the trace to `targets`. `kind` replaces
/// the scenario's `controller.kind` before its defaults are resolved ([`Scenario::resolve`]), so
/// that the defaults depending on the sample time are those of `kind`, and the scenario stored
/// in the trace and the metrics name the controller that ran. A relative CSV reference path is
/// taken relative to `base_dir`. Every part is built and checked before the first sample
/// ([`check_run`]: a trace beyond [`MAX_TRACE_RECORDS`] is refused then); a trace file
/// appears under its final name only when complete. Setting `stop` (e.g. from a Ctrl-C
/// handler) ends the run at the next sample with [`RunError::Interrupted`], and no trace; a
/// state beyond [`DivergenceBounds`] ends it with [`RunError::Diverged`], and no
/// trace. [`run_staged`] is the same run with a progress observer, and its trace left to be
/// committed.
pub fn run<const N: usize>(
    scenario: &Scenario<N>,
    source: &Source,
    kind: ControllerKind,
    base_dir: &Path,
    targets: &TraceTargets,
    stop: &AtomicBool,
) -> Result<RunOutcome, RunError> {
    run_staged(scenario, source, kind, base_dir, targets, stop, &mut ())?.commit()
}

/// Told how far a run has come, from inside its sample loop: the library's side of a progress
/// display, which knows nothing of terminals (the binary draws a bar on one). `()` observes
/// nothing.
pub trait Progress {
    /// `done` of the run's `total` controller samples have been simulated. Called before the
    /// first sample (`done = 0`) and then every [`PROGRESS_EVERY`] samples, so it may be slow
    /// compared with a sample; not called at the end (the run's result says it ended).
    fn update(&mut self, done: u64, total: u64);
}

impl Progress for () {
    fn update(&mut self, _done: u64, _total: u64) {}
}

/// Samples between two calls of [`Progress::update`] (a power of two, so that the loop's check
/// is one mask): 4096, some 2 ms of a typical run.
pub const PROGRESS_EVERY: u64 = 1 << 12;

/// A finished run whose trace is complete but not yet under its final names: what
/// [`run_staged`] returns. [`Staged::commit`] renames the trace into place; [`commit_all`] does
/// so for several runs at once (all or nothing); dropped, it leaves no trace.
#[derive(Debug)]
pub struct Staged {
    /// The run's result; its `mcap` and `csv` are set by the commit.
    pub outcome: RunOutcome,
    trace: Option<CompletedTrace>,
}

impl Staged {
    /// Renames the run's trace files into place and returns the outcome with their paths.
    pub fn commit(self) -> Result<RunOutcome, RunError> {
        let mut outcome = self.outcome;
        if let Some(trace) = self.trace {
            let Written { mcap, csv } = trace.commit()?;
            (outcome.mcap, outcome.csv) = (mcap, csv);
        }
        Ok(outcome)
    }
}

/// Renames the traces of several runs into place together ([`commit_together`]): every final
/// name is checked before the first rename, and if one fails, the new files of the others are
/// removed again, so that the set of traces appears whole or not at all (as far as the
/// filesystem allows: a file that replaced an existing one cannot be restored).
pub fn commit_all(runs: Vec<Staged>) -> Result<Vec<RunOutcome>, RunError> {
    let (mut outcomes, traces): (Vec<RunOutcome>, Vec<Option<CompletedTrace>>) =
        runs.into_iter().map(|r| (r.outcome, r.trace)).unzip();
    let with_trace: Vec<usize> = (0..traces.len()).filter(|&i| traces[i].is_some()).collect();
    let written = commit_together(traces.into_iter().flatten().collect())?;
    for (i, Written { mcap, csv }) in with_trace.into_iter().zip(written) {
        outcomes[i].mcap = mcap;
        outcomes[i].csv = csv;
    }
    Ok(outcomes)
}

/// [`run`], telling `progress` how far it has come, and leaving its trace complete under
/// temporary names until the returned [`Staged`] is committed. The samples, metrics and trace
/// are the same with any `progress`: it only observes.
pub fn run_staged<const N: usize>(
    scenario: &Scenario<N>,
    source: &Source,
    kind: ControllerKind,
    base_dir: &Path,
    targets: &TraceTargets,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<Staged, RunError> {
    // The trace's weights are held by value, up to MAX_NODES of them.
    const { assert!(N <= crate::scenario::MAX_NODES) };
    let parts = build(scenario, source, kind, base_dir)?;
    check_trace_size(&parts, source, kind, targets)?;
    let scenario_json = serde_json::to_string(&parts.resolved).map_err(TraceError::from)?;
    let mut trace = TraceWriter::start(
        targets.mcap.as_deref(),
        targets.csv.as_deref(),
        &scenario_json,
        &parts.mcap_options,
    )?;
    let Parts {
        controller,
        ts,
        sim,
        reference,
        mut sensor,
        mut actuator,
        mut sensor_faults,
        actuator_faults,
        samples,
        bounds,
        motion,
        ..
    } = parts;
    let mut metrics = MetricsAccumulator::new(ts, scenario.metrics.t_settle);
    if let Some(motion) = motion {
        metrics = metrics.with_move(motion);
    }
    let samples_loop = Loop {
        controller: &controller,
        reference: &reference,
        sensor: &mut sensor,
        actuator: &mut actuator,
        sensor_faults: &mut sensor_faults,
        actuator_faults: &actuator_faults,
        ts,
        samples,
        metrics,
        trace: trace.as_mut(),
        every: scenario.trace.every,
        records: 0,
        stop,
        bounds,
        kind,
        progress,
    };
    // The loop is compiled for each friction model and controller: no dispatch per stage.
    let (mut metrics, records) = sim.specialise(samples_loop)?;
    metrics.controller = Some(kind);
    if let Some(err) = overflow(&metrics, trace.is_some()) {
        // The trace is dropped unfinished: its temporary files are removed.
        return Err(err);
    }
    let end_ns = time_ns(samples.saturating_sub(1), ts);
    let trace = trace.map(|t| t.complete(end_ns, &metrics)).transpose()?;
    Ok(Staged {
        outcome: RunOutcome {
            kind,
            metrics,
            records,
            mcap: None,
            csv: None,
        },
        trace,
    })
}

/// [`RunError::Overflow`] for the first metric of `m` that is not finite though the signal it
/// sums is (the state stayed inside its divergence bounds); `trace`: whether a trace was asked
/// for.
fn overflow(m: &Metrics, trace: bool) -> Option<RunError> {
    let sums = [
        ("e_rms", m.e_rms, "e", m.e_max, "mm"),
        ("iae", m.iae, "e", m.e_max, "mm"),
        ("u_rms", m.u_rms, "u", m.u_max, "V"),
        ("u_tv", m.u_tv, "u", m.u_max, "V"),
    ];
    sums.into_iter()
        .find(|s| !s.1.is_finite())
        .map(|(metric, _, signal, largest, unit)| RunError::Overflow {
            metric,
            signal,
            largest,
            unit,
            trace,
        })
}

/// A run of a scenario of whatever node count its file asks for, for [`crate::parse::parse`]:
///
/// ```no_run
/// use std::path::Path;
/// use std::sync::atomic::AtomicBool;
/// use usm_cli::parse::{self, Format};
/// use usm_cli::runner::{Run, TraceTargets};
///
/// let bytes = std::fs::read("configs/paper.toml")?;
/// let stop = AtomicBool::new(false);
/// let run = Run { controller: None, base_dir: Path::new("configs"), targets: &TraceTargets::default(), stop: &stop };
/// let outcome = parse::parse(&bytes, Format::Toml, &[], run)??;
/// println!("e_ss = {:?} mm", outcome.metrics.e_ss);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Run<'a> {
    /// The controller to run; `None`: the scenario's `controller.kind`.
    pub controller: Option<ControllerKind>,
    /// The folder relative CSV reference paths are taken from.
    pub base_dir: &'a Path,
    /// Where the traces go.
    pub targets: &'a TraceTargets,
    /// Set to stop the run at the next sample.
    pub stop: &'a AtomicBool,
}

impl WithScenario for Run<'_> {
    type Output = Result<RunOutcome, RunError>;

    fn call<const N: usize>(self, scenario: Scenario<N>, source: &Source) -> Self::Output {
        let kind = self.controller.unwrap_or(scenario.controller.kind);
        run(
            &scenario,
            source,
            kind,
            self.base_dir,
            self.targets,
            self.stop,
        )
    }
}

/// Sample `k`'s time in ns (`k Ts`, rounded).
fn time_ns(k: u64, ts: f64) -> u64 {
    (k as f64 * ts * 1e9).round() as u64
}

/// The sample loop's parts but the simulator, which [`Simulator::specialise`] hands it with
/// its friction model's own type.
struct Loop<'a, const N: usize> {
    controller: &'a Built<N>,
    reference: &'a Trajectory,
    sensor: &'a mut Sensor,
    actuator: &'a mut Actuator,
    sensor_faults: &'a mut SensorFaultInjector,
    actuator_faults: &'a ActuatorFaultInjector,
    ts: f64,
    samples: u64,
    metrics: MetricsAccumulator,
    /// The trace writer, if the run writes a trace.
    trace: Option<&'a mut TraceWriter>,
    /// Keep every `every`-th sample in the trace.
    every: u64,
    /// Records handed to the trace.
    records: u64,
    stop: &'a AtomicBool,
    /// A state beyond these ends the run as diverged.
    bounds: DivergenceBounds,
    /// The controller that runs, for the divergence message.
    kind: ControllerKind,
    /// Told how far the run has come, every [`PROGRESS_EVERY`] samples.
    progress: &'a mut dyn Progress,
}

impl<const N: usize> Specialised for Loop<'_, N> {
    /// The metrics and the number of trace records.
    type Output = Result<(Metrics, u64), RunError>;

    fn call<F: Friction>(mut self, mut sim: Simulator<F>) -> Self::Output {
        let metrics = match self.controller {
            Built::IsmcNn(c) => self.drive(&mut sim, c)?,
            Built::Composite(c) => self.drive(&mut sim, c.as_ref())?,
            Built::Pid(c) => self.drive(&mut sim, c)?,
        };
        Ok((metrics, self.records))
    }
}

impl<const N: usize> Loop<'_, N> {
    /// [`RunError::Diverged`] if the plant's state `x` (mm), `v` (mm/s) at sample `k` is beyond
    /// the run's bounds.
    #[inline]
    fn check_divergence(&self, k: u64, x: f64, v: f64) -> Result<(), RunError> {
        let Some((quantity, value, unit, bound)) = self.bounds.check(x, v) else {
            return Ok(());
        };
        let (section, gains) = match self.kind {
            // k1 divides the surface term of eq. (22): a larger one is the gentler.
            ControllerKind::IsmcNn => ("ismc-nn", "k2, xi1, xi2, l, gamma, or a larger k1"),
            ControllerKind::Ismc => ("ismc-nn", "k2, xi1, xi2, gamma, or a larger k1"),
            ControllerKind::Pid => ("pid", "kp, ki, kd"),
        };
        Err(RunError::Diverged {
            // The sample's time rounded to the ns, as the trace logs it: 0.3, not
            // 0.30000000000000004.
            t: time_ns(k, self.ts) as f64 / 1e9,
            quantity,
            value,
            unit,
            bound,
            controller: self.kind,
            section,
            ts: self.ts,
            gains,
            trace: self.trace.is_some(),
        })
    }

    /// The loop of docs/design.md §2: at sample k, measure, step the controller with the
    /// reference at t_k, apply u_k through the actuator, integrate the plant over
    /// [t_k, t_k + Ts).
    fn drive<F: Friction, C: Controller<f64>>(
        &mut self,
        sim: &mut Simulator<F>,
        controller: &C,
    ) -> Result<Metrics, RunError> {
        let mut state = controller.initial_state();
        // The composite law's values are in the trace with the law (`Reported::when`); da1,
        // da0, db0 with its model-error regressors, u_model with their compensation, rejected
        // with a residual_limit.
        let composite = matches!(self.controller, Built::Composite(_));
        let with = |option: fn(&ismc_nn::CompositeConfig<f64>) -> bool| {
            matches!(
                &self.controller,
                Built::Composite(c) if c.composite().is_some_and(|law| option(law.config()))
            )
        };
        let model_errors = with(|c| c.model_errors);
        let compensated = with(|c| c.compensate_model_errors);
        let limited = with(|c| c.residual_limit.is_some());
        let mut last_w: Option<Vec<f64>> = None;
        let mut last_km = None;
        for k in 0..self.samples {
            if k & (PROGRESS_EVERY - 1) == 0 {
                self.progress.update(k, self.samples);
            }
            let plant = sim.state();
            let t = k as f64 * self.ts;
            self.check_divergence(k, plant.x, plant.v)?;
            let r = self.reference.sample(t);
            let measured = self.sensor.measure(plant.x, plant.v);
            let (received, sensor_fault) = self.sensor_faults.apply(k, measured);
            let out = controller.step(
                &mut state,
                &Ref {
                    x: r.x,
                    v: r.v,
                    a: r.a,
                },
                &match received {
                    Some(m) => Measurement { x: m.x, v: m.v },
                    // No sample arrived: the controller's input for "no valid position".
                    None => Measurement::position(f64::NAN),
                },
            );
            if self.stop.load(Ordering::Relaxed) {
                return Err(RunError::Interrupted {
                    // 0.3, not 0.30000000000000004
                    t: time_ns(k, self.ts) as f64 / 1e9,
                    trace: self.trace.is_some(),
                });
            }
            let u_cmd = out.u();
            let applied = self.actuator.apply(u_cmd);
            let (u, actuator_fault) = self.actuator_faults.apply(k, applied.u);
            let (friction, disturbance) = if k + 1 < self.samples {
                let report = sim.step(u)?;
                (report.friction, report.disturbance)
            } else {
                let forces = sim.forces(u);
                (forces.friction, forces.disturbance)
            };
            let e = plant.x - r.x;
            let flags = out.flags();
            self.metrics.push(
                t,
                e,
                u,
                flags.is_saturated() || applied.saturated,
                flags.is_fault(),
            );
            self.metrics.push_move(t, plant.x, [r.x, r.v, r.a]);
            let faults = Faults::default()
                .with(Faults::STUCK, sensor_fault.stuck)
                .with(Faults::SPIKE, sensor_fault.spike)
                .with(Faults::SENSOR_NAN, sensor_fault.nan)
                .with(Faults::SENSOR_MISSING, sensor_fault.missing)
                .with(Faults::ACTUATOR_SATURATED, actuator_fault.saturated)
                .with(Faults::ACTUATOR_DEAD, actuator_fault.dead)
                .with(
                    Faults::FAULT_INPUT,
                    flags.contains(ismc_nn::Flags::FAULT_INPUT),
                )
                .with(
                    Faults::FAULT_NUMERIC,
                    flags.contains(ismc_nn::Flags::FAULT_NUMERIC),
                );
            self.metrics.push_injected(faults);
            if let Some(trace) = self.trace.as_deref_mut()
                && k % self.every == 0
            {
                // At a safe output the controller computed none of its values but its state
                // (km, W): they are missing, not zeros.
                let missing = flags.is_fault();
                let model_error = |i: usize| out.model_errors().map(|d| d[i]);
                let record = StepRecord {
                    t,
                    x_ref: r.x,
                    v_ref: r.v,
                    a_ref: r.a,
                    x: plant.x,
                    v: plant.v,
                    x_meas: received.map(|m| m.x),
                    v_est: Reported::new(out.velocity_estimate(), missing),
                    e,
                    u,
                    u_cmd,
                    friction,
                    disturbance,
                    sigma1: Reported::new(out.sigma1(), missing),
                    theta: Reported::new(out.theta(), missing),
                    km: out.km(),
                    w: out.weights().and_then(Weights::new),
                    f_nn: Reported::new(out.f_nn(), missing),
                    lambda_min: Reported::when(composite, out.lambda_min(), missing),
                    gate: Reported::when(composite, out.gate(), missing),
                    zeta: Reported::when(composite, out.prediction_error(), missing),
                    da1: Reported::when(model_errors, model_error(0), missing),
                    da0: Reported::when(model_errors, model_error(1), missing),
                    db0: Reported::when(model_errors, model_error(2), missing),
                    u_model: Reported::when(compensated, out.model_compensation(), missing),
                    // 1 for an interval left out, 0 taken
                    rejected: Reported::when(
                        limited,
                        out.residual_rejected().map(|r| if r { 1.0 } else { 0.0 }),
                        missing,
                    ),
                    faults,
                };
                trace.push(time_ns(k, self.ts), record)?;
                self.records += 1;
            }
            if k + 1 == self.samples {
                last_w = out.weights().map(<[f64]>::to_vec);
                last_km = out.km();
            }
        }
        Ok(self.metrics.finish(last_w, last_km))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The records of a trace, counted by keeping the samples k with k % every == 0 one by one,
    /// and the smallest `every` within a limit, found by trying each: both agree with the
    /// arithmetic, at the boundaries too.
    #[test]
    fn trace_records_and_the_every_that_fits() {
        for samples in 0..40_u64 {
            for every in 1..12_u64 {
                let kept = (0..samples).filter(|k| k % every == 0).count() as u64;
                assert_eq!(trace_records(samples, every), kept, "{samples}, {every}");
            }
        }
        assert_eq!(trace_records(50_001, 1), 50_001);
        assert_eq!(trace_records(50_001, 10), 5_001);
        for samples in 1..60_u64 {
            for max in 1..8_u64 {
                let smallest = (1..)
                    .find(|&e| (0..samples).filter(|k| k % e == 0).count() as u64 <= max)
                    .expect("every = samples keeps one");
                assert_eq!(every_within(samples, max), smallest, "{samples}, {max}");
            }
        }
        // 1e9 + 1 samples: every = 10 keeps 1e8 + 1 records, 11 keeps 90 909 091.
        assert_eq!(trace_records(1_000_000_001, 10), MAX_TRACE_RECORDS + 1);
        assert_eq!(every_within(1_000_000_001, MAX_TRACE_RECORDS), 11);
    }

    /// The default reference x_d = sin(2 pi t) mm has peaks 1 mm and 2 pi mm/s; from x0 = 0.5 mm,
    /// v0 = -1 mm/s the bounds are 1e6 (1 + 1 + 0.5) mm and 1e6 (1 + 2 pi + 1) mm/s. A NaN or an
    /// infinite state is out of them, a state just inside is not.
    #[test]
    fn divergence_bounds_of_the_default_sine() {
        let reference = usm_plant::ReferenceConfig::default()
            .build_with_base(Path::new("."))
            .expect("the default reference");
        let b = DivergenceBounds::new(&reference, 5.0, 0.5, -1.0);
        assert!((b.x - 2.5e6).abs() < 1e-3, "{b:?}");
        let v = 1e6 * (2.0 + 2.0 * std::f64::consts::PI);
        // 100 000 points over 5 periods hit the sine's peak speed (at t = k / 2) exactly.
        assert!((b.v - v).abs() < 1e-3, "{b:?}");
        assert_eq!(b.check(2.4e6, -v * 0.999), None);
        assert_eq!(b.check(-2.6e6, 0.0).map(|c| c.0), Some("position x"));
        assert_eq!(b.check(f64::NAN, 0.0).map(|c| c.0), Some("position x"));
        assert_eq!(
            b.check(0.0, f64::NEG_INFINITY).map(|c| c.0),
            Some("velocity x'")
        );
        assert_eq!(b.check(0.0, f64::NAN).map(|c| c.0), Some("velocity x'"));
    }
}
