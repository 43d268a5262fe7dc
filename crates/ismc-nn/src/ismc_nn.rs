//! The ISMC-NN controller: eq. (8)-(12) and (22) with the adaptive laws (20), (21), (25), made
//! discrete and practical as docs/design.md §2 says.

use nalgebra::SVector;

use crate::adaptation::{Adaptation, AdaptationSettings};
use crate::basis::JumpBasis;
use crate::controller::{Controller, Flags, Measurement, Reference, Telemetry};
use crate::error::{ConfigError, Problem, check};
use crate::law::{BacksteppingLaw, LawTerms, NominalModel};
use crate::limits::{Clamp, FaultAction};
use crate::real::{Real, all_finite, c, sat, sign};
use crate::sliding::{SlidingVariables, SurfaceGains};
use crate::velocity::{
    Differentiator, DifferentiatorState, FrictionVelocity, VelocitySource, feedback_velocity,
};

/// Settings of the ISMC-NN controller with `N` network nodes, as a user writes them: physical
/// gains in their units. [`IsmcNnConfig::build`] validates them once and precomputes what the
/// step uses.
///
/// Every practical extension of docs/design.md §2 is off or neutral by default, so that the defaults
/// reproduce the paper's law. With the `serde` feature the struct deserializes from a scenario's
/// `[controller]` table; unknown keys are rejected, and every field but `k1, k2, xi1, xi2, l,
/// gamma` has a default.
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
pub struct IsmcNnConfig<T, const N: usize> {
    /// Sample time `Ts` (s), > 0. Default 1e-4.
    #[cfg_attr(feature = "serde", serde(default = "crate::serde_defaults::ts"))]
    #[cfg_attr(
        feature = "schema",
        schemars(default = "crate::serde_defaults::ts::<T>")
    )]
    pub ts: T,
    /// `k1` of eq. (8) (dimensionless), > 0. Paper: 10.
    pub k1: T,
    /// `k2` of eq. (8) (1/s), > 0. Paper: 2000.
    pub k2: T,
    /// `xi1` of eq. (12) (1/s), > 0. Paper: 800.
    pub xi1: T,
    /// `xi2` of eq. (22) (1/s), > 0. Paper: 700.
    pub xi2: T,
    /// The controller's nominal model `a1, a0, b0` of eq. (1). Required by [`IsmcNnConfig::build`];
    /// a scenario runner fills in the plant's when a file leaves it out.
    #[cfg_attr(feature = "serde", serde(default))]
    pub model: Option<NominalModel<T>>,
    /// Velocity scale `v_s` of the jump basis, eq. (3) (mm/s), > 0. Default 1 (the paper).
    #[cfg_attr(feature = "serde", serde(default = "crate::serde_defaults::one"))]
    #[cfg_attr(
        feature = "schema",
        schemars(default = "crate::serde_defaults::one::<T>")
    )]
    pub v_s: T,
    /// Adaptation rates `L = diag(l_1..l_N)` of eq. (20) (1/s^2: `W` in mm/s^2 per `theta` in
    /// mm/s, per second), each >= 0.
    /// Paper: `[100, 200, 200]`; all zero gives the ISMC baseline.
    #[cfg_attr(
        feature = "serde",
        serde(deserialize_with = "crate::serde_defaults::vector")
    )]
    #[cfg_attr(
        feature = "schema",
        schemars(schema_with = "crate::serde_defaults::per_node_schema")
    )]
    pub l: SVector<T, N>,
    /// Leakage `Lambda = diag(lambda_1..lambda_N)` of eq. (25) (1/s), each >= 0 with
    /// `ts * lambda_i <= 1`. Default 0 (eq. (20)).
    #[cfg_attr(
        feature = "serde",
        serde(
            default = "crate::serde_defaults::zeros",
            deserialize_with = "crate::serde_defaults::vector"
        )
    )]
    #[cfg_attr(
        feature = "schema",
        schemars(default = "crate::serde_defaults::zeros::<T, N>")
    )]
    #[cfg_attr(
        feature = "schema",
        schemars(schema_with = "crate::serde_defaults::per_node_schema")
    )]
    pub lambda: SVector<T, N>,
    /// Adaptation rate `gamma` of the robust gain, eq. (21) (1/s^2: `km` in mm/s^2 per `theta`
    /// in mm/s, per second), > 0. Paper: 0.1.
    pub gamma: T,
    /// Initial weights `W(0)` (mm/s^2). Default 0 (the paper).
    #[cfg_attr(
        feature = "serde",
        serde(
            default = "crate::serde_defaults::zeros",
            deserialize_with = "crate::serde_defaults::vector"
        )
    )]
    #[cfg_attr(
        feature = "schema",
        schemars(default = "crate::serde_defaults::zeros::<T, N>")
    )]
    #[cfg_attr(
        feature = "schema",
        schemars(schema_with = "crate::serde_defaults::per_node_schema")
    )]
    pub w0: SVector<T, N>,
    /// Initial robust gain `km(0)` (mm/s^2), >= 0. Default 0 (the paper).
    #[cfg_attr(feature = "serde", serde(default = "crate::serde_defaults::zero"))]
    #[cfg_attr(
        feature = "schema",
        schemars(default = "crate::serde_defaults::zero::<T>")
    )]
    pub km0: T,
    /// Upper bound of the projection of `km` onto `[0, km_max]` (mm/s^2), > 0. Default none:
    /// eq. (21) only ever grows, so a real loop wants a bound.
    #[cfg_attr(feature = "serde", serde(default))]
    pub km_max: Option<T>,
    /// Leakage of `km`: `km' = gamma |theta| - km_leak km` (1/s), >= 0 with `ts * km_leak <= 1`.
    /// Default 0 (eq. (21)).
    #[cfg_attr(feature = "serde", serde(default = "crate::serde_defaults::zero"))]
    #[cfg_attr(
        feature = "schema",
        schemars(default = "crate::serde_defaults::zero::<T>")
    )]
    pub km_leak: T,
    /// Boundary layer width `phi` (mm/s): the robust term uses `sat(theta / phi)` in place of
    /// `sign(theta)`, against chattering. Default none (`sign`, the paper).
    #[cfg_attr(feature = "serde", serde(default))]
    pub boundary_layer: Option<T>,
    /// Dead zone on adaptation (mm/s), >= 0: while `|theta| < dead_zone`, neither `W` nor `km`
    /// adapts (without it `km` grows steadily on sensor noise). Default 0 (off).
    #[cfg_attr(feature = "serde", serde(default = "crate::serde_defaults::zero"))]
    #[cfg_attr(
        feature = "schema",
        schemars(default = "crate::serde_defaults::zero::<T>")
    )]
    pub dead_zone: T,
    /// Rest threshold (mm/s), >= 0: while `|x_d'| < rest_velocity`, neither `W` nor `km` adapts
    /// (every adaptive law here drifts at standstill). Default 0 (off).
    #[cfg_attr(feature = "serde", serde(default = "crate::serde_defaults::zero"))]
    #[cfg_attr(
        feature = "schema",
        schemars(default = "crate::serde_defaults::zero::<T>")
    )]
    pub rest_velocity: T,
    /// Lower output limit `u_min` (V). Default none.
    #[cfg_attr(feature = "serde", serde(default))]
    pub u_min: Option<T>,
    /// Upper output limit `u_max` (V), > `u_min`. Default none.
    #[cfg_attr(feature = "serde", serde(default))]
    pub u_max: Option<T>,
    /// Where the feedback velocity comes from. Default: measured.
    #[cfg_attr(feature = "serde", serde(default))]
    pub velocity: VelocitySource<T>,
    /// Which velocity feeds the friction compensation and eq. (20). Default: feedback.
    #[cfg_attr(feature = "serde", serde(default))]
    pub friction_velocity: FrictionVelocity,
    /// What a step outputs on a non-finite input. Default: zero.
    #[cfg_attr(feature = "serde", serde(default))]
    pub fault: FaultAction,
}

