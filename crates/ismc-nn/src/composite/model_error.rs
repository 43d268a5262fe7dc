//! Model-error regressors of the composite law ([`CompositeConfig::model_errors`]): errors of
//! the nominal `a1`, `a0`, `b0` estimated beside `W`, so that the network does not learn the
//! lumped model error as friction.
//!
//! [`CompositeConfig::model_errors`]: super::CompositeConfig::model_errors
//!
//! The residual of step 1 of [`crate::composite`] is formed from the controller's nominal
//! model. If the plant is `x'' = -(a1 + da1) x' - (a0 + da0) x + (b0 + db0) u + F`, it is
//!
//! ```text
//! y = x'' + a1 x' + a0 x - b0 u = F - da1 x' - da0 x + db0 u
//! ```
//!
//! so with `F = W*.Phi(x') s(x')` the sign-removed residual is, as `s y = W*.phi` was without
//! model error, linear in `W*` and in the relative errors `rho_a1 = da1 / a1`,
//! `rho_a0 = da0 / a0`, `rho_b0 = db0 / b0`:
//!
//! ```text
//! s y = W*.phi + rho'.psi,    psi = s [c1, c0, cb + c1 + c0]                  (mm/s^2)
//!       c1 = -a1 v_m,  c0 = -a0 x_m,  cb = b0 u_m
//!       rho' = [rho_a1 - rho_b0, rho_a0 - rho_b0, rho_b0]
//! ```
//!
//! `v_m`, `x_m` the interval means step 1 forms, `u_m = u_(k-1)` (velocity residual) or
//! `(u_(k-1) + u_(k-2)) / 2` (position residual); `psi = 0` on an interval left out, like
//! `phi`. The columns are the nominal model's own terms, so they are of one size (about 1200,
//! 250 and 250 mm/s^2 in the paper's scenario), and the third is `cb + c1 + c0 = b0 u - a1 x'
//! - a0 x`, the nominal model's `x'' - F`, rather than `cb`: while the motor tracks, `cb` is
//! nearly `-(c1 + c0)`, and `Q_mm` below would be nearly singular (a condition number of 1e4
//! on the paper's multisine test) where with this column it is not. `rho'_2` is then a common
//! gain error of the model, `rho'_0` and `rho'_1` the errors of `a1` and `a0` beyond it. A
//! nominal `a1` or `a0` of 0 scales its column by 1 instead (its estimate is then absolute).
//!
//! # The discrete equations, added to those of [`crate::composite`]
//!
//! ```text
//! 2'. psi through the same low-pass:        psi_f,k = a psi_f,(k-1) + (1 - a) psi_k
//! 3'. the memory of the joint regressor [phi_f; psi_f] in blocks (Q_ww = Q, r_w = r of step 3):
//!       Q_wm,k = d Q_wm,(k-1) + Ts phi_f,k psi_f,k^T          (N x 3, mm/s)
//!       Q_mm,k = d Q_mm,(k-1) + Ts psi_f,k psi_f,k^T          (3 x 3, mm^2/s^3)
//!       r_m,k  = d r_m,(k-1)  + Ts psi_f,k y_f,k              (mm^2/s^3)
//! 4'. rho' eliminated by block elimination (nothing eliminated while tr Q_mm = 0), with
//!     P = Q_mm regularised at the rounding level (ROUNDING_UNITS):
//!       X   = P^-1 Q_mw,   z = P^-1 r_m                        (by Cholesky)
//!       S   = Q_ww - Q_wm X                                    (the Schur complement, s)
//!       r_S = r_w - Q_wm z                                     (mm/s)
//!       zeta_S = S W_k - r_S = Q_ww W_k + Q_wm rho'(W_k) - r_w,  rho'(W) = z - X W:
//!                the W rows of the joint prediction error, at the model errors that best
//!                explain the data given W_k
//! 5'-7'. steps 5 to 7 with S for Q and zeta_S for zeta: the gate from lambda_min(S) (the
//!     information left on W once the model errors are eliminated), M from tr S or
//!     (S + delta tr(S) I)^-1, the same update of W; |zeta_S| is the reported prediction error.
//! 8'. the reported estimate, the joint least-squares fit of the memory:
//!       W_S = S^-1 r_S (regularised like P),   rho' = z - X W_S,
//!       da1 = (rho'_0 + rho'_2) a1,   da0 = (rho'_1 + rho'_2) a0,   db0 = rho'_2 b0
//! ```
//!
//! The estimates ([`crate::CompositeTelemetry::model_errors`]) do not enter the control law
//! (22) unless [`CompositeConfig::compensate_model_errors`] says so (below): by default it
//! keeps its nominal model, ISMC's robust term covers the model error, and `theta` stays what
//! the nominal model gives, so eq. (20)'s own term keeps `W` within about `|theta| / kappa` of
//! `W_S`.
//!
//! [`CompositeConfig::compensate_model_errors`]: super::CompositeConfig::compensate_model_errors
//!
//! # Compensation
//!
//! With [`CompositeConfig::compensate_model_errors`], the step corrects the law's output `u`
//! (eq. (22) before the limits) so that it acts on the estimated plant as it would on the
//! nominal model: `(b0 + db0) u' - da1 x' - da0 x = b0 u`. At sample `k`, after steps 1 to 8'
//! and before the update of `W`:
//!
//! ```text
//! 9'.  the estimates bounded:  db0_c = clamp(db0, -|b0| / 2, |b0| / 2),
//!        da1_c = clamp(da1, -|a1| / 2, |a1| / 2),  da0_c likewise with a0
//!        (COMPENSATION_BOUND; a nominal coefficient of 0 is not compensated)
//!      g_c = clamp(lambda_min(S) / gate_threshold, 0, 1)   (the ramp, whatever the gate shape)
//!      u_c = (b0 u + da1_c x' + da0_c x) / (b0 + db0_c)
//!      u'  = u + g_c (u_c - u),   limited to [u_min, u_max]
//! ```
//!
//! `x'` is the feedback velocity, `x` the sample. The bound keeps `b0 + db0_c` at least
//! `|b0| / 2` from 0 and of `b0`'s sign, so that a poor early estimate can neither divide by
//! nearly 0 nor turn the loop's sign; the ramp brings the correction in as the memory fills
//! (with the gate's [`GateShape::Step`](super::GateShape::Step) the data term switches on at
//! once, the correction does not). `u' - u` is reported ([`crate::CompositeTelemetry::compensation`], a trace's
//! `u_model`), and `u'` is what is applied, so it is also the `u` of the next residual.
//!
//! Limits and anti-windup: [`crate::IsmcNn`]'s own step limits and conditionally integrates on
//! the nominal `u`, as without compensation. The corrected `u'` is then limited again and its
//! own saturation replaces the nominal one in the step's flags; since `u'` increases with `u`
//! (slope `1 - g_c + g_c b0 / (b0 + db0_c) > 0`), the integral `z` and the adaptation of `W`,
//! `km` move `u'` as they move `u`, and where they would push `u'` further past the limit it
//! crossed the base step's increment is undone (`INTEGRAL_HELD`, `ADAPTATION_HELD`; the data
//! term is then held too, as it is whenever eq. (20) is). What this does not know: where the
//! nominal `u` saturated and `u'` did not, the base step has already held `z` (or `W`) on the
//! nominal output, which is conservative; and the held sample's `u'` was formed with the
//! increment before it was undone (the base step instead re-evaluates `u` with `z` held), so
//! it differs from a fully consistent one by the single step's `dz` term, which the limit
//! absorbs while it binds.
//!
//! Stability: with exact estimates (and `g_c = 1`) the corrected plant is the nominal one,
//! `x'' = -a1 x' - a0 x + b0 u + F`, so the argument of eq. (23) applies as it stands, with
//! `F = W*.Phi s(x')` the friction alone. With estimation errors (and `g_c = 1`) the plant
//! under `u'` is the nominal one under `u` plus the residual model error
//! `-(da1 - da1_c) x' - (da0 - da0_c) x + (db0 - db0_c) u'`, which enters `V3'` as the whole
//! model error does without compensation (within what the robust term `km` covers), only
//! smaller. The estimates move with the memory and no term of `V3` covers their motion, so
//! this is the nominal argument with a slowly varying bounded perturbation, not a proof for
//! the estimates' transient; the ramp `g_c` and the bound keep that transient small.
//!
//! Why it is exact: with `r = Q [W*; rho'*]` (both blocks), `r_S = Q_ww W* + Q_wm rho'* - Q_wm
//! P^-1 (Q_mw W* + Q_mm rho'*) = S W* + Q_wm (I - P^-1 Q_mm) rho'*`, so `zeta_S = S (W - W*)`
//! whatever the model error, but for the regularisation's `I - P^-1 Q_mm`, of the order of
//! rounding. (A regularisation far above rounding would bias `W`: the model error's share of
//! the residual is often tens of times the friction's.) The motion must excite `x''` apart from
//! `x` and `x'` for the errors to be told from each other and from the friction: on a single
//! sine, `x'' = -w^2 x`, so the linear part of `u` is a combination of `x'`, `x` and `F`, and
//! one direction of `[W; rho']` (a common scaling of the model together with the friction) is
//! told apart only by the friction's harmonics and the transients; `S` then has a smaller
//! eigenvalue along it, which the gate and the Newton metric see. (On the paper's sine with
//! its Stribeck friction they suffice: the errors come out within 0.2 %, docs/composite.md, "Model errors".)
//!
//! # Lyapunov
//!
//! `S` is the Schur complement of the positive semi-definite `[[Q_ww, Q_wm], [Q_mw, P]]`
//! (`P >= Q_mm`), so it is positive semi-definite (and `S <= Q_ww`), and with `zeta_S = S W~`
//! the data term adds `-k1 g kappa W~^T M S W~ <= 0` to `V3'`, exactly as `Q` did: the argument
//! of [`crate::composite`] holds with `S` for `Q`, and `Ts kappa max(L) <= 1` still keeps the
//! discrete step a contraction. The model errors have no dynamics of their own (`rho'` is a
//! function of the memory), so `V3` needs no term for them.
//!
//! # Memory
//!
//! `3 N + 15` numbers more ([`ModelErrorMemory`]): 96 bytes in `f32` with 3 nodes, 120 with 5.

