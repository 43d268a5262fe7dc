//! Composite learning (beyond the paper): an optional prediction-error term added to the
//! adaptive law (20)/(25), built from measured signals, so that the network's weights converge
//! to the friction curve wherever the data excite them (in the spirit of the composite
//! learning of the paper's reference 2, Guo, Pan and Yu).
//!
//! With eq. (20) alone, `W` moves only with the tracking error `theta`; on a sine reference only
//! the sum of the weights is identified, and the learned curve is not the friction. The composite
//! law forms, from the controller's nominal model, the friction the motor actually showed over
//! each sample interval, remembers how the regressor `Phi` explained it (`Q`, `r`), and adds the
//! gradient (or a Newton step) of that prediction error to `W'`.
//!
//! # The discrete equations, in order, at sample `k`
//!
//! With the nominal model `a1, a0, b0`, the sample time `Ts`, `u_(k-1)` the output applied over
//! `[t_(k-1), t_k)`, and `s = sign` (`sign(0) = 0`):
//!
//! ```text
//! 1. residual over one interval (ResidualSource::Velocity; v the feedback velocity):
//!      v_m   = (v_k + v_(k-1)) / 2 + Ts (a1 (v_k - v_(k-1)) + a0 Ts (v_k + v_(k-1)) / 2) / 12
//!      x_m   = (x_k + x_(k-1)) / 2 - Ts (v_k - v_(k-1)) / 12
//!      y_k   = (v_k - v_(k-1)) / Ts + a1 v_m + a0 x_m - b0 u_(k-1)
//!      phi_k = Phi((v_k + v_(k-1)) / 2),   s_k = s(v_k)         if s(v_(k-1)) = s(v_k) != 0
//!    (ResidualSource::Position; x_d' the reference velocity, centred on t_(k-1)):
//!      d2    = x_k - 2 x_(k-1) + x_(k-2),   v_c = (x_k - x_(k-2)) / (2 Ts)
//!      v_m   = v_c + (a1 d2 + a0 Ts^2 v_c) / 12 - b0 Ts (u_(k-1) - u_(k-2)) / 12
//!      x_m   = x_(k-1) + d2 / 12
//!      y_k   = d2 / Ts^2 + a1 v_m + a0 x_m - b0 (u_(k-1) + u_(k-2)) / 2
//!      phi_k = Phi(x_d'(t_(k-1))),   s_k = s(x_d'(t_(k-1)))   if the three s(x_d') agree, != 0
//!    and y_k = 0, phi_k = 0 on an interval where the sign changes (a reversal) or is 0 (rest),
//!    and, with a residual_limit, where |s_k y_k - W_k.phi_k| exceeds it (a rejected interval);
//! 2. the sign removed, then one low-pass on both (the ZOH-exact discretisation of
//!    f' = w (input - f), a = exp(-2 pi filter_hz Ts)):
//!      y_f,k   = a y_f,(k-1)   + (1 - a) s_k y_k
//!      phi_f,k = a phi_f,(k-1) + (1 - a) phi_k
//! 3. the regressor memory with forgetting (d = exp(-l Ts), l = `forgetting`):
//!      Q_k = d Q_(k-1) + Ts phi_f,k phi_f,k^T          (s)
//!      r_k = d r_(k-1) + Ts phi_f,k y_f,k              (mm/s)
//! 4. the prediction error with the weights W_k this step used:
//!      zeta_k = Q_k W_k - r_k                          (mm/s)
//! 5. the excitation gate from lambda_min(Q_k) (crate::eigen::lambda_min), g in [0, 1]:
//!      g = clamp(lambda_min / gate_threshold, 0, 1)   (GateShape::Ramp)
//!      g = [lambda_min >= gate_threshold]             (GateShape::Step)
//! 6. the metric, with tau = max(tr Q_k, trace_floor):
//!      M = I / tau                                     (CompositeForm::Gradient)
//!      M = (Q_k + delta tau I)^-1                      (CompositeForm::Newton, by Cholesky)
//! 7. the weights, explicit Euler like eq. (20) in this crate:
//!      W_(k+1) = [eq. (20)/(25) step from W_k] - Ts L g kappa M zeta_k
//! ```
//!
//! With [`CompositeConfig::model_errors`], the residual is regressed on three more columns, the
//! nominal model's own terms, and `Q`, `r` in steps 5 to 7 become the Schur complement that is
//! left on `W` once the errors of `a1`, `a0`, `b0` are eliminated: see [`model_error`].
//!
//! The data term moves `W` only when eq. (20) does (not in the dead zone, not at rest, not held
//! by anti-windup, not on a faulted sample); `Q` and `r` take every good sample. After a faulted
//! sample the residual history starts again (one or two samples give no residual).
//!
//! Why the relation stays exact: if the motor's friction is `F = W*.Phi(v) s(v)`, step 1 gives
//! `s_k y_k = W*.phi_k` up to `O(Ts^2)`: `v_k - v_(k-1)` is the exact integral of `x''` over
//! the interval, `v_m` and `x_m` are the means of `x'` and `x` over it (the trapezoid less
//! `Ts^2 / 12` times the second derivative, which the nominal model gives: inside an interval
//! `u` is constant, so `x''' = -a1 x'' - a0 x' + F'`), and the regressor is taken at the mean
//! velocity. Both filters and both sums are linear, so `y_f = W*.phi_f` and `r = Q W*`:
//! `zeta = Q (W - W*)`. Position is not differenced: its noise enters through `a0 x` alone (a
//! difference of position would multiply it by `a1 / Ts`). The plain trapezoid would leave a
//! bias `a1 Ts^2 x''' / 12`, which the poorly conditioned `Q` of a jump basis amplifies into
//! the weights. Position only, the second difference weighs `x''` by a triangle over two
//! intervals; `v_m` and `x_m` are the triangle's means of `x'` and `x`, corrected the same way
//! and for the jump of `x''` where `u` changes at `t_(k-1)`; the regressor is the reference's,
//! so the plant's friction is matched only to within the tracking error.
//!
//! # Lyapunov
//!
//! With `W~ = W - W*` and `V3 = V2 + (k1 / 2) W~^T L^-1 W~ + (k1 / (2 gamma)) km~^2` of eq. (23),
//! the data term of `W~' = L [Phi s(x') theta - g kappa M zeta]` adds
//!
//! ```text
//! k1 W~^T L^-1 (-L g kappa M Q W~) = -k1 g kappa W~^T M Q W~ <= 0
//! ```
//!
//! to `V3'`: `M Q` is symmetric positive semi-definite in both forms (`Q / tau`, and
//! `(Q + delta tau I)^-1 Q`, which commute). So the term never destroys the paper's stability
//! argument, and it makes `V3'` strictly negative in `W~` along the excited directions of `Q`.
//! Discretely, `Ts kappa max(L) <= 1` (checked) keeps `I - Ts L g kappa M Q` a contraction.

