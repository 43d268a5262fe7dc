//! The checked plan of one run: a scenario, the controller that runs it, and everything the
//! run needs, every setting checked and every part built.
//!
//! [`Plan::new`] is the one step from what a file says (a [`Scenario`], read by
//! [`crate::parse`]) to what a runner can trust: it resolves the defaults that depend on other
//! settings, checks every scenario-level setting, and builds each part (the plant and its
//! integrator, the reference, the sensor and actuator with their faults, the controller at
//! its node count), so that every error about the user's input is found here, before any
//! simulation, once, at its key path and (for TOML) its line and column. The parts are built
//! here rather than by the runner because their constructors are their checks
//! (`usm_plant::Simulator::new`, `ismc_nn::IsmcNnConfig::build`, ... return the error that
//! names the parameter): a plan holds only parts that were built, so a runner given one has
//! nothing left to refuse. [`Plan::trace_to`] adds where the run writes its traces, and the
//! one check that depends on it ([`MAX_TRACE_RECORDS`]).

mod bounds;
mod errors;
mod motion;
mod trace_size;

pub use bounds::{DIVERGENCE_FACTOR, DivergenceBounds};
pub use motion::{DEFAULT_BAND_FRACTION, Move};
pub use trace_size::{MAX_TRACE_RECORDS, TraceTargets, trace_records};

use std::path::Path;

use ismc_nn::{CompositeConfig, Pid};
use usm_plant::{
    Actuator, ActuatorFaultInjector, RandomStreams, Reference, Sensor, SensorFaultInjector,
    Simulator, Trajectory,
};

use crate::composite_section::{self, IsmcNnSection};
use crate::nodes::{ByNodes, Family};
use crate::nodes::{map_nodes, with_nodes};
use crate::parse::{ScenarioError, Source};
use crate::scenario::{ControllerKind, Scenario};
use crate::trace_settings::McapOptions;
use errors::{check_velocity, controller_error, plant_error};

/// [`ismc_nn::IsmcNn`] at each node count.
pub struct IsmcNns;

impl Family for IsmcNns {
    type At<const N: usize> = ismc_nn::IsmcNn<f64, N>;
}

/// [`ismc_nn::CompositeIsmcNn`] at each node count.
pub struct Composites;

impl Family for Composites {
    type At<const N: usize> = ismc_nn::CompositeIsmcNn<f64, N>;
}

/// A built controller of any kind, at the node count the scenario gives.
#[allow(
    clippy::large_enum_variant,
    reason = "one value per run, built once: its size costs nothing"
)]
#[derive(Clone, Debug)]
pub enum BuiltController {
    /// ISMC-NN (eq. (22) with eq. (20), (21), (25)), or ISMC: the same with `L = 0`.
    IsmcNn(ByNodes<IsmcNns>),
    /// ISMC-NN with the composite law of `[controller.ismc-nn.composite]`.
    Composite(Box<ByNodes<Composites>>),
    /// The PID baseline.
    Pid(Pid<f64>),
}

impl BuiltController {
    /// The composite law's settings, for ISMC-NN with the law.
    pub fn composite(&self) -> Option<&CompositeConfig<f64>> {
        match self {
            BuiltController::Composite(c) => {
                with_nodes!(c.as_ref(), c => c.composite().map(|law| law.config()))
            }
            BuiltController::IsmcNn(_) | BuiltController::Pid(_) => None,
        }
    }
}

/// Everything a run of one controller needs, checked and built ([`Plan::new`]).
#[derive(Debug)]
pub struct Plan {
    /// The controller that runs.
    pub kind: ControllerKind,
    /// It, built.
    pub controller: BuiltController,
    /// The MCAP writer's settings, from `[trace]`.
    pub mcap: McapOptions,
    /// The loop's sample time (s).
    pub ts: f64,
    /// The plant of eq. (1) with its friction, disturbance and integrator.
    pub sim: Simulator,
    /// The reference trajectory.
    pub reference: Trajectory,
    /// The sensor.
    pub sensor: Sensor,
    /// The actuator.
    pub actuator: Actuator,
    /// The sensor's injected faults.
    pub sensor_faults: SensorFaultInjector,
    /// The actuator's injected faults.
    pub actuator_faults: ActuatorFaultInjector,
    /// Controller samples: `k = 0..samples`, the last at the largest `k Ts <= duration`.
    pub samples: u64,
    /// A state beyond these ends the run as diverged.
    pub bounds: DivergenceBounds,
    /// The move the reference makes, if it is one.
    pub motion: Option<Move>,
    /// The scenario resolved for the controller that runs: what the trace stores.
    pub resolved: Scenario,
    /// Where the run writes its traces ([`Plan::trace_to`]); none by default.
    pub targets: TraceTargets,
}