impl<T: Real, const N: usize> IsmcNnConfig<T, N> {
    /// Settings with these gains, nominal model, adaptation rates `l` and `gamma`, sample time
    /// 1e-4 s, and every practical extension off.
    pub fn new(gains: SurfaceGains<T>, model: NominalModel<T>, l: SVector<T, N>, gamma: T) -> Self {
        Self {
            ts: c(1e-4),
            k1: gains.k1,
            k2: gains.k2,
            xi1: gains.xi1,
            xi2: gains.xi2,
            model: Some(model),
            v_s: T::one(),
            l,
            lambda: SVector::zeros(),
            gamma,
            w0: SVector::zeros(),
            km0: T::zero(),
            km_max: None,
            km_leak: T::zero(),
            boundary_layer: None,
            dead_zone: T::zero(),
            rest_velocity: T::zero(),
            u_min: None,
            u_max: None,
            velocity: VelocitySource::Measured,
            friction_velocity: FrictionVelocity::Feedback,
            fault: FaultAction::Zero,
        }
    }

    /// The ISMC baseline of the paper (IV-B): the same settings with the network off
    /// (`L = 0`, `Lambda = 0`, `W(0) = 0`).
    pub fn without_network(mut self) -> Self {
        self.l = SVector::zeros();
        self.lambda = SVector::zeros();
        self.w0 = SVector::zeros();
        self
    }