use nalgebra::{SMatrix, SVector};

use crate::basis::JumpBasis;
use crate::controller::{Controller, Flags, Measurement, Reference, Telemetry};
use crate::eigen::lambda_min;
use crate::error::{ConfigError, Problem, check};
use crate::ismc_nn::{IsmcNn, IsmcNnConfig, IsmcNnOutput, IsmcNnState};
use crate::law::NominalModel;
use crate::limits::{Clamp, Saturation};
use crate::real::{Real, all_finite, c, sign, to_f64};
use crate::velocity::LowPass;

pub mod model_error;
pub use model_error::ModelErrorMemory;

/// Which signals form the friction residual `y` and its regressor (step 1 of [`crate::composite`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum ResidualSource {
    /// The feedback velocity (measured, or estimated from position), differenced once over the
    /// sample interval; the regressor at the interval's mean velocity.
    #[default]
    Velocity,
    /// Position only: the second difference of position over two intervals; the regressor fed
    /// by the reference velocity at the middle sample.
    Position,
}

/// How the excitation gate `g` follows `lambda_min(Q)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum GateShape {
    /// `g = clamp(lambda_min / gate_threshold, 0, 1)`: continuous, so `W'` has no jump.
    #[default]
    Ramp,
    /// `g = 1` when `lambda_min >= gate_threshold`, else 0.
    Step,
}

/// The Newton form's recommended regularisation `delta` (dimensionless), of
/// [`CompositeConfig::recommended`] and of a table that leaves it out.
pub(crate) const RECOMMENDED_DELTA: f64 = 1e-3;

/// [`RECOMMENDED_DELTA`] as `T`: the default of `delta` when a scenario file's table leaves it
/// out (`form = { newton = {} }`).
#[cfg(feature = "serde")]
fn newton_delta<T: Real>() -> T {
    c(RECOMMENDED_DELTA)
}

/// The metric `M` of the data term (step 6 of [`crate::composite`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "schema",
    schemars(bound = "T: Real + schemars::JsonSchema + serde::Serialize")
)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        rename_all = "kebab-case",
        deny_unknown_fields,
        bound(
            serialize = "T: serde::Serialize",
            deserialize = "T: Real + serde::Deserialize<'de>"
        )
    )
)]
pub enum CompositeForm<T> {
    /// `M = I / max(tr Q, trace_floor)`: a normalised gradient; the weakly excited directions
    /// of `Q` converge `lambda_max / lambda_min` times slower than the strongest.
    #[default]
    Gradient,
    /// `M = (Q + delta max(tr Q, trace_floor) I)^-1`: a regularised Newton step; every excited
    /// direction converges at the rate `L kappa / (1 + delta ...)`.
    Newton {
        /// Regularisation `delta` (dimensionless), > 0: relative to `tr Q`, what is added to
        /// `Q`'s diagonal before it is inverted. Read from a table that leaves it out
        /// (`form = { newton = {} }`): 1e-3, the recommended value.
        #[cfg_attr(feature = "serde", serde(default = "newton_delta"))]
        #[cfg_attr(feature = "schema", schemars(default = "newton_delta::<T>"))]
        delta: T,
    },
}