use nalgebra::{Cholesky, Const, SMatrix, SVector};

use super::{CompositeLaw, CompositeMemory, CompositeTelemetry, Residual};
use crate::law::NominalModel;
use crate::real::{Real, all_finite, c};

/// The regularisation `eps` of a matrix `A` (`Q_mm`, or `S` for the estimate) before it is
/// inverted, in units of rounding of `T`: `A + eps (diag(A) + eps tr(A) I)`, with
/// `eps = 16 T::EPSILON` (3.6e-15 in `f64`, 1.9e-6 in `f32`): no more than rounding already
/// moves `A` by, so that it adds no bias beyond rounding's.
pub const ROUNDING_UNITS: f64 = 16.0;

/// Should rounding leave `A` indefinite all the same (the Cholesky factorisation fails), `A` is
/// inverted as `A + FALLBACK_REGULARISATION tr(A) I`, which is positive definite whenever `A`
/// is finite.
pub const FALLBACK_REGULARISATION: f64 = 1e-6;

/// The Cholesky factorisation of `a` regularised as [`ROUNDING_UNITS`] and
/// [`FALLBACK_REGULARISATION`] say; `None` for a non-finite `a`.
fn regularised_cholesky<T: Real, const M: usize>(
    a: &SMatrix<T, M, M>,
) -> Option<Cholesky<T, Const<M>>> {
    let trace = a.trace();
    let eps = c::<T>(ROUNDING_UNITS) * T::default_epsilon();
    let mut p = *a;
    for i in 0..M {
        p[(i, i)] += eps * (a[(i, i)] + eps * trace);
    }
    p.cholesky().or_else(|| {
        (a + SMatrix::<T, M, M>::identity() * (trace * c::<T>(FALLBACK_REGULARISATION))).cholesky()
    })
}

