//! Why a run failed.

use usm_plant::SimError;
use usm_scenario::ControllerKind;
use usm_scenario::parse::ScenarioError;

use crate::trace::TraceError;

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario cannot be run (found before any simulation): only from [`super::Run::on`],
    /// which checks the scenario itself.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// A trace file could not be written.
    #[error("{0}")]
    Trace(#[from] TraceError),
    /// The simulation diverged or was fed a non-finite input.
    #[error("the simulation failed: {0}{advice}", advice = sim_advice(.0))]
    Sim(#[from] SimError),
    /// The closed loop diverged: the plant's position or velocity became non-finite or left the
    /// bounds of [`usm_scenario::plan::DivergenceBounds`]. The run stops at that sample and writes no trace.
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