    /// The surface gains `k1, k2, xi1, xi2`.
    pub fn gains(&self) -> SurfaceGains<T> {
        SurfaceGains {
            k1: self.k1,
            k2: self.k2,
            xi1: self.xi1,
            xi2: self.xi2,
        }
    }

    /// Validates every parameter and precomputes the step's coefficients.
    ///
    /// # Errors
    /// A [`ConfigError`] naming the first parameter that is missing, not finite, or out of range.
    pub fn build(&self) -> Result<IsmcNn<T, N>, ConfigError> {
        let ts = check::positive("ts", self.ts)?;
        let model = self
            .model
            .ok_or(ConfigError::new("model", f64::NAN, Problem::Missing))?;
        let law = BacksteppingLaw::new(self.gains(), model)?;
        let basis = JumpBasis::new(self.v_s)?;
        let adaptation = Adaptation::new(
            &AdaptationSettings {
                l: self.l,
                lambda: self.lambda,
                w0: self.w0,
                gamma: self.gamma,
                km_leak: self.km_leak,
                km0: self.km0,
                km_max: self.km_max,
            },
            ts,
        )?;
        let boundary_inv_phi = match self.boundary_layer {
            Some(phi) => Some(T::one() / check::positive("boundary_layer", phi)?),
            None => None,
        };
        let dead_zone = check::non_negative("dead_zone", self.dead_zone)?;
        let rest_velocity = check::non_negative("rest_velocity", self.rest_velocity)?;
        let clamp = Clamp::new(self.u_min, self.u_max)?;
        let differentiator = self.velocity.differentiator(ts)?;
        Ok(IsmcNn {
            config: *self,
            law,
            basis,
            adaptation,
            boundary_inv_phi,
            dead_zone,
            rest_velocity,
            clamp,
            differentiator,
            half_ts: ts * c(0.5),
            input_sign: law.input_sign(),
            network: self.l.iter().chain(self.w0.iter()).any(|x| *x != T::zero()),
        })
    }
}