/// Settings of the composite adaptation law (see [`crate::composite`] for the equations), as a
/// user writes them. Read from a table, every key left out takes
/// [`CompositeConfig::recommended`]'s value (an empty table is the recommended law).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "schema",
    schemars(
        bound = "T: Real + schemars::JsonSchema + serde::Serialize",
        default = "CompositeConfig::<T>::recommended"
    )
)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        deny_unknown_fields,
        default = "CompositeConfig::recommended",
        bound(
            serialize = "T: Real + serde::Serialize",
            deserialize = "T: Real + serde::Deserialize<'de>"
        )
    )
)]
pub struct CompositeConfig<T> {
    /// Forgetting rate `l` of the regressor memory (1/s), >= 0: `Q` and `r` weigh the data
    /// `e^(-l (t - s))`, so they remember about the last `1 / l` seconds. 0: never forget.
    /// Default 0.5 1/s.
    pub forgetting: T,
    /// Cutoff `f` of the low-pass on the residual and the regressor (Hz), > 0 and below the
    /// Nyquist frequency `1 / (2 Ts)`: `a = exp(-2 pi f Ts)`. Default 500 Hz.
    pub filter_hz: T,
    /// Gain `kappa` of the data term (s), >= 0, with `Ts kappa max(L) <= 1`: excited directions
    /// of `W` converge at about `L_i kappa` (1/s) in the Newton form. Default 2 s.
    pub kappa: T,
    /// Excitation threshold on `lambda_min(Q)` (s), > 0: the gate opens fully at it. Default
    /// 1e-4 s.
    pub gate_threshold: T,
    /// Shape of the gate. Default: ramp.
    pub gate: GateShape,
    /// Floor of `tr Q` in the metric (s), > 0: keeps `M` bounded when the memory is nearly
    /// empty (at start, or after a long rest with forgetting). Default 1e-3 s.
    pub trace_floor: T,
    /// Gradient or Newton form of the metric. Default: Newton with `delta = 1e-3`.
    pub form: CompositeForm<T>,
    /// Which signals form the residual. Default: the feedback velocity.
    pub residual: ResidualSource,
    /// Model-error regressors, true or false: whether the residual is also regressed on the
    /// nominal model's own terms `-a1 x'`, `-a0 x`, `b0 u`, so that the errors of the
    /// controller's `a1`, `a0`, `b0` are estimated beside `W` instead of being learned as
    /// friction (docs/design.md §9). The estimates, plant less model, are reported (a trace's
    /// `da1`, `da0`, `db0`); they enter the control law only with
    /// [`CompositeConfig::compensate_model_errors`]. Default false: `W` alone.
    pub model_errors: bool,
    /// Model-error compensation, true or false; needs `model_errors = true`: whether the
    /// estimated errors `da1`, `da0`, `db0` correct the output, so that the law's `u` acts on
    /// the estimated plant as it would on the nominal model,
    /// `u' = u + g_c ((b0 u + da1 x' + da0 x) / (b0 + db0) - u)`, blended in by the
    /// excitation ramp `g_c` and with the estimates bounded to half the nominal coefficients
    /// ([`model_error`], "Compensation"). Default false: the control law keeps its nominal
    /// model.
    pub compensate_model_errors: bool,
    /// Limit of the prediction error `|s_k y_k - W_k.phi_k|` of one interval (mm/s^2), > 0, or
    /// absent: an interval whose residual the current network misses by more is left out of
    /// the memory, as a reversal is (step 1). The residual is formed from the output the
    /// controller commanded; an actuator that does not deliver it (a dead or stuck amplifier
    /// the controller is not told of) makes `y` off by `b0` times the difference, thousands of
    /// mm/s^2, which would otherwise stay in `Q` and `r` for seconds. Choose it above the
    /// largest friction and, without `model_errors`, the largest model error the residual
    /// holds (`|da1 x'| + |da0 x| + |db0 u|`), and below `b0` times the smallest fault of `u`
    /// to reject. With `model_errors`, the limit applies to the network's part alone, so it
    /// must allow for the model error too. Default: absent, every interval is taken.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub residual_limit: Option<T>,
}

impl<T: Real> CompositeConfig<T> {
    /// Settings that suit the paper's scenario (`Ts = 1e-4` s, `L = diag(100, 200, 200)`): a
    /// memory of about 2 s (`forgetting = 0.5` 1/s), a 500 Hz filter, `kappa = 2` s (excited
    /// directions converge at 200 to 400 1/s), the gate fully open at `lambda_min(Q) = 1e-4` s,
    /// `trace_floor = 1e-3` s, the Newton form with `delta = 1e-3`, the feedback velocity.
    ///
    /// Eq. (20)'s own term keeps moving `W` with `theta`; the data term pulls it back, so the
    /// weights stay within about `|theta| / kappa` of the data's fit: a larger `kappa` holds
    /// them closer, and passes more of the residual's noise into them.
    ///
    /// The filter weighs the data by frequency: the weights converge to the least-squares fit
    /// of the *filtered* prediction error, which counts the fit's error in the brief passages
    /// through low speeds (about `2 v_s / |x''|`, some 10 ms at each reversal of the paper's
    /// sine) less than the time they last. A cutoff well above `|x''| / (2 pi v_s)` keeps that
    /// weighting flat: at 50 Hz the paper scenario's weights settle 0.6 from the best fit, at
    /// 500 Hz within 0.03 (`configs/composite.toml`, 50 s).
    pub fn recommended() -> Self {
        Self {
            forgetting: c(0.5),
            filter_hz: c(500.0),
            kappa: c(2.0),
            gate_threshold: c(1e-4),
            gate: GateShape::Ramp,
            trace_floor: c(1e-3),
            form: CompositeForm::Newton {
                delta: c(RECOMMENDED_DELTA),
            },
            residual: ResidualSource::Velocity,
            model_errors: false,
            compensate_model_errors: false,
            residual_limit: None,
        }
    }

