//! The interface every controller here shares, so that one runner drives ISMC-NN, ISMC and PID.

use crate::real::Real;

/// The reference trajectory at one sample: `x_d`, `x_d'`, `x_d''`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference<T> {
    /// Desired position `x_d` (mm).
    pub x: T,
    /// Desired velocity `x_d'` (mm/s).
    pub v: T,
    /// Desired acceleration `x_d''` (mm/s^2).
    pub a: T,
}

/// What the sensors give at one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement<T> {
    /// Measured position `x` (mm).
    pub x: T,
    /// Measured velocity `x'` (mm/s), if the stage has a velocity sensor. A controller set to use
    /// the measured velocity treats `None` like a non-finite input.
    pub v: Option<T>,
}

impl<T> Measurement<T> {
    /// A measurement of position only (mm).
    pub fn position(x: T) -> Self {
        Self { x, v: None }
    }

    /// A measurement of position (mm) and velocity (mm/s).
    pub fn full(x: T, v: T) -> Self {
        Self { x, v: Some(v) }
    }
}

bitflags::bitflags! {
    /// What happened in one step, beyond the numbers.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
    pub struct Flags: u16 {
        /// The unlimited `u` was above `u_max` and was lowered to it.
        const SATURATED_HIGH = 1 << 0;
        /// The unlimited `u` was below `u_min` and was raised to it.
        const SATURATED_LOW = 1 << 1;
        /// Anti-windup: the error integral was not advanced, since that would have pushed `u`
        /// further into the limit.
        const INTEGRAL_HELD = 1 << 2;
        /// Anti-windup: `W` and `km` were not adapted, since that would have pushed `u` further
        /// into the limit.
        const ADAPTATION_HELD = 1 << 3;
        /// `|theta|` was inside the adaptation dead zone: `W` and `km` were not adapted.
        const DEAD_ZONE = 1 << 4;
        /// `|x_d'|` was below the rest threshold: `W` and `km` were not adapted.
        const AT_REST = 1 << 5;
        /// An input was NaN, infinite, or missing: the output is the fault action's safe value
        /// and the state is unchanged but for its count of missed samples.
        const FAULT_INPUT = 1 << 6;
        /// A computed value (the control or the next state) was not finite: the output is the
        /// fault action's safe value and the state is unchanged but for its count of missed samples.
        const FAULT_NUMERIC = 1 << 7;
    }
}

impl Flags {
    /// Whether this step output a safe value instead of the law's.
    pub fn is_fault(self) -> bool {
        self.intersects(Flags::FAULT_INPUT | Flags::FAULT_NUMERIC)
    }

    /// Whether the output was limited.
    pub fn is_saturated(self) -> bool {
        self.intersects(Flags::SATURATED_HIGH | Flags::SATURATED_LOW)
    }
}

/// What a step's output offers a trace: `u` always, the rest where the controller has it
/// (docs/design.md §5: a field that a controller does not have is omitted, not zero).
pub trait Telemetry<T> {
    /// The control `u` to apply over the next sample (V), inside the output limits.
    fn u(&self) -> T;
    /// What happened in this step.
    fn flags(&self) -> Flags;
    /// The velocity the controller estimated from position (mm/s), if it estimates one.
    fn velocity_estimate(&self) -> Option<T> {
        None
    }
    /// The sliding variable `sigma1` of eq. (8) (mm).
    fn sigma1(&self) -> Option<T> {
        None
    }
    /// The backstepping error `theta` (mm/s).
    fn theta(&self) -> Option<T> {
        None
    }
    /// The robust gain `km` used in this step (mm/s^2).
    fn km(&self) -> Option<T> {
        None
    }
    /// The network weights `W` used in this step (mm/s^2).
    fn weights(&self) -> Option<&[T]> {
        None
    }
    /// The network output `F_NN = W.Phi` of eq. (19) used in this step (mm/s^2), without sign.
    fn f_nn(&self) -> Option<T> {
        None
    }
    /// The composite law's `lambda_min(Q)` (s): how well the data excite every direction of `W`
    /// ([`crate::composite`]).
    fn lambda_min(&self) -> Option<T> {
        None
    }
    /// The composite law's excitation gate, in [0, 1].
    fn gate(&self) -> Option<T> {
        None
    }
    /// The composite law's prediction error `|zeta| = |Q W - r|` (mm/s).
    fn prediction_error(&self) -> Option<T> {
        None
    }
    /// The composite law's estimated errors of the nominal model, plant less model,
    /// `[da1 (1/s), da0 (1/s^2), db0 (mm/(V s^2))]`, with its model-error regressors on
    /// ([`crate::composite::model_error`]).
    fn model_errors(&self) -> Option<[T; 3]> {
        None
    }
    /// The composite law's model-error compensation: the correction added to the law's `u`
    /// before the limits (V) ([`crate::composite::model_error`], "Compensation").
    fn model_compensation(&self) -> Option<T> {
        None
    }
    /// The composite law's outlier test at this sample: `Some(true)` when the interval's
    /// prediction error `|s_k y_k - W_k.phi_k|` exceeded the law's `residual_limit` and the
    /// interval was left out of the memory, `Some(false)` when it was taken
    /// ([`crate::composite`], step 1). `None` without the law.
    fn residual_rejected(&self) -> Option<bool> {
        None
    }
}

/// A discrete controller at a fixed sample time: settings (`self`, validated once when built)
/// apart from state (`Self::State`), so one settings value can drive many axes and a reset is
/// [`Controller::reset`].
///
/// At sample `k` the caller measures, calls [`Controller::step`] with the reference at `t_k`, and
/// holds the returned `u` over `[t_k, t_k + Ts)` (zero-order hold, docs/design.md §2).
pub trait Controller<T: Real> {
    /// What the controller remembers between samples.
    type State: Clone;
    /// What a step returns: `u` and its parts.
    type Output: Telemetry<T>;

    /// The sample time `Ts` (s) the settings were built for.
    fn sample_time(&self) -> T;

    /// The state before the first sample.
    fn initial_state(&self) -> Self::State;

    /// Puts `state` back to [`Controller::initial_state`].
    fn reset(&self, state: &mut Self::State) {
        *state = self.initial_state();
    }

    /// One sample: the reference at `t_k`, the measurement at `t_k`, and the state; returns `u_k`.
    /// Never panics and never returns a non-finite `u`.
    fn step(
        &self,
        state: &mut Self::State,
        reference: &Reference<T>,
        measurement: &Measurement<T>,
    ) -> Self::Output;
}