impl<T: Real> IsmcNnConfig<T, 3> {
    /// The paper's controller (IV-B): gains `k1 = 10, k2 = 2000, xi1 = 800, xi2 = 700`, model
    /// (26), `L = diag(100, 200, 200)`, `gamma = 0.1`, `W(0) = 0`, `km(0) = 0`, `Ts = 1e-4` s.
    pub fn paper() -> Self {
        Self::new(
            SurfaceGains::paper(),
            NominalModel::paper(),
            SVector::from([c(100.0), c(200.0), c(200.0)]),
            c(0.1),
        )
    }
}

/// The ISMC-NN controller, built from [`IsmcNnConfig`]: immutable settings; the state lives in
/// [`IsmcNnState`].
///
/// At sample `k` (docs/design.md §2), with `e_k = x_k - x_d(t_k)`:
///
/// ```text
/// z_k     = z_(k-1) + Ts (e_(k-1) + e_k) / 2              trapezoid, z_0 = 0
/// u_k     = eq. (22) from x_k, v_k, z_k, W_k, km_k and the reference at t_k, limited
/// W_(k+1) = W_k + Ts (L Phi sign(v) theta - Lambda W_k)    eq. (20), (25), explicit Euler
/// km_(k+1)= proj_[0, km_max](km_k + Ts (gamma |theta| - km_leak km_k))   eq. (21)
/// ```
///
/// Anti-windup: when `u` is limited, neither the integral nor the adaptation moves in the
/// direction that would push `u` further past the limit (conditional integration).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsmcNn<T, const N: usize> {
    config: IsmcNnConfig<T, N>,
    law: BacksteppingLaw<T>,
    basis: JumpBasis<T>,
    adaptation: Adaptation<T, N>,
    /// `1 / phi` of the boundary layer (s/mm), if any.
    boundary_inv_phi: Option<T>,
    dead_zone: T,
    rest_velocity: T,
    clamp: Clamp<T>,
    differentiator: Option<Differentiator<T>>,
    /// `Ts / 2` (s).
    half_ts: T,
    /// `sign(b0)`: the sign of `-du/dz`, `-du/dW_i` and `-du/dkm` (for `theta > 0`).
    input_sign: T,
    /// Whether the network can be non-zero (`L != 0` or `W(0) != 0`); false for ISMC.
    network: bool,
}

/// What [`IsmcNn`] remembers between samples. Plain data: it can be inspected, saved (e.g. the
/// learned weights, across power cycles) and restored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsmcNnState<T, const N: usize> {
    /// The error integral `z = ∫e dt` up to the last sample (mm s).
    pub z: T,
    /// The error at the last sample (mm).
    pub e_prev: T,
    /// The network weights `W` the next step uses (mm/s^2).
    pub w: SVector<T, N>,
    /// The robust gain `km` the next step uses (mm/s^2).
    pub km: T,
    /// The velocity estimator's memory (used only when the velocity is estimated).
    pub velocity: DifferentiatorState<T>,
    /// The last good output (V), for [`FaultAction::Hold`].
    pub u_prev: T,
    /// Whether a sample has been taken (the first sample starts the integral at 0).
    pub started: bool,
    /// Faulted samples since the last good one: the next good sample integrates and
    /// differentiates over `missed + 1` sample times.
    pub missed: u32,
}

/// One step of [`IsmcNn`]: `u` and everything it was made of at this sample.
///
/// On a fault (see [`Flags::is_fault`]) `u` is the safe output, `terms`, `sliding`, `e`, `e_dot`,
/// `v` and `f_nn` are zero, and `w`, `km` are the unchanged state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsmcNnOutput<T, const N: usize> {
    /// The control to apply over `[t_k, t_k + Ts)` (V), inside the limits. Always finite.
    pub u: T,
    /// The law's `u` before the limits (V).
    pub u_unlimited: T,
    /// The parts of `u_unlimited` (V).
    pub terms: LawTerms<T>,
    /// Tracking error `e = x - x_d` of eq. (7) (mm).
    pub e: T,
    /// Its rate `e' = v - x_d'` (mm/s).
    pub e_dot: T,
    /// The feedback velocity used: measured or estimated (mm/s).
    pub v: T,
    /// Whether `v` was estimated from position.
    pub v_estimated: bool,
    /// The sliding variables of eq. (8)-(12).
    pub sliding: SlidingVariables<T>,
    /// The robust gain `km_k` used (mm/s^2).
    pub km: T,
    /// The weights `W_k` used (mm/s^2).
    pub w: SVector<T, N>,
    /// The network output `F_NN = W_k . Phi` (mm/s^2), without sign.
    pub f_nn: T,
    /// Whether the network is part of this controller (false for the ISMC baseline, whose
    /// telemetry then omits `w` and `f_nn`).
    pub network: bool,
    /// What happened.
    pub flags: Flags,
}