/// The ISMC-NN settings of `section` for `kind`: ISMC's without the network (`L = 0`).
fn settings<const N: usize>(
    section: &IsmcNnSection<N>,
    kind: ControllerKind,
) -> ismc_nn::IsmcNnConfig<f64, N> {
    match kind {
        ControllerKind::Ismc => section.config.without_network(),
        ControllerKind::IsmcNn | ControllerKind::Pid => section.config,
    }
}

impl Plan {
    /// The plan with its trace written to `targets`, after checking its size: more than
    /// [`MAX_TRACE_RECORDS`] records is refused at `trace.every`, with its records, its
    /// estimated sizes and what to do; without a trace there is no limit.
    ///
    /// # Errors
    /// The trace's size, at `trace.every`.
    pub fn trace_to(
        mut self,
        source: &Source,
        targets: TraceTargets,
    ) -> Result<Self, ScenarioError> {
        trace_size::check(
            source,
            &self.resolved,
            self.kind,
            self.samples,
            self.ts,
            self.mcap.compression,
            &targets,
        )?;
        self.targets = targets;
        Ok(self)
    }

    /// Checks the scenario-level fields and builds every part of a run of `kind`, so that every
    /// error is found before any simulation. `kind` replaces the scenario's `controller.kind`
    /// before its defaults are resolved ([`Scenario::resolve`]), so that the defaults depending on
    /// the sample time are those of `kind`, and the scenario stored in the trace names the
    /// controller that ran. A relative CSV reference path is taken relative to `base_dir`.
    ///
    /// # Errors
    /// The first setting that cannot run, at its key path.
    pub fn new(
        scenario: &Scenario,
        source: &Source,
        kind: ControllerKind,
        base_dir: &Path,
    ) -> Result<Self, ScenarioError> {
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
                format!(
                    "is missing: controller {kind} needs its settings in [controller.{section}]"
                ),
            )
        };
        let (controller, ts) = match kind {
            ControllerKind::IsmcNn | ControllerKind::Ismc => {
                let section = scenario
                    .controller
                    .ismc_nn
                    .ok_or_else(|| missing("ismc-nn"))?;
                let built = map_nodes!(&section, s => settings(s, kind)
                .build()
                .map_err(|e| controller_error(source, "controller.ismc-nn", e))?);
                check_velocity(source, scenario, "controller.ismc-nn", &section.velocity())?;
                let ts = section.ts();
                // the composite law, for ISMC-NN only (ISMC's weights never move)
                let built = match section.composite() {
                    Some(composite) if kind == ControllerKind::IsmcNn => {
                        let law_error = |e| {
                            let note = composite_section::recommended_note(&composite, &e, ts);
                            let mut err =
                                controller_error(source, "controller.ismc-nn.composite", e);
                            err.message.push_str(&note.unwrap_or_default());
                            err
                        };
                        BuiltController::Composite(Box::new(map_nodes!(&section, s => {
                            composite_section::build(&s.config, &composite).map_err(law_error)?
                        })))
                    }
                    _ => BuiltController::IsmcNn(built),
                };
                (built, ts)
            }
            ControllerKind::Pid => {
                let config = scenario.controller.pid.ok_or_else(|| missing("pid"))?;
                let built = config
                    .build()
                    .map_err(|e| controller_error(source, "controller.pid", e))?;
                check_velocity(source, scenario, "controller.pid", &config.velocity)?;
                (BuiltController::Pid(built), config.ts)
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
        Ok(Self {
            kind,
            controller,
            mcap: mcap_options,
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
            targets: TraceTargets::default(),
        })
    }
}