/// The bound of the compensated estimates (step 9'), relative to the nominal coefficient:
/// `|da1_c| <= COMPENSATION_BOUND |a1|`, likewise `da0`, `db0`.
pub const COMPENSATION_BOUND: f64 = 0.5;

/// What the model-error columns add to [`CompositeMemory`]: `3 N + 15` numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelErrorMemory<T, const N: usize> {
    /// `Q_wm`, the memory of `phi_f psi_f^T` (mm/s).
    pub q_wm: SMatrix<T, N, 3>,
    /// `Q_mm`, the memory of `psi_f psi_f^T` (mm^2/s^3), symmetric positive semi-definite.
    pub q_mm: SMatrix<T, 3, 3>,
    /// `r_m`, the memory of `psi_f y_f` (mm^2/s^3).
    pub r_m: SVector<T, 3>,
    /// The filtered model-error regressor `psi_f` (mm/s^2).
    pub psi_f: SVector<T, 3>,
}

impl<T: Real, const N: usize> ModelErrorMemory<T, N> {
    /// No data.
    pub fn empty() -> Self {
        Self {
            q_wm: SMatrix::zeros(),
            q_mm: SMatrix::zeros(),
            r_m: SVector::zeros(),
            psi_f: SVector::zeros(),
        }
    }