    /// Validates these settings against the controller's `base` settings (which give `Ts`,
    /// `L`, `v_s` and the nominal model) and precomputes the step's coefficients.
    ///
    /// # Errors
    /// A [`ConfigError`] naming the first composite parameter that is not finite or out of
    /// range, or the base settings' own first error.
    pub fn build<const N: usize>(
        &self,
        base: &IsmcNnConfig<T, N>,
    ) -> Result<CompositeLaw<T, N>, ConfigError> {
        let ts = check::positive("ts", base.ts)?;
        let model = base
            .model
            .ok_or(ConfigError::new("model", f64::NAN, Problem::Missing))?;
        model.validate()?;
        let basis = JumpBasis::new(base.v_s)?;
        let forgetting = check::non_negative("forgetting", self.forgetting)?;
        let pole = LowPass::new("filter_hz", self.filter_hz, ts)?.pole();
        let kappa = check::non_negative("kappa", self.kappa)?;
        let l_max = base.l.iter().fold(T::zero(), |m, l| m.max(*l));
        if ts * kappa * l_max > T::one() {
            return Err(ConfigError::new(
                "kappa",
                to_f64(kappa),
                Problem::TooLargeForSampleTime {
                    product: "ts * kappa * max(l)",
                    max: 1.0 / to_f64(ts * l_max),
                },
            ));
        }
        let gate_threshold = check::positive("gate_threshold", self.gate_threshold)?;
        let decay = (-forgetting * ts).exp();
        let most = lambda_min_reach(ts, decay, N, None);
        if gate_threshold > most {
            return Err(ConfigError::new(
                "gate_threshold",
                to_f64(gate_threshold),
                Problem::NeverReached {
                    quantity: "lambda_min(Q)",
                    most: to_f64(most),
                    why: "ts min(1, N d^(N-1)) / (1 - d) with d = exp(-forgetting ts): the \
                          gate would never open fully",
                },
            ));
        }
        let trace_floor = check::positive("trace_floor", self.trace_floor)?;
        if let CompositeForm::Newton { delta } = self.form {
            check::positive("delta", delta)?;
        }
        if let Some(limit) = self.residual_limit {
            check::positive("residual_limit", limit)?;
        }
        if self.compensate_model_errors && !self.model_errors {
            return Err(ConfigError::new(
                "compensate_model_errors",
                1.0,
                Problem::Requires {
                    other: "model_errors = true",
                },
            ));
        }
        Ok(CompositeLaw {
            config: *self,
            ts,
            inv_ts: T::one() / ts,
            inv_ts2: T::one() / (ts * ts),
            half_inv_ts: c::<T>(0.5) / ts,
            ts_12: ts / c(12.0),
            decay,
            pole,
            gain: T::one() - pole,
            ts_l: base.l * ts,
            kappa,
            inv_gate_threshold: T::one() / gate_threshold,
            gate_threshold,
            trace_floor,
            basis,
            model,
        })
    }
}

/// The most `lambda_min(Q)` (s) can be after `samples` intervals (`None`: ever), at sample
/// time `ts` (s) and memory decay `d = exp(-forgetting ts)` per sample, for `nodes` nodes
/// (step 4: `Q_k = d Q_(k-1) + Ts phi_f phi_f^T`).
///
/// Every node of eq. (3) lies in [0, 1], and so does its filtered value, so `|phi_f|^2 <= N`.
/// Two bounds follow for `Q_k = Ts sum_j d^j phi_j phi_j^T` (`j` samples ago, `j < k`):
/// `lambda_min <= tr Q / N <= Ts sum_j d^j`, and, since the `N - 1` newest terms have rank
/// `N - 1` at most, `lambda_min` is at most the largest eigenvalue of the rest (Weyl),
/// `<= Ts N sum_(j >= N-1) d^j`. So `lambda_min(Q) <= Ts min(S_0, N S_(N-1))` with
/// `S_a = sum_(j=a)^(k-1) d^j`: `Ts min(1, N d^(N-1)) / (1 - d)` for ever. With the model-error
/// regressors, `Q` is replaced by a Schur complement, which is no larger. A gate threshold
/// above this bound never opens the gate fully (`forgetting = 1e300` keeps one sample in
/// memory, a rank-1 `Q` whose `lambda_min` is 0 for `N >= 2`).
pub fn lambda_min_reach<T: Real>(ts: T, decay: T, nodes: usize, samples: Option<u64>) -> T {
    let n: T = c(nodes as f64);
    let skip = nodes.saturating_sub(1);
    // sum_(j=a)^(k-1) d^j
    let tail = |a: usize| -> T {
        let k = samples.map(|k| k as f64);
        if k.is_some_and(|k| k <= a as f64) {
            return T::zero();
        }
        if decay >= T::one() {
            return match k {
                Some(k) => c::<T>(k - a as f64),
                // never forgetting: Q grows without bound
                None => T::one() / T::zero(),
            };
        }
        let from = decay.powi(i32::try_from(a).unwrap_or(i32::MAX));
        let to = k.map_or(T::zero(), |k| decay.powf(c(k)));
        (from - to) / (T::one() - decay)
    };
    ts * tail(0).min(n * tail(skip))
}

/// One residual of step 1 before its sign is removed.
#[derive(Clone, Copy, Debug)]
struct Residual<T, const N: usize> {
    /// `y_k` (mm/s^2).
    y: T,
    /// `s_k`.
    s: T,
    /// `phi_k`, or `None` on an interval that is left out (a reversal, rest).
    phi: Option<SVector<T, N>>,
    /// The means the residual used: `v_m` (mm/s), `x_m` (mm) and `u` (V) over the interval(s).
    means: [T; 3],
}

impl<T: Real, const N: usize> Residual<T, N> {
    /// `(s_k y_k, phi_k)`, or zeros on an interval left out.
    #[inline]
    fn sign_removed(&self) -> (T, SVector<T, N>) {
        match self.phi {
            Some(phi) => (self.s * self.y, phi),
            None => (T::zero(), SVector::zeros()),
        }
    }
}