impl<T: Real, const N: usize> IsmcNn<T, N> {
    /// The settings this controller was built from.
    pub fn config(&self) -> &IsmcNnConfig<T, N> {
        &self.config
    }

    /// The jump basis of eq. (3).
    pub fn basis(&self) -> &JumpBasis<T> {
        &self.basis
    }

    /// The control law of eq. (22).
    pub fn law(&self) -> &BacksteppingLaw<T> {
        &self.law
    }

    /// `sign(theta)`, or `sat(theta / phi)` inside a boundary layer.
    #[inline]
    fn switching(&self, theta: T) -> T {
        match self.boundary_inv_phi {
            Some(inv_phi) => sat(theta * inv_phi),
            None => sign(theta),
        }
    }

    /// The safe output on a fault: the state is left as it was but for the count of missed
    /// samples.
    pub(crate) fn fault(&self, state: &mut IsmcNnState<T, N>, flag: Flags) -> IsmcNnOutput<T, N> {
        state.missed = state.missed.saturating_add(1);
        let u = self.config.fault.output(state.u_prev, &self.clamp);
        IsmcNnOutput {
            u,
            u_unlimited: u,
            terms: LawTerms::default(),
            e: T::zero(),
            e_dot: T::zero(),
            v: T::zero(),
            v_estimated: self.differentiator.is_some(),
            sliding: SlidingVariables::default(),
            km: state.km,
            w: state.w,
            f_nn: T::zero(),
            network: self.network,
            flags: flag,
        }
    }
}

impl<T: Real, const N: usize> Controller<T> for IsmcNn<T, N> {
    type State = IsmcNnState<T, N>;
    type Output = IsmcNnOutput<T, N>;

    fn sample_time(&self) -> T {
        self.config.ts
    }

    fn initial_state(&self) -> IsmcNnState<T, N> {
        IsmcNnState {
            z: T::zero(),
            e_prev: T::zero(),
            w: self.config.w0,
            km: self.config.km0,
            velocity: DifferentiatorState::default(),
            u_prev: T::zero(),
            started: false,
            missed: 0,
        }
    }