    /// Whether every number is finite.
    pub(super) fn is_finite(&self) -> bool {
        all_finite(self.q_wm.as_slice())
            && all_finite(self.q_mm.as_slice())
            && all_finite(self.r_m.as_slice())
            && all_finite(self.psi_f.as_slice())
    }
}

/// The scales of the three columns: the nominal `a1`, `a0`, `b0`, with 1 for a coefficient of
/// 0 (`b0` is never 0).
pub(super) fn column_scale<T: Real>(model: &NominalModel<T>) -> SVector<T, 3> {
    let or_one = |x: T| if x == T::zero() { T::one() } else { x };
    SVector::from([or_one(model.a1), or_one(model.a0), or_one(model.b0)])
}

/// The result of step 4': `S`, `r_S`, `X` and `z`.
pub struct Eliminated<T, const N: usize> {
    /// The Schur complement `S = Q_ww - Q_wm P^-1 Q_mw` (s), symmetric.
    pub s: SMatrix<T, N, N>,
    /// `r_S = r_w - Q_wm P^-1 r_m` (mm/s).
    pub r_s: SVector<T, N>,
    /// `X = P^-1 Q_mw` (s^2/mm: `X W` is dimensionless).
    pub x: SMatrix<T, 3, N>,
    /// `z = P^-1 r_m` (dimensionless).
    pub z: SVector<T, 3>,
}

impl<T: Real, const N: usize> CompositeLaw<T, N> {
    /// The model-error regressor `psi = s [-a1 v_m, -a0 x_m, b0 u_m]` (mm/s^2) of a residual
    /// (zero on an interval left out).
    #[inline]
    pub(super) fn model_regressor(&self, parts: &Residual<T, N>) -> SVector<T, 3> {
        if parts.phi.is_none() {
            return SVector::zeros();
        }
        let [v_m, x_m, u_m] = parts.means;
        let k = column_scale(&self.model);
        // -a1 v_m, -a0 x_m, and b0 u_m - a1 v_m - a0 x_m (the nominal model's x'' - F)
        let (c1, c0) = (-k[0] * v_m, -k[1] * x_m);
        SVector::from([c1, c0, k[2] * u_m + c1 + c0]) * parts.s
    }

    /// Steps 2' and 3': feeds `psi` into its filter and the memory, after
    /// [`CompositeLaw::accumulate`] has updated `phi_f` and `y_f` in `memory`.
    #[inline]
    pub fn accumulate_model_errors(
        &self,
        model: &mut ModelErrorMemory<T, N>,
        memory: &CompositeMemory<T, N>,
        psi: &SVector<T, 3>,
    ) {
        // psi_f = a psi_f + (1 - a) psi
        model.psi_f = model.psi_f * self.pole + psi * self.gain;
        // Q_wm = d Q_wm + Ts phi_f psi_f^T;  Q_mm = d Q_mm + Ts psi_f psi_f^T;
        // r_m = d r_m + Ts psi_f y_f
        model.q_wm = model.q_wm * self.decay + memory.phi_f * model.psi_f.transpose() * self.ts;
        model.q_mm = model.q_mm * self.decay + model.psi_f * model.psi_f.transpose() * self.ts;
        model.r_m = model.r_m * self.decay + model.psi_f * (self.ts * memory.y_f);
    }