/// The composite law, built from [`CompositeConfig`] for one controller's settings: immutable;
/// its memory lives in [`CompositeMemory`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompositeLaw<T, const N: usize> {
    config: CompositeConfig<T>,
    ts: T,
    /// `1 / Ts` (1/s).
    inv_ts: T,
    /// `1 / Ts^2` (1/s^2).
    inv_ts2: T,
    /// `1 / (2 Ts)` (1/s).
    half_inv_ts: T,
    /// `Ts / 12` (s).
    ts_12: T,
    /// `d = exp(-l Ts)`.
    decay: T,
    /// `a = exp(-2 pi f Ts)`.
    pole: T,
    /// `1 - a`.
    gain: T,
    /// `Ts L` (1/s).
    ts_l: SVector<T, N>,
    kappa: T,
    inv_gate_threshold: T,
    gate_threshold: T,
    trace_floor: T,
    basis: JumpBasis<T>,
    model: NominalModel<T>,
}

/// What the composite law remembers between samples: `N^2 + 2 N + 9` numbers and a count
/// (100 bytes in `f32` with 3 nodes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompositeMemory<T, const N: usize> {
    /// The regressor memory `Q` (s), symmetric positive semi-definite.
    pub q: SMatrix<T, N, N>,
    /// Its right-hand side `r` (mm/s).
    pub r: SVector<T, N>,
    /// The filtered regressor `phi_f` (dimensionless).
    pub phi_f: SVector<T, N>,
    /// The filtered, sign-removed residual `y_f` (mm/s^2).
    pub y_f: T,
    /// `x_(k-1)`, `x_(k-2)` (mm).
    pub x_prev: [T; 2],
    /// `v_(k-1)`, `v_(k-2)`: the feedback velocities at the last two samples (mm/s).
    pub v_prev: [T; 2],
    /// `u_(k-1)`, `u_(k-2)`: the outputs applied over the last two intervals (V).
    pub u_prev: [T; 2],
    /// `x_d'(t_(k-1))`, `x_d'(t_(k-2))` (mm/s).
    pub v_ref_prev: [T; 2],
    /// How many consecutive good samples the history above holds (0, 1 or 2).
    pub history: u8,
}

impl<T: Real, const N: usize> CompositeMemory<T, N> {
    /// The memory before the first sample: no data (`Q = 0`, `r = 0`), filters at 0, no history.
    pub fn empty() -> Self {
        Self {
            q: SMatrix::zeros(),
            r: SVector::zeros(),
            phi_f: SVector::zeros(),
            y_f: T::zero(),
            x_prev: [T::zero(); 2],
            v_prev: [T::zero(); 2],
            u_prev: [T::zero(); 2],
            v_ref_prev: [T::zero(); 2],
            history: 0,
        }
    }
}

/// What the composite law computed at one sample, for a trace.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompositeTelemetry<T> {
    /// `lambda_min(Q_k)` (s): how well the data excite every direction of `W`.
    pub lambda_min: T,
    /// The excitation gate `g` in [0, 1].
    pub gate: T,
    /// `|zeta_k| = |Q_k W_k - r_k|` (mm/s), Euclidean: the prediction error.
    pub zeta_norm: T,
    /// `tr Q_k` (s).
    pub trace: T,
    /// Whether the data term moved `W` at this sample (`g > 0` and eq. (20) adapted).
    pub applied: bool,
    /// With [`CompositeConfig::model_errors`], the estimated errors of the nominal model,
    /// plant less model: `[da1 (1/s), da0 (1/s^2), db0 (mm/(V s^2))]`
    /// ([`model_error`]); `None` without.
    pub model_errors: Option<[T; 3]>,
    /// With [`CompositeConfig::compensate_model_errors`], the correction added to the law's
    /// `u` before the limits (V): `u' - u` of [`CompositeLaw::compensation`]; `None` without.
    pub compensation: Option<T>,
    /// Whether this sample's interval was left out of the memory because its prediction error
    /// exceeded [`CompositeConfig::residual_limit`] (always false without a limit).
    pub rejected: bool,
}

impl<T: Real, const N: usize> CompositeLaw<T, N> {
    /// The settings this law was built from.
    pub fn config(&self) -> &CompositeConfig<T> {
        &self.config
    }

    /// The filter pole `a = exp(-2 pi filter_hz Ts)`.
    pub fn pole(&self) -> T {
        self.pole
    }

    /// The forgetting factor `d = exp(-forgetting Ts)` per sample.
    pub fn decay(&self) -> T {
        self.decay
    }

    /// Steps 2 and 3: feeds one sign-removed residual `s y` (mm/s^2) and its regressor `phi`
    /// into the filters and the memory.
    #[inline]
    pub fn accumulate(&self, memory: &mut CompositeMemory<T, N>, sy: T, phi: &SVector<T, N>) {
        // y_f = a y_f + (1 - a) s y;  phi_f = a phi_f + (1 - a) phi
        memory.y_f = self.pole * memory.y_f + self.gain * sy;
        memory.phi_f = memory.phi_f * self.pole + phi * self.gain;
        // Q = d Q + Ts phi_f phi_f^T;  r = d r + Ts phi_f y_f
        // (phi_i phi_j is phi_j phi_i to the bit, so Q stays exactly symmetric)
        let outer = memory.phi_f * memory.phi_f.transpose();
        memory.q = memory.q * self.decay + outer * self.ts;
        memory.r = memory.r * self.decay + memory.phi_f * (self.ts * memory.y_f);
    }

