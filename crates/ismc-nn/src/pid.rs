//! The PID baseline: output limits, anti-windup, derivative of the measurement through a filter,
//! and an optional model feed-forward.

use crate::controller::{Controller, Flags, Measurement, Reference, Telemetry};
use crate::error::{ConfigError, Problem, check};
use crate::law::NominalModel;
use crate::limits::{Clamp, FaultAction};
use crate::real::{Real, all_finite, c, to_f64};
use crate::velocity::{
    Differentiator, DifferentiatorState, LowPass, VelocitySource, feedback_velocity,
};

/// Settings of the PID baseline.
///
/// With the error `e = x_d - x` (mm; the PID convention, so that positive gains drive a plant with
/// `b0 > 0` towards the reference):
///
/// ```text
/// u = kp e  +  I_k  +  kd (c x_d' - v)  +  u_ff
/// I_k  = I_(k-1) + ki Ts e_k                   (the integral is stored as its contribution in V,
///                                               so a gain change causes no jump)
/// u_ff = (x_d'' + a1 x_d' + a0 x_d) / b0       (with a feed-forward model; 0 without)
/// ```
///
/// `v` is the measured velocity (optionally through the [`LowPass`] of
/// `derivative_cutoff_hz`), or the derivative of the measured position through the filter of
/// [`Differentiator`]: a derivative of the measurement, so a reference step causes no kick.
/// The set-point weight `c` in [0, 1] adds the reference velocity (known exactly) to the
/// derivative term.
///
/// With the `serde` feature, a scenario file must give `kp`, `ki`, `kd` and
/// `derivative_setpoint_weight` (none of them defaults to 0, which would quietly drop a term of
/// the loop); a scenario runner may fill them from a preset such as
/// [`PidConfig::pole_placement`] on the paper's model.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "schema",
    schemars(bound = "T: Real + schemars::JsonSchema + serde::Serialize")
)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        deny_unknown_fields,
        bound(
            serialize = "T: Real + serde::Serialize",
            deserialize = "T: Real + serde::Deserialize<'de>"
        )
    )
)]
pub struct PidConfig<T> {
    /// Sample time `Ts` (s), > 0. Default 1e-4.
    #[cfg_attr(feature = "serde", serde(default = "crate::serde_defaults::ts"))]
    #[cfg_attr(
        feature = "schema",
        schemars(default = "crate::serde_defaults::ts::<T>")
    )]
    pub ts: T,
    /// Proportional gain `kp` (V/mm), >= 0.
    pub kp: T,
    /// Integral gain `ki` (V/(mm s)), >= 0 (0: no integral action). Required in a scenario
    /// file.
    pub ki: T,
    /// Derivative gain `kd` (V s/mm), >= 0 (0: no derivative action). Required in a scenario
    /// file.
    pub kd: T,
    /// Set-point weight `c` of the reference velocity in the derivative term (dimensionless),
    /// in [0, 1]: 1 puts the derivative on the error `x_d' - v` (what pole placement on the
    /// error assumes, and what every shipped PID uses), 0 on the measurement alone (no reaction
    /// to the reference's speed). Required in a scenario file; [`PidConfig::new`] sets 0.
    pub derivative_setpoint_weight: T,
    /// Where the derivative term's velocity comes from. Default: measured.
    #[cfg_attr(feature = "serde", serde(default))]
    pub velocity: VelocitySource<T>,
    /// Cutoff (Hz) of the first-order [`LowPass`] on a measured velocity before the derivative
    /// term, in (0, 1/(2 Ts)). Only with `velocity = "measured"`: an estimated velocity is
    /// filtered by its estimator already. Default none (the measured velocity as it is).
    #[cfg_attr(feature = "serde", serde(default))]
    pub derivative_cutoff_hz: Option<T>,
    /// Bound on the integral's contribution `|I| <= integral_limit` (V), > 0. Default none (no
    /// bound).
    #[cfg_attr(feature = "serde", serde(default))]
    pub integral_limit: Option<T>,
    /// Nominal model for the feed-forward `u_ff`. Default none (no feed-forward).
    #[cfg_attr(feature = "serde", serde(default))]
    pub feedforward: Option<NominalModel<T>>,
    /// Lower output limit `u_min` (V). Default none.
    #[cfg_attr(feature = "serde", serde(default))]
    pub u_min: Option<T>,
    /// Upper output limit `u_max` (V), > `u_min`. Default none.
    #[cfg_attr(feature = "serde", serde(default))]
    pub u_max: Option<T>,
    /// What a step outputs on a non-finite input. Default: zero.
    #[cfg_attr(feature = "serde", serde(default))]
    pub fault: FaultAction,
}

