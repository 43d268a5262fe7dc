//! The loop of docs/design.md §2, over the parts of a [`usm_scenario::plan::Plan`].

use std::sync::atomic::{AtomicBool, Ordering};

use ismc_nn::{Measurement, Reference as Ref};
use usm_plant::{
    Actuator, ActuatorFaultInjector, Friction, Reference, Sensor, SensorFaultInjector, Simulator,
    Specialised, Trajectory,
};
use usm_scenario::ControllerKind;
use usm_scenario::map_nodes;
use usm_scenario::plan::{BuiltController, DivergenceBounds};

use super::error::RunError;
use super::progress::{PROGRESS_EVERY, Progress};
use super::step::{Running, Stepper};
use crate::faults::Faults;
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::trace::{Reported, StepRecord, TraceWriter};

/// Sample `k`'s time in ns (`k Ts`, rounded).
pub(super) fn time_ns(k: u64, ts: f64) -> u64 {
    (k as f64 * ts * 1e9).round() as u64
}

/// The sample loop's parts but the simulator, which [`Simulator::specialise`] hands it with
/// its friction model's own type.
pub(super) struct Loop<'a> {
    pub(super) controller: &'a BuiltController,
    pub(super) reference: &'a Trajectory,
    pub(super) sensor: &'a mut Sensor,
    pub(super) actuator: &'a mut Actuator,
    pub(super) sensor_faults: &'a mut SensorFaultInjector,
    pub(super) actuator_faults: &'a ActuatorFaultInjector,
    pub(super) ts: f64,
    pub(super) samples: u64,
    pub(super) metrics: MetricsAccumulator,
    /// The trace writer, if the run writes a trace.
    pub(super) trace: Option<&'a mut TraceWriter>,
    /// Keep every `every`-th sample in the trace.
    pub(super) every: u64,
    /// Records handed to the trace.
    pub(super) records: u64,
    pub(super) stop: &'a AtomicBool,
    /// A state beyond these ends the run as diverged.
    pub(super) bounds: DivergenceBounds,
    /// The controller that runs, for the divergence message.
    pub(super) kind: ControllerKind,
    /// Told how far the run has come, every [`PROGRESS_EVERY`] samples.
    pub(super) progress: &'a mut dyn Progress,
}

impl Specialised for Loop<'_> {
    /// The metrics and the number of trace records.
    type Output = Result<(Metrics, u64), RunError>;

    fn call<F: Friction>(mut self, mut sim: Simulator<F>) -> Self::Output {
        // The node count is matched at each step, inside `Stepper::step`: the loop is compiled
        // once per friction model and controller kind, each step for its own node count.
        let metrics = match self.controller {
            BuiltController::IsmcNn(c) => {
                self.drive(&mut sim, map_nodes!(c, c => Running::new(c)))?
            }
            BuiltController::Composite(c) => {
                self.drive(&mut sim, map_nodes!(c.as_ref(), c => Running::new(c)))?
            }
            BuiltController::Pid(c) => self.drive(&mut sim, Running::new(c))?,
        };
        Ok((metrics, self.records))
    }
}

impl Loop<'_> {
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
    fn drive<F: Friction, S: Stepper>(
        &mut self,
        sim: &mut Simulator<F>,
        mut controller: S,
    ) -> Result<Metrics, RunError> {
        // The composite law's values are in the trace with the law (`Reported::when`); da1,
        // da0, db0 with its model-error regressors, u_model with their compensation, rejected
        // with a residual_limit.
        let composite = matches!(self.controller, BuiltController::Composite(_));
        let law = self.controller.composite();
        let with = |option: fn(&ismc_nn::CompositeConfig<f64>) -> bool| law.is_some_and(option);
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
            let u_cmd = out.u;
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
            let flags = out.flags;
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
                let model_error = |i: usize| out.model_errors.map(|d| d[i]);
                let record = StepRecord {
                    t,
                    x_ref: r.x,
                    v_ref: r.v,
                    a_ref: r.a,
                    x: plant.x,
                    v: plant.v,
                    x_meas: received.map(|m| m.x),
                    v_est: Reported::new(out.velocity_estimate, missing),
                    e,
                    u,
                    u_cmd,
                    friction,
                    disturbance,
                    sigma1: Reported::new(out.sigma1, missing),
                    theta: Reported::new(out.theta, missing),
                    km: out.km,
                    w: out.weights,
                    f_nn: Reported::new(out.f_nn, missing),
                    lambda_min: Reported::when(composite, out.lambda_min, missing),
                    gate: Reported::when(composite, out.gate, missing),
                    zeta: Reported::when(composite, out.prediction_error, missing),
                    da1: Reported::when(model_errors, model_error(0), missing),
                    da0: Reported::when(model_errors, model_error(1), missing),
                    db0: Reported::when(model_errors, model_error(2), missing),
                    u_model: Reported::when(compensated, out.model_compensation, missing),
                    // 1 for an interval left out, 0 taken
                    rejected: Reported::when(
                        limited,
                        out.residual_rejected.map(|r| if r { 1.0 } else { 0.0 }),
                        missing,
                    ),
                    faults,
                };
                trace.push(time_ns(k, self.ts), record)?;
                self.records += 1;
            }
            if k + 1 == self.samples {
                last_w = out.weights.map(|w| w.as_slice().to_vec());
                last_km = out.km;
            }
        }
        Ok(self.metrics.finish(last_w, last_km))
    }
}