    /// Step 1: the sign-removed residual `s y` (mm/s^2) and its regressor over the last
    /// interval(s), from the sample `x` (mm), the feedback velocity `v` (mm/s) and the
    /// reference velocity `v_ref` (mm/s) at `t_k`; `None` while the history is too short.
    #[inline]
    pub fn residual(
        &self,
        memory: &CompositeMemory<T, N>,
        x: T,
        v: T,
        v_ref: T,
    ) -> Option<(T, SVector<T, N>)> {
        self.residual_parts(memory, x, v, v_ref)
            .map(|parts| parts.sign_removed())
    }

    /// The residual limit of step 1 ([`CompositeConfig::residual_limit`]): leaves the interval
    /// out (as a reversal) when the weights `w` this step used miss its sign-removed residual
    /// by more than the limit; whether it did.
    #[inline]
    fn reject(&self, parts: &mut Residual<T, N>, w: &SVector<T, N>) -> bool {
        let (Some(limit), Some(phi)) = (self.config.residual_limit, parts.phi) else {
            return false;
        };
        // |s_k y_k - W_k.phi_k| > limit
        let miss = (parts.s * parts.y - w.dot(&phi)).abs() > limit;
        if miss {
            parts.phi = None;
        }
        miss
    }

    /// Step 1 with the means of `x'`, `x` and `u` that the residual used (for the
    /// model-error regressor).
    #[inline]
    fn residual_parts(
        &self,
        memory: &CompositeMemory<T, N>,
        x: T,
        v: T,
        v_ref: T,
    ) -> Option<Residual<T, N>> {
        let m = &self.model;
        let [x1, x2] = memory.x_prev;
        let [u1, u2] = memory.u_prev;
        let (y, s, phi, means) = match self.config.residual {
            ResidualSource::Velocity => {
                if memory.history < 1 {
                    return None;
                }
                let v1 = memory.v_prev[0];
                let dv = v - v1;
                let v_bar = (v + v1) * c(0.5);
                // the means of x' and x over the interval: the trapezoid less Ts^2 / 12 times
                // the second derivative, from the nominal model (x''' = -a1 x'' - a0 x' + F')
                let v_mean = v_bar + (m.a1 * dv + m.a0 * self.ts * v_bar) * self.ts_12;
                let x_mean = (x + x1) * c(0.5) - dv * self.ts_12;
                // y = (v_k - v_(k-1)) / Ts + a1 v_mean + a0 x_mean - b0 u_(k-1)
                let y = dv * self.inv_ts + m.a1 * v_mean + m.a0 * x_mean - m.b0 * u1;
                let s = sign(v);
                let keep = s != T::zero() && sign(v1) == s;
                let phi = keep.then(|| self.basis.eval::<N>((v + v1) * c(0.5)));
                (y, s, phi, [v_mean, x_mean, u1])
            }
            ResidualSource::Position => {
                if memory.history < 2 {
                    return None;
                }
                let [vr1, vr2] = memory.v_ref_prev;
                // the triangle-weighted means over [t_(k-2), t_k] (the weight the second
                // difference gives x''): the centred difference of x, less Ts^2 / 12 times x'''
                // from the nominal model and the jump b0 (u_(k-1) - u_(k-2)) of x'' at t_(k-1)
                let d2 = x - (x1 + x1) + x2;
                let v_c = (x - x2) * self.half_inv_ts;
                let v_mean = v_c + (m.a1 * d2 + m.a0 * self.ts * self.ts * v_c) * c(1.0 / 12.0)
                    - m.b0 * (u1 - u2) * self.ts_12;
                let x_mean = x1 + d2 * c(1.0 / 12.0);
                // y = (x_k - 2 x_(k-1) + x_(k-2)) / Ts^2 + a1 v_mean + a0 x_mean - b0 (u_(k-1) + u_(k-2)) / 2
                let y =
                    d2 * self.inv_ts2 + m.a1 * v_mean + m.a0 * x_mean - m.b0 * (u1 + u2) * c(0.5);
                let s = sign(vr1);
                let keep = s != T::zero() && sign(vr2) == s && sign(v_ref) == s;
                let phi = keep.then(|| self.basis.eval::<N>(vr1));
                (y, s, phi, [v_mean, x_mean, (u1 + u2) * c(0.5)])
            }
        };
        Some(Residual { y, s, phi, means })
    }

    /// Steps 4 to 6 with the weights `w` (mm/s^2): the data term's direction `g kappa M zeta`
    /// (mm/s^2, before `Ts L`) and the telemetry.
    #[inline]
    pub fn data_term(
        &self,
        memory: &CompositeMemory<T, N>,
        w: &SVector<T, N>,
    ) -> (SVector<T, N>, CompositeTelemetry<T>) {
        self.data_term_for(&memory.q, &memory.r, w)
    }