impl<T: Real> PidConfig<T> {
    /// A PID with gains `kp` (V/mm), `ki` (V/(mm s)), `kd` (V s/mm) at `Ts = 1e-4` s, measured
    /// velocity, no limits, no feed-forward.
    pub fn new(kp: T, ki: T, kd: T) -> Self {
        Self {
            ts: c(1e-4),
            kp,
            ki,
            kd,
            derivative_setpoint_weight: T::zero(),
            velocity: VelocitySource::Measured,
            derivative_cutoff_hz: None,
            integral_limit: None,
            feedforward: None,
            u_min: None,
            u_max: None,
            fault: FaultAction::Zero,
        }
    }

    /// The PID that places the three closed-loop poles at `s = -p` (rad/s) on the nominal
    /// plant `b0 / (s^2 + a1 s + a0)` of eq. (1), with the derivative on the error
    /// (`derivative_setpoint_weight = 1`, measured velocity): the loop's characteristic
    /// polynomial `s^3 + (a1 + b0 kd) s^2 + (a0 + b0 kp) s + b0 ki` equals `(s + p)^3` for
    ///
    /// ```text
    /// kd = (3 p - a1) / b0   (V s/mm),   kp = (3 p^2 - a0) / b0   (V/mm),   ki = p^3 / b0   (V/(mm s))
    /// ```
    ///
    /// at `Ts = 1e-4` s, no limits, no feed-forward. On the paper's model (26) with
    /// `p = 500` rad/s this is `configs/paper-pid.toml`'s PID (which rounds the gains to five
    /// digits). A gain comes out negative when `p` is too slow for the plant (`3 p < a1` or
    /// `3 p^2 < a0`), and [`PidConfig::build`] then refuses it.
    pub fn pole_placement(model: NominalModel<T>, p: T) -> Self {
        let three: T = c(3.0);
        let mut config = Self::new(
            (three * p * p - model.a0) / model.b0,
            p * p * p / model.b0,
            (three * p - model.a1) / model.b0,
        );
        config.derivative_setpoint_weight = T::one();
        config
    }

    /// Validates every parameter.
    ///
    /// # Errors
    /// A [`ConfigError`] naming the first parameter that is not finite or out of range.
    pub fn build(&self) -> Result<Pid<T>, ConfigError> {
        let ts = check::positive("ts", self.ts)?;
        check::non_negative("kp", self.kp)?;
        check::non_negative("ki", self.ki)?;
        check::non_negative("kd", self.kd)?;
        let weight = check::finite(
            "derivative_setpoint_weight",
            self.derivative_setpoint_weight,
        )?;
        if weight < T::zero() || weight > T::one() {
            return Err(ConfigError::new(
                "derivative_setpoint_weight",
                to_f64(weight),
                Problem::OutOfRange { lo: 0.0, hi: 1.0 },
            ));
        }
        let integral_limit = match self.integral_limit {
            Some(limit) => check::positive("integral_limit", limit)?,
            None => c(f64::INFINITY),
        };
        let feedforward = match self.feedforward {
            Some(model) => {
                model.validate()?;
                Some((model, T::one() / model.b0))
            }
            None => None,
        };
        let differentiator = self.velocity.differentiator(ts)?;
        let derivative_filter = match (self.derivative_cutoff_hz, &differentiator) {
            (None, _) => None,
            (Some(f), None) => Some(LowPass::new("derivative_cutoff_hz", f, ts)?),
            (Some(f), Some(_)) => {
                return Err(ConfigError::new(
                    "derivative_cutoff_hz",
                    to_f64(f),
                    Problem::Excludes {
                        other: "velocity = estimated",
                    },
                ));
            }
        };
        Ok(Pid {
            config: *self,
            ki_ts: self.ki * ts,
            integral_limit,
            feedforward,
            differentiator,
            derivative_filter,
            clamp: Clamp::new(self.u_min, self.u_max)?,
        })
    }
}

/// The PID baseline, built from [`PidConfig`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pid<T> {
    config: PidConfig<T>,
    /// `ki Ts` (V/mm).
    ki_ts: T,
    /// `|I| <= integral_limit` (V), infinite when none.
    integral_limit: T,
    /// The feed-forward model and its `1 / b0`.
    feedforward: Option<(NominalModel<T>, T)>,
    differentiator: Option<Differentiator<T>>,
    derivative_filter: Option<LowPass<T>>,
    clamp: Clamp<T>,
}

/// What [`Pid`] remembers between samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidState<T> {
    /// The integral's contribution `I` to `u` (V).
    pub integral: T,
    /// The velocity estimator's memory (used only when the velocity is estimated).
    pub velocity: DifferentiatorState<T>,
    /// The low-pass's last output on the measured velocity (mm/s; used only with
    /// `derivative_cutoff_hz`).
    pub v_filtered: Option<T>,
    /// The last good output (V), for [`FaultAction::Hold`].
    pub u_prev: T,
    /// Faulted samples since the last good one: the next good sample integrates and
    /// differentiates over `missed + 1` sample times.
    pub missed: u32,
}

