//! The runner: builds a scenario's parts, checks them all before simulating, then runs the
//! discrete loop of docs/design.md §2 and streams the trace.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use ismc_nn::{Controller, Measurement, Reference as Ref, Telemetry};
use usm_plant::{
    Actuator, ConfigError, Friction, RandomStreams, Reference, Sensor, SimError, Simulator,
    Specialised, Trajectory,
};

use crate::metrics::{Metrics, MetricsAccumulator};
use crate::parse::{ScenarioError, Source, WithScenario};
use crate::scenario::{ControllerKind, Scenario};
use crate::trace::{McapOptions, StepRecord, TraceError, TraceWriter, Weights, Written};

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
    #[error(
        "the simulation failed: {0}; a stiff friction model may need more `sim.substeps`, a \
         larger `sim.max_speed` for the stiffness check, or `sim.integrator = \"dopri\"`"
    )]
    Sim(#[from] SimError),
    /// The run was stopped before its end; no trace was written.
    #[error("interrupted at t = {t} s: no trace was written")]
    Interrupted {
        /// Simulated time (s) of the sample at which the run stopped.
        t: f64,
    },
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
        ("controller.pid", "a1" | "a0" | "b0") => format!("feedforward.{}", err.parameter),
        (_, "cutoff_hz") => "velocity.estimated.cutoff_hz".to_owned(),
        (_, p) => p.to_owned(),
    };
    let mut path = format!("{section}.{key}");
    if let Some(i) = err.index {
        path.push_str(&format!("[{i}]"));
    }
    let message = if err.problem == ismc_nn::Problem::Missing {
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

/// A built controller of any kind.
enum Built<const N: usize> {
    IsmcNn(ismc_nn::IsmcNn<f64, N>),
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
    samples: u64,
}

/// Checks the scenario-level fields and builds every part of a run of `kind`, so that every
/// error is found before any simulation.
fn build<const N: usize>(
    scenario: &Scenario<N>,
    source: &Source,
    kind: ControllerKind,
    base_dir: &Path,
) -> Result<Parts<N>, ScenarioError> {
    let mut scenario = scenario.clone();
    let name = scenario.name.clone();
    scenario.resolve(&name, base_dir);
    let scenario = &scenario;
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
            let mut config = scenario
                .controller
                .ismc_nn
                .ok_or_else(|| missing("ismc-nn"))?;
            if kind == ControllerKind::Ismc {
                config = config.without_network();
            }
            let built = config
                .build()
                .map_err(|e| controller_error(source, "controller.ismc-nn", e))?;
            check_velocity(source, scenario, "controller.ismc-nn", &config.velocity)?;
            (Built::IsmcNn(built), config.ts)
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
                "found {} s, which is {steps:e} samples at ts = {ts} s: at most 1e9 samples",
                ismc_nn::Number(scenario.duration)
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
    let reference = scenario
        .reference
        .build_with_base(base_dir)
        .map_err(|e| plant_error(source, e.within("reference")))?;
    // Sensor::new and Actuator::new name their section themselves.
    let sensor = Sensor::new(&scenario.sensor, &streams).map_err(|e| plant_error(source, e))?;
    let actuator = Actuator::new(&scenario.actuator).map_err(|e| plant_error(source, e))?;
    Ok(Parts {
        controller,
        mcap_options,
        ts,
        sim,
        reference,
        sensor,
        actuator,
        samples,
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

/// Runs `scenario` with controller `kind`, streaming the trace to `targets`. A relative CSV
/// reference path is taken relative to `base_dir`. Every part is built and checked before the
/// first sample; a trace file appears under its final name only when complete. Setting `stop`
/// (e.g. from a Ctrl-C handler) ends the run at the next sample with
/// [`RunError::Interrupted`], and no trace.
pub fn run<const N: usize>(
    scenario: &Scenario<N>,
    source: &Source,
    kind: ControllerKind,
    base_dir: &Path,
    targets: &TraceTargets,
    stop: &AtomicBool,
) -> Result<RunOutcome, RunError> {
    // The trace's weights are held by value, up to MAX_NODES of them.
    const { assert!(N <= crate::scenario::MAX_NODES) };
    let parts = build(scenario, source, kind, base_dir)?;
    let scenario_json = serde_json::to_string(scenario).map_err(TraceError::from)?;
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
        samples,
        ..
    } = parts;
    let samples_loop = Loop {
        controller: &controller,
        reference: &reference,
        sensor: &mut sensor,
        actuator: &mut actuator,
        ts,
        samples,
        metrics: MetricsAccumulator::new(ts, scenario.metrics.t_settle),
        trace: trace.as_mut(),
        every: scenario.trace.every,
        records: 0,
        stop,
    };
    // The loop is compiled for each friction model and controller: no dispatch per stage.
    let (metrics, records) = sim.specialise(samples_loop)?;
    let end_ns = time_ns(samples.saturating_sub(1), ts);
    let Written { mcap, csv } = match trace {
        Some(trace) => trace.finish(end_ns, &metrics)?,
        None => Written::default(),
    };
    Ok(RunOutcome {
        kind,
        metrics,
        records,
        mcap,
        csv,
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
}

impl<const N: usize> Specialised for Loop<'_, N> {
    /// The metrics and the number of trace records.
    type Output = Result<(Metrics, u64), RunError>;

    fn call<F: Friction>(mut self, mut sim: Simulator<F>) -> Self::Output {
        let metrics = match self.controller {
            Built::IsmcNn(c) => self.drive(&mut sim, c)?,
            Built::Pid(c) => self.drive(&mut sim, c)?,
        };
        Ok((metrics, self.records))
    }
}

impl<const N: usize> Loop<'_, N> {
    /// The loop of docs/design.md §2: at sample k, measure, step the controller with the
    /// reference at t_k, apply u_k through the actuator, integrate the plant over
    /// [t_k, t_k + Ts).
    fn drive<F: Friction, C: Controller<f64>>(
        &mut self,
        sim: &mut Simulator<F>,
        controller: &C,
    ) -> Result<Metrics, RunError> {
        let mut state = controller.initial_state();
        let mut last_w: Option<Vec<f64>> = None;
        let mut last_km = None;
        for k in 0..self.samples {
            let plant = sim.state();
            let t = k as f64 * self.ts;
            let r = self.reference.sample(t);
            let measured = self.sensor.measure(plant.x, plant.v);
            let out = controller.step(
                &mut state,
                &Ref {
                    x: r.x,
                    v: r.v,
                    a: r.a,
                },
                &Measurement {
                    x: measured.x,
                    v: measured.v,
                },
            );
            if self.stop.load(Ordering::Relaxed) {
                return Err(RunError::Interrupted { t });
            }
            let u_cmd = out.u();
            let applied = self.actuator.apply(u_cmd);
            let u = applied.u;
            let (friction, disturbance) = if k + 1 < self.samples {
                let report = sim.step(applied.u)?;
                (report.friction, report.disturbance)
            } else {
                let forces = sim.forces(applied.u);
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
            if let Some(trace) = self.trace.as_deref_mut()
                && k % self.every == 0
            {
                let record = StepRecord {
                    t,
                    x_ref: r.x,
                    v_ref: r.v,
                    a_ref: r.a,
                    x: plant.x,
                    v: plant.v,
                    x_meas: measured.x,
                    v_est: out.velocity_estimate(),
                    e,
                    u,
                    u_cmd,
                    friction,
                    disturbance,
                    sigma1: out.sigma1(),
                    theta: out.theta(),
                    km: out.km(),
                    w: out.weights().and_then(Weights::new),
                    f_nn: out.f_nn(),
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