    /// Steps 4 to 6 on the memory `q`, `r`.
    #[inline]
    fn data_term_for(
        &self,
        q: &SMatrix<T, N, N>,
        r: &SVector<T, N>,
        w: &SVector<T, N>,
    ) -> (SVector<T, N>, CompositeTelemetry<T>) {
        // zeta = Q W - r
        let zeta = q * w - r;
        let lambda = lambda_min(q);
        let gate = match self.config.gate {
            GateShape::Ramp => (lambda * self.inv_gate_threshold).clamp(T::zero(), T::one()),
            GateShape::Step => {
                if lambda >= self.gate_threshold {
                    T::one()
                } else {
                    T::zero()
                }
            }
        };
        let trace = q.trace();
        let telemetry = CompositeTelemetry {
            lambda_min: lambda,
            gate,
            zeta_norm: zeta.norm(),
            trace,
            applied: false,
            model_errors: None,
            compensation: None,
            rejected: false,
        };
        if gate == T::zero() {
            return (SVector::zeros(), telemetry);
        }
        let tau = trace.max(self.trace_floor);
        let m_zeta = match self.config.form {
            // M zeta = zeta / tau
            CompositeForm::Gradient => zeta / tau,
            // M zeta = (Q + delta tau I)^-1 zeta
            CompositeForm::Newton { delta } => {
                let regularised = q + SMatrix::<T, N, N>::identity() * (delta * tau);
                match regularised.cholesky() {
                    Some(ch) => ch.solve(&zeta),
                    // Q + delta tau I is positive definite; only a non-finite Q fails here
                    None => SVector::from_element(c(f64::NAN)),
                }
            }
        };
        (m_zeta * (gate * self.kappa), telemetry)
    }

    /// Records the sample `x`, `v`, `v_ref` and the output `u` it produced as the history of the
    /// next residual.
    #[inline]
    fn remember(&self, memory: &mut CompositeMemory<T, N>, x: T, v: T, v_ref: T, u: T) {
        memory.x_prev = [x, memory.x_prev[0]];
        memory.v_prev = [v, memory.v_prev[0]];
        memory.u_prev = [u, memory.u_prev[0]];
        memory.v_ref_prev = [v_ref, memory.v_ref_prev[0]];
        memory.history = (memory.history + 1).min(2);
    }
}

/// The ISMC-NN controller with the composite adaptation law, or without it: with `None` it is
/// [`IsmcNn`] exactly (every output and state the same bits) plus one branch per step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompositeIsmcNn<T, const N: usize> {
    base: IsmcNn<T, N>,
    composite: Option<CompositeLaw<T, N>>,
}

/// What [`CompositeIsmcNn`] remembers between samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompositeIsmcNnState<T, const N: usize> {
    /// The ISMC-NN state (the weights `W` among it).
    pub base: IsmcNnState<T, N>,
    /// The composite law's memory (untouched when the law is off).
    pub memory: CompositeMemory<T, N>,
    /// The model-error columns' memory (untouched without
    /// [`CompositeConfig::model_errors`]).
    pub model: ModelErrorMemory<T, N>,
}

/// One step of [`CompositeIsmcNn`]: the ISMC-NN output and what the composite law computed.
///
/// With [`CompositeConfig::compensate_model_errors`], `base.u` is the corrected output,
/// `base.u_unlimited` the corrected `u` before the limits (`base.terms`' total plus
/// [`CompositeTelemetry::compensation`]), and `base.flags` say whether the corrected output
/// saturated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompositeIsmcNnOutput<T, const N: usize> {
    /// The ISMC-NN output: `u`, its parts, the weights `W_k` used.
    pub base: IsmcNnOutput<T, N>,
    /// The composite law's telemetry: `None` when the law is off, on a faulted sample, and while
    /// the history holds no residual yet.
    pub composite: Option<CompositeTelemetry<T>>,
}

impl<T: Real, const N: usize> CompositeIsmcNn<T, N> {
    /// The controller for `config`, with the composite law `composite` or without it.
    ///
    /// # Errors
    /// The first [`ConfigError`] of either settings.
    pub fn new(
        config: &IsmcNnConfig<T, N>,
        composite: Option<&CompositeConfig<T>>,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            base: config.build()?,
            composite: composite.map(|cc| cc.build(config)).transpose()?,
        })
    }

    /// The ISMC-NN controller underneath.
    pub fn base(&self) -> &IsmcNn<T, N> {
        &self.base
    }

    /// The composite law, if on.
    pub fn composite(&self) -> Option<&CompositeLaw<T, N>> {
        self.composite.as_ref()
    }
}

impl<T: Real, const N: usize> Controller<T> for CompositeIsmcNn<T, N> {
    type State = CompositeIsmcNnState<T, N>;
    type Output = CompositeIsmcNnOutput<T, N>;

    fn sample_time(&self) -> T {
        self.base.sample_time()
    }

    fn initial_state(&self) -> CompositeIsmcNnState<T, N> {
        CompositeIsmcNnState {
            base: self.base.initial_state(),
            memory: CompositeMemory::empty(),
            model: ModelErrorMemory::empty(),
        }
    }