/// One step of [`Pid`]: `u` and its parts (V). On a fault the parts are zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidOutput<T> {
    /// The control to apply over `[t_k, t_k + Ts)` (V), inside the limits. Always finite.
    pub u: T,
    /// The sum of the parts before the limits (V).
    pub u_unlimited: T,
    /// Proportional part `kp e` (V).
    pub p: T,
    /// Integral part `I_k` (V).
    pub i: T,
    /// Derivative part `kd (c x_d' - v)` (V).
    pub d: T,
    /// Feed-forward part `u_ff` (V).
    pub ff: T,
    /// The velocity used by the derivative term (mm/s).
    pub v: T,
    /// Whether `v` was estimated from position.
    pub v_estimated: bool,
    /// What happened.
    pub flags: Flags,
}

impl<T: Real> Pid<T> {
    /// The settings this controller was built from.
    pub fn config(&self) -> &PidConfig<T> {
        &self.config
    }

    fn fault(&self, state: &mut PidState<T>, flag: Flags) -> PidOutput<T> {
        state.missed = state.missed.saturating_add(1);
        let u = self.config.fault.output(state.u_prev, &self.clamp);
        PidOutput {
            u,
            u_unlimited: u,
            p: T::zero(),
            i: T::zero(),
            d: T::zero(),
            ff: T::zero(),
            v: T::zero(),
            v_estimated: self.differentiator.is_some(),
            flags: flag,
        }
    }
}

impl<T: Real> Controller<T> for Pid<T> {
    type State = PidState<T>;
    type Output = PidOutput<T>;

    fn sample_time(&self) -> T {
        self.config.ts
    }

    fn initial_state(&self) -> PidState<T> {
        PidState::default()
    }

    fn step(
        &self,
        state: &mut PidState<T>,
        reference: &Reference<T>,
        measurement: &Measurement<T>,
    ) -> PidOutput<T> {
        let r = reference;
        let x = measurement.x;
        if !all_finite(&[r.x, r.v, r.a, x]) {
            return self.fault(state, Flags::FAULT_INPUT);
        }
        let mut velocity_state = state.velocity;
        let mut v_filtered = state.v_filtered;
        let Some(v) = feedback_velocity(
            self.differentiator.as_ref(),
            &mut velocity_state,
            x,
            measurement.v,
            state.missed.saturating_add(1),
        ) else {
            return self.fault(state, Flags::FAULT_INPUT);
        };
        // The low-pass exists only for a measured velocity (build refuses it with an estimator).
        let v = match &self.derivative_filter {
            Some(lp) => lp.update(&mut v_filtered, v),
            None => v,
        };
        let cfg = &self.config;
        // e = x_d - x;  u = kp e + I + kd (c x_d' - v) + u_ff
        let e = r.x - x;
        let p = cfg.kp * e;
        let d = cfg.kd * (cfg.derivative_setpoint_weight * r.v - v);
        let ff = match &self.feedforward {
            // u_ff = (x_d'' + a1 x_d' + a0 x_d) / b0
            Some((m, inv_b0)) => (r.a + m.a1 * r.v + m.a0 * r.x) * *inv_b0,
            None => T::zero(),
        };
        // I_k = I_(k-1) + n ki Ts e_k (n = 1 + missed samples), bounded by the integral limit
        let di = self.ki_ts * c::<T>(f64::from(state.missed) + 1.0) * e;
        let limit = self.integral_limit;
        let mut i = (state.integral + di).clamp(-limit, limit);
        let mut u_unlimited = p + i + d + ff;
        let (mut u, mut saturation) = self.clamp.apply(u_unlimited);
        let mut flags = Flags::empty();
        // Anti-windup: the integral moves u in the direction of di.
        if Clamp::pushes_out(saturation, di) {
            i = state.integral;
            u_unlimited = p + i + d + ff;
            (u, saturation) = self.clamp.apply(u_unlimited);
            flags |= Flags::INTEGRAL_HELD;
        }
        flags |= saturation.flags();
        if !(u_unlimited.is_finite() && velocity_state.v.is_finite()) {
            return self.fault(state, Flags::FAULT_NUMERIC);
        }
        *state = PidState {
            integral: i,
            velocity: velocity_state,
            v_filtered,
            u_prev: u,
            missed: 0,
        };
        PidOutput {
            u,
            u_unlimited,
            p,
            i,
            d,
            ff,
            v,
            v_estimated: self.differentiator.is_some(),
            flags,
        }
    }
}

impl<T: Real> Telemetry<T> for PidOutput<T> {
    fn u(&self) -> T {
        self.u
    }
    fn flags(&self) -> Flags {
        self.flags
    }
    fn velocity_estimate(&self) -> Option<T> {
        self.v_estimated.then_some(self.v)
    }
}
