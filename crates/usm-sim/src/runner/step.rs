//! A controller and its state as the sample loop steps it ([`Stepper`]): the node count is
//! matched here, at each step, so that the loop around it is compiled once per friction model
//! and controller kind while each controller's own step is monomorphised for its node count.

use ismc_nn::{Controller, Measurement, Reference as Ref, Telemetry};
use usm_scenario::nodes::Nodes;
use usm_scenario::with_nodes;

use crate::trace::Weights;

/// What one step of a controller gave: `u` and every value of it a trace or the metrics read
/// ([`Telemetry`]), by value.
#[derive(Clone, Copy, Debug)]
pub(super) struct Step {
    pub(super) u: f64,
    pub(super) flags: ismc_nn::Flags,
    pub(super) velocity_estimate: Option<f64>,
    pub(super) sigma1: Option<f64>,
    pub(super) theta: Option<f64>,
    pub(super) km: Option<f64>,
    pub(super) weights: Option<Weights>,
    pub(super) f_nn: Option<f64>,
    pub(super) lambda_min: Option<f64>,
    pub(super) gate: Option<f64>,
    pub(super) prediction_error: Option<f64>,
    pub(super) model_errors: Option<[f64; 3]>,
    pub(super) model_compensation: Option<f64>,
    pub(super) residual_rejected: Option<bool>,
}

impl Step {
    #[inline]
    pub(super) fn of(out: &impl Telemetry<f64>) -> Self {
        Self {
            u: out.u(),
            flags: out.flags(),
            velocity_estimate: out.velocity_estimate(),
            sigma1: out.sigma1(),
            theta: out.theta(),
            km: out.km(),
            weights: out.weights().and_then(Weights::new),
            f_nn: out.f_nn(),
            lambda_min: out.lambda_min(),
            gate: out.gate(),
            prediction_error: out.prediction_error(),
            model_errors: out.model_errors(),
            model_compensation: out.model_compensation(),
            residual_rejected: out.residual_rejected(),
        }
    }
}

/// A controller with its state, as the sample loop steps it.
pub(super) trait Stepper {
    /// One sample: the reference and the measurement at `t_k`; returns what the step gave.
    fn step(&mut self, reference: &Ref<f64>, measurement: &Measurement<f64>) -> Step;
}

/// A controller of one type and node count, with its state.
pub(super) struct Running<'a, C: Controller<f64>> {
    controller: &'a C,
    state: C::State,
}

impl<'a, C: Controller<f64>> Running<'a, C> {
    pub(super) fn new(controller: &'a C) -> Self {
        Self {
            controller,
            state: controller.initial_state(),
        }
    }
}

impl<C: Controller<f64>> Stepper for Running<'_, C> {
    #[inline]
    fn step(&mut self, reference: &Ref<f64>, measurement: &Measurement<f64>) -> Step {
        Step::of(
            &self
                .controller
                .step(&mut self.state, reference, measurement),
        )
    }
}

impl<A, B, C, D, E, F, G, H> Stepper for Nodes<A, B, C, D, E, F, G, H>
where
    A: Stepper,
    B: Stepper,
    C: Stepper,
    D: Stepper,
    E: Stepper,
    F: Stepper,
    G: Stepper,
    H: Stepper,
{
    #[inline]
    fn step(&mut self, reference: &Ref<f64>, measurement: &Measurement<f64>) -> Step {
        with_nodes!(self, s => s.step(reference, measurement))
    }
}