    /// Step 4': the model errors eliminated from the joint memory by block elimination.
    #[inline]
    pub fn eliminate(
        &self,
        memory: &CompositeMemory<T, N>,
        model: &ModelErrorMemory<T, N>,
    ) -> Eliminated<T, N> {
        let trace = model.q_mm.trace();
        let nothing = Eliminated {
            s: memory.q,
            r_s: memory.r,
            x: SMatrix::zeros(),
            z: SVector::zeros(),
        };
        if trace <= T::zero() {
            // no model-error data yet (or a non-finite one, which the caller catches)
            return nothing;
        }
        // P = Q_mm + eps (diag(Q_mm) + eps tr(Q_mm) I)
        let Some(ch) = regularised_cholesky(&model.q_mm) else {
            // P is positive definite; only a non-finite Q_mm fails here
            return Eliminated {
                s: SMatrix::from_element(c(f64::NAN)),
                ..nothing
            };
        };
        let x = ch.solve(&model.q_wm.transpose());
        let z = ch.solve(&model.r_m);
        // S = Q_ww - Q_wm X, made exactly symmetric (rounding breaks it by an ulp)
        let s = memory.q - model.q_wm * x;
        let s = (s + s.transpose()) * c::<T>(0.5);
        let r_s = memory.r - model.q_wm * z;
        Eliminated { s, r_s, x, z }
    }

    /// Steps 4' to 7' with the weights `w` (mm/s^2): the data term's direction
    /// `g kappa M zeta_S` (mm/s^2, before `Ts L`) and the telemetry, with the model errors
    /// `[da1, da0, db0]` estimated at `w`.
    #[inline]
    pub fn joint_data_term(
        &self,
        memory: &CompositeMemory<T, N>,
        model: &ModelErrorMemory<T, N>,
        w: &SVector<T, N>,
    ) -> (SVector<T, N>, CompositeTelemetry<T>) {
        let e = self.eliminate(memory, model);
        let (direction, mut telemetry) = self.data_term_for(&e.s, &e.r_s, w);
        telemetry.model_errors = Some(self.model_errors(&e));
        (direction, telemetry)
    }

    /// Step 9': the correction `u' - u` (V) of the law's output `u` (V) for the estimated errors
    /// `[da1, da0, db0]` (1/s, 1/s^2, mm/(V s^2)), the excitation `lambda_min` (s) of the
    /// eliminated memory (which gives the ramp `g_c`), the sample `x` (mm) and the feedback
    /// velocity `v` (mm/s):
    /// `g_c ((b0 u + da1_c v + da0_c x) / (b0 + db0_c) - u)`, the estimates bounded by
    /// [`COMPENSATION_BOUND`] times the nominal coefficients.
    #[inline]
    pub fn compensation(&self, errors: [T; 3], lambda_min: T, u: T, x: T, v: T) -> T {
        let blend = (lambda_min * self.inv_gate_threshold).clamp(T::zero(), T::one());
        if blend == T::zero() {
            return T::zero();
        }
        let bound = |d: T, nominal: T| {
            let b = nominal.abs() * c::<T>(COMPENSATION_BOUND);
            d.clamp(-b, b)
        };
        let m = &self.model;
        let [da1, da0, db0] = errors;
        let (da1, da0, db0) = (bound(da1, m.a1), bound(da0, m.a0), bound(db0, m.b0));
        // u_c = (b0 u + da1 x' + da0 x) / (b0 + db0)
        let u_c = (m.b0 * u + da1 * v + da0 * x) / (m.b0 + db0);
        (u_c - u) * blend
    }

    /// Step 8': the joint least-squares estimate of the model errors,
    /// `[da1, da0, db0] (1/s, 1/s^2, mm/(V s^2))`, from the eliminated memory `e`.
    #[inline]
    pub fn model_errors(&self, e: &Eliminated<T, N>) -> [T; 3] {
        // W_S = S^-1 r_S (regularised like P);  rho' = z - X W_S
        let w_s = if e.s.trace() > T::zero() {
            match regularised_cholesky(&e.s) {
                Some(ch) => ch.solve(&e.r_s),
                None => SVector::from_element(c(f64::NAN)),
            }
        } else {
            SVector::zeros()
        };
        let rho = e.z - e.x * w_s;
        // back from the columns [c1, c0, cb + c1 + c0] to [c1, c0, cb]:
        // rho_a1 = rho'_0 + rho'_2, rho_a0 = rho'_1 + rho'_2, rho_b0 = rho'_2
        let k = column_scale(&self.model);
        [
            (rho[0] + rho[2]) * k[0],
            (rho[1] + rho[2]) * k[1],
            rho[2] * k[2],
        ]
    }
}