    fn step(
        &self,
        state: &mut IsmcNnState<T, N>,
        reference: &Reference<T>,
        measurement: &Measurement<T>,
    ) -> IsmcNnOutput<T, N> {
        let r = reference;
        let x = measurement.x;
        if !all_finite(&[r.x, r.v, r.a, x]) {
            return self.fault(state, Flags::FAULT_INPUT);
        }
        let mut velocity_state = state.velocity;
        let Some(v) = feedback_velocity(
            self.differentiator.as_ref(),
            &mut velocity_state,
            x,
            measurement.v,
            state.missed.saturating_add(1),
        ) else {
            return self.fault(state, Flags::FAULT_INPUT);
        };

        // The network first, eq. (3), (19), on the velocity chosen for the friction
        // compensation: its exp is a call, across which every live value would be spilled.
        let v_f = match self.config.friction_velocity {
            FrictionVelocity::Feedback => v,
            FrictionVelocity::Reference => r.v,
        };
        let phi = self.basis.eval::<N>(v_f);
        let sign_v = sign(v_f);
        let f_nn = state.w.dot(&phi);
        let compensation = f_nn * sign_v;

        // e = x - x_d (7);  z_k = z_(k-1) + n Ts (e_(k-1) + e_k) / 2, n = 1 + missed samples
        let e = x - r.x;
        let e_dot = v - r.v;
        let dz = if !state.started {
            T::zero()
        } else if state.missed == 0 {
            // n = 1 (Ts / 2 * 1 is Ts / 2 exactly): no integer conversion in the common case
            self.half_ts * (state.e_prev + e)
        } else {
            let n: T = c(f64::from(state.missed) + 1.0);
            self.half_ts * n * (state.e_prev + e)
        };

        let evaluate = |z: T| {
            let sliding = SlidingVariables::new(self.law.gains(), e, e_dot, z);
            let robust = state.km * self.switching(sliding.theta);
            let terms = self
                .law
                .terms(x, v, r.a, e_dot, compensation, robust, &sliding);
            (sliding, terms)
        };

        let mut z = state.z + dz;
        let (mut sliding, mut terms) = evaluate(z);
        let (mut u, mut saturation) = self.clamp.apply(terms.total());
        let mut flags = Flags::empty();
        // Anti-windup: du/dz = -sign(b0) * (positive), so dz moves u in direction -sign(b0) dz.
        if Clamp::pushes_out(saturation, -self.input_sign * dz) {
            z = state.z;
            (sliding, terms) = evaluate(z);
            (u, saturation) = self.clamp.apply(terms.total());
            flags |= Flags::INTEGRAL_HELD;
        }
        flags |= saturation.flags();

        // Adaptation, eq. (20), (21), (25): W and km move u in direction -sign(b0 theta).
        let theta = sliding.theta;
        let (w_next, km_next) = if theta.abs() < self.dead_zone {
            flags |= Flags::DEAD_ZONE;
            (state.w, state.km)
        } else if r.v.abs() < self.rest_velocity {
            flags |= Flags::AT_REST;
            (state.w, state.km)
        } else if Clamp::pushes_out(saturation, -self.input_sign * theta) {
            flags |= Flags::ADAPTATION_HELD;
            (state.w, state.km)
        } else {
            self.adaptation
                .advance(&state.w, state.km, &phi, sign_v, theta)
        };

        let u_unlimited = terms.total();
        if !(all_finite(&[u_unlimited, z, km_next, velocity_state.v])
            && all_finite(w_next.as_slice()))
        {
            return self.fault(state, Flags::FAULT_NUMERIC);
        }

        let output = IsmcNnOutput {
            u,
            u_unlimited,
            terms,
            e,
            e_dot,
            v,
            v_estimated: self.differentiator.is_some(),
            sliding,
            km: state.km,
            w: state.w,
            f_nn,
            network: self.network,
            flags,
        };
        *state = IsmcNnState {
            z,
            e_prev: e,
            w: w_next,
            km: km_next,
            velocity: velocity_state,
            u_prev: u,
            started: true,
            missed: 0,
        };
        output
    }
}

impl<T: Real, const N: usize> Telemetry<T> for IsmcNnOutput<T, N> {
    fn u(&self) -> T {
        self.u
    }
    fn flags(&self) -> Flags {
        self.flags
    }
    fn velocity_estimate(&self) -> Option<T> {
        self.v_estimated.then_some(self.v)
    }
    fn sigma1(&self) -> Option<T> {
        Some(self.sliding.sigma1)
    }
    fn theta(&self) -> Option<T> {
        Some(self.sliding.theta)
    }
    fn km(&self) -> Option<T> {
        Some(self.km)
    }
    fn weights(&self) -> Option<&[T]> {
        self.network.then_some(self.w.as_slice())
    }
    fn f_nn(&self) -> Option<T> {
        self.network.then_some(self.f_nn)
    }
}