    fn step(
        &self,
        state: &mut CompositeIsmcNnState<T, N>,
        reference: &Reference<T>,
        measurement: &Measurement<T>,
    ) -> CompositeIsmcNnOutput<T, N> {
        let Some(law) = &self.composite else {
            return CompositeIsmcNnOutput {
                base: self.base.step(&mut state.base, reference, measurement),
                composite: None,
            };
        };
        let before = state.base;
        let base = self.base.step(&mut state.base, reference, measurement);
        if base.flags.is_fault() {
            // no residual across a gap: the history starts again
            state.memory.history = 0;
            return CompositeIsmcNnOutput {
                base,
                composite: None,
            };
        }
        let mut base = base;
        let mut memory = state.memory;
        let mut model = state.model;
        let residual = law.residual_parts(&memory, measurement.x, base.v, reference.v);
        let mut telemetry = None;
        if let Some(mut parts) = residual {
            let rejected = law.reject(&mut parts, &base.w);
            let (sy, phi) = parts.sign_removed();
            law.accumulate(&mut memory, sy, &phi);
            let (direction, mut t) = if law.config.model_errors {
                // the model-error columns beside phi, and W's rows once they are eliminated
                law.accumulate_model_errors(&mut model, &memory, &law.model_regressor(&parts));
                law.joint_data_term(&memory, &model, &base.w)
            } else {
                law.data_term(&memory, &base.w)
            };
            t.rejected = rejected;
            if law.config.compensate_model_errors {
                let correction = t.model_errors.map_or(T::zero(), |errors| {
                    law.compensation(
                        errors,
                        t.lambda_min,
                        base.u_unlimited,
                        measurement.x,
                        base.v,
                    )
                });
                self.limit_corrected(state, &before, &mut base, correction);
                t.compensation = Some(correction);
            }
            let adapted = !base
                .flags
                .intersects(Flags::DEAD_ZONE | Flags::AT_REST | Flags::ADAPTATION_HELD);
            if adapted && t.gate > T::zero() {
                // W_(k+1) = [eq. (20) step] - Ts L g kappa M zeta
                state.base.w -= law.ts_l.component_mul(&direction);
                t.applied = true;
            }
            telemetry = Some(t);
        }
        let w_next = state.base.w;
        if !(all_finite(w_next.as_slice())
            && all_finite(&[base.u, base.u_unlimited])
            && all_finite(memory.q.as_slice())
            && all_finite(memory.r.as_slice())
            && model.is_finite())
        {
            state.base = before;
            state.memory.history = 0;
            return CompositeIsmcNnOutput {
                base: self.base.fault(&mut state.base, Flags::FAULT_NUMERIC),
                composite: None,
            };
        }
        law.remember(&mut memory, measurement.x, base.v, reference.v, base.u);
        state.memory = memory;
        if law.config.model_errors {
            state.model = model;
        }
        CompositeIsmcNnOutput {
            base,
            composite: telemetry,
        }
    }
}

impl<T: Real, const N: usize> CompositeIsmcNn<T, N> {
    /// The output limits and anti-windup on the corrected `u` (model-error compensation):
    /// `u_unlimited + correction` limited to `[u_min, u_max]`, the saturation flags those of
    /// the corrected output, and the base step's integral and adaptation undone where they
    /// would push the corrected `u` further past the limit it crossed.
    fn limit_corrected(
        &self,
        state: &mut CompositeIsmcNnState<T, N>,
        before: &IsmcNnState<T, N>,
        base: &mut IsmcNnOutput<T, N>,
        correction: T,
    ) {
        let config = self.base.config();
        let unlimited = base.u_unlimited + correction;
        let (u, saturation) = match Clamp::new(config.u_min, config.u_max) {
            Ok(clamp) => clamp.apply(unlimited),
            // the limits were checked when the controller was built
            Err(_) => (unlimited, Saturation::None),
        };
        let mut flags =
            (base.flags - (Flags::SATURATED_HIGH | Flags::SATURATED_LOW)) | saturation.flags();
        // u' increases with u (its slope is positive: |db0| <= b0 / 2), so dz and theta move
        // u' in the direction they move u: -sign(b0) dz and -sign(b0) theta
        let input_sign = sign(self.composite.as_ref().map_or(T::one(), |l| l.model.b0));
        let dz = state.base.z - before.z;
        if Clamp::pushes_out(saturation, -input_sign * dz) {
            state.base.z = before.z;
            flags |= Flags::INTEGRAL_HELD;
        }
        let adapted = !flags.intersects(Flags::DEAD_ZONE | Flags::AT_REST | Flags::ADAPTATION_HELD);
        if adapted && Clamp::pushes_out(saturation, -input_sign * base.sliding.theta) {
            state.base.w = before.w;
            state.base.km = before.km;
            flags |= Flags::ADAPTATION_HELD;
        }
        state.base.u_prev = u;
        base.u = u;
        base.u_unlimited = unlimited;
        base.flags = flags;
    }
}

impl<T: Real, const N: usize> Telemetry<T> for CompositeIsmcNnOutput<T, N> {
    fn u(&self) -> T {
        self.base.u()
    }
    fn flags(&self) -> Flags {
        self.base.flags()
    }
    fn velocity_estimate(&self) -> Option<T> {
        self.base.velocity_estimate()
    }
    fn sigma1(&self) -> Option<T> {
        self.base.sigma1()
    }
    fn theta(&self) -> Option<T> {
        self.base.theta()
    }
    fn km(&self) -> Option<T> {
        self.base.km()
    }
    fn weights(&self) -> Option<&[T]> {
        self.base.weights()
    }
    fn f_nn(&self) -> Option<T> {
        self.base.f_nn()
    }
    fn lambda_min(&self) -> Option<T> {
        self.composite.map(|t| t.lambda_min)
    }
    fn gate(&self) -> Option<T> {
        self.composite.map(|t| t.gate)
    }
    fn prediction_error(&self) -> Option<T> {
        self.composite.map(|t| t.zeta_norm)
    }
    fn model_errors(&self) -> Option<[T; 3]> {
        self.composite.and_then(|t| t.model_errors)
    }
    fn model_compensation(&self) -> Option<T> {
        self.composite.and_then(|t| t.compensation)
    }
    fn residual_rejected(&self) -> Option<bool> {
        self.composite.map(|t| t.rejected)
    }
}
