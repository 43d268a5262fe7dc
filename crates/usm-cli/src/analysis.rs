//! `usm-cli analyze`: the exact linear sampled loop a scenario's controller closes, its
//! closed-loop poles, its gain and phase margins and its sensitivity peak.
//!
//! # The loop analysed
//!
//! - **Plant**: the controller's nominal model `x'' = -a1 x' - a0 x + b0 u` of eq. (1): for
//!   ISMC-NN and ISMC its `model` (which defaults to the scenario's `[plant]`), for the PID its
//!   `feedforward` model when it has one, else the scenario's `[plant]`. It is discretised
//!   exactly with a zero-order hold at the controller's `Ts`: `[Ad Bd; 0 1] = exp([A B; 0 0] Ts)`.
//! - **Delays**: the sensor's `delay` (on the position and on a measured velocity) and the
//!   actuator's `delay`, in samples: in a scalar loop on a linear plant both are a delay of the
//!   plant's input by their sum, one state per sample.
//! - **Velocity**: measured (through the PID's `derivative_cutoff_hz` low-pass if set), or the
//!   filtered differentiator `v_k = p v_(k-1) + (1 - p) (x_k - x_(k-1)) / Ts` of
//!   [`ismc_nn::Differentiator`].
//! - **ISMC-NN and ISMC**: the law of eq. (22) as [`ismc_nn::BacksteppingLaw::terms`] computes
//!   it, with the integral `z_k = z_(k-1) + Ts (e_(k-1) + e_k) / 2` (trapezoid) and `u_k` from
//!   the sample at `t_k`, held over `[t_k, t_k + Ts)`. The robust gain is `km = 0` (the switching
//!   term is off) and the weights `W` are frozen at `W(0)`: with `W(0) = 0`, or with the network
//!   fed the reference velocity (`friction_velocity = "reference"`, a feed-forward), the network
//!   term does not enter the loop. With `km = 0` and `W` frozen the law is a PID plus
//!   feed-forward (see [`ismc_nn::BacksteppingLaw`]).
//! - **PID**: `u = kp e + I_k + kd (c x_d' - v)` with `I_k = I_(k-1) + ki Ts e_k` (backward
//!   Euler), as [`ismc_nn::Pid`] runs it.
//!
//! Not in the linear loop (they are not linear, or not dynamics): output limits and the
//! anti-windup, the PID's `integral_limit`, the actuator's limits and dead zone, the sensor's
//! quantisation and noise, friction, disturbances and injected faults.
//!
//! # Margins
//!
//! The loop is broken at the plant input: `L(z) = -C (zI - M)^-1 N`, where the loop's state
//! `xi` obeys `xi_(k+1) = M xi_k + N u_k` and the controller outputs `u_k = C xi_k`; the closed
//! loop is `xi_(k+1) = (M + N C) xi_k` and `det(zI - M - N C) = det(zI - M) (1 + L(z))`.
//! `L(e^(j w Ts))` is evaluated on a logarithmic grid from `1e-6` times the Nyquist frequency
//! `pi / Ts` up to it, and every crossing is refined by bisection:
//!
//! - gain margin: the smallest factor `g > 1` by which the controller's output may be scaled
//!   before a closed-loop pole reaches the unit circle, `g = -1 / L` where `L` is real and
//!   negative (in dB; none, "inf", when `L` never crosses the negative real axis between -1
//!   and 0); the gain reduction margin is the largest such `g < 1`, which a conditionally
//!   stable loop has (the PID of configs/realistic.toml, with its velocity estimator: -33 dB);
//! - phase margin: `180 deg + arg L` at the crossover `|L| = 1` where it is smallest;
//! - sensitivity peak: `Ms = max |1 / (1 + L)|`.
//!
//! An unstable loop (a pole on or outside the unit circle) is a result, not a failure: it is
//! said so, and its margins and sensitivity peak, which measure a distance to instability, are
//! none.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

use ismc_nn::{
    Differentiator, FrictionVelocity, LowPass, NominalModel, SlidingVariables, VelocitySource,
};

use crate::parse::{ScenarioError, Source};
use crate::runner;
use crate::scenario::{ControllerKind, Scenario};

/// The most samples of sensor plus actuator delay `analyze` handles (each is a state of the
/// loop).
pub const MAX_ANALYSED_DELAY: usize = 200;

/// Points of the frequency grid per decade.
const GRID_PER_DECADE: usize = 2000;
/// Decades of the frequency grid below the Nyquist frequency.
const GRID_DECADES: usize = 6;

/// A closed-loop pole.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Pole {
    /// The pole in the z-plane `[re, im]`.
    pub z: [f64; 2],
    /// Its s-plane equivalent `ln(z) / Ts` `[re, im]` (rad/s); none for `z = 0`.
    pub s: Option<[f64; 2]>,
    /// Natural frequency `wn = |s|` (rad/s).
    pub wn: Option<f64>,
    /// Damping ratio `zeta = -Re(s) / |s|`.
    pub zeta: Option<f64>,
}

impl Pole {
    fn new(z: Complex<f64>, ts: f64) -> Self {
        let (s, wn, zeta) = if z.norm() == 0.0 {
            (None, None, None)
        } else {
            let s = z.ln() / ts;
            let wn = s.norm();
            let zeta = if wn > 0.0 { -s.re / wn } else { 1.0 };
            (Some([s.re, s.im]), Some(wn), Some(zeta))
        };
        Self {
            z: [z.re, z.im],
            s,
            wn,
            zeta,
        }
    }

    /// `|z|`.
    pub fn radius(&self) -> f64 {
        self.z[0].hypot(self.z[1])
    }
}

/// The nominal plant the loop was analysed on, and where it came from.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnalysedPlant {
    /// The scenario key it was taken from: `controller.ismc-nn.model`, `controller.pid.feedforward`
    /// or `plant` (the default of the first, and the PID's plant without a feed-forward model).
    pub source: String,
    /// `a1` (1/s).
    pub a1: f64,
    /// `a0` (1/s^2).
    pub a0: f64,
    /// `b0` (mm/(V s^2)).
    pub b0: f64,
}

/// What `usm-cli analyze` reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Analysis {
    /// The scenario's name.
    pub scenario: String,
    /// The controller analysed.
    pub controller: ControllerKind,
    /// Its sample time `Ts` (s).
    pub ts: f64,
    /// The nominal plant, discretised with a zero-order hold at `Ts`.
    pub plant: AnalysedPlant,
    /// Whether every closed-loop pole is strictly inside the unit circle.
    pub stable: bool,
    /// Every closed-loop pole, slowest (smallest `wn`) first, the poles at `z = 0` last.
    pub poles: Vec<Pole>,
    /// Gain margin (dB) at the plant input: how much the loop gain may grow; none when it may
    /// grow without bound, or when the loop is unstable.
    pub gain_margin_db: Option<f64>,
    /// The frequency of that phase crossover (rad/s).
    pub gain_margin_w: Option<f64>,
    /// Gain reduction margin (dB, negative): how much the loop gain may shrink; none when it
    /// may shrink to 0, or when the loop is unstable.
    pub gain_reduction_margin_db: Option<f64>,
    /// The frequency of that phase crossover (rad/s).
    pub gain_reduction_margin_w: Option<f64>,
    /// Phase margin (deg) at the plant input; none when `|L|` never crosses 1, or when the loop
    /// is unstable.
    pub phase_margin_deg: Option<f64>,
    /// The gain crossover frequency of the phase margin (rad/s).
    pub phase_margin_w: Option<f64>,
    /// The sensitivity peak `Ms = max |1 / (1 + L)|`; none when the loop is unstable.
    pub sensitivity_peak: Option<f64>,
    /// The frequency of the peak (rad/s).
    pub sensitivity_peak_w: Option<f64>,
    /// What the linear loop leaves out, in words.
    pub assumptions: Vec<String>,
}

/// The loop `xi_(k+1) = M xi_k + N u_k`, `u_k = C xi_k` (the controller's output), broken at
/// the plant input.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledLoop {
    /// Sample time (s).
    pub ts: f64,
    /// `M`: the loop's transition with the plant input held at 0.
    pub m: DMatrix<f64>,
    /// `N`: how the plant input enters the state.
    pub n: DVector<f64>,
    /// `C`: the controller's output from the state.
    pub c: DVector<f64>,
    /// The plant input's delay (samples): the sensor's and the actuator's.
    pub delay: usize,
    /// The same loop without the delay, whose transfer times `z^-delay` is the loop's: the
    /// frequency response is computed from it (a delay of `n` samples would make each point
    /// of it an `n`-dimensional solve).
    core: Option<Box<SampledLoop>>,
}

impl SampledLoop {
    /// The closed loop's transition matrix `M + g N C`, the controller's output scaled by `g`.
    pub fn closed(&self, g: f64) -> DMatrix<f64> {
        &self.m + &self.n * self.c.transpose() * g
    }

    /// The loop transfer `L = -C (zI - M)^-1 N` at `z = e^(j w Ts)`, `w` in rad/s; none where
    /// `zI - M` is singular (an open-loop pole on the unit circle at `w`).
    pub fn loop_gain(&self, w: f64) -> Option<Complex<f64>> {
        if let Some(core) = &self.core {
            let delay = Complex::from_polar(1.0, -w * self.ts * self.delay as f64);
            return core.loop_gain(w).map(|l| l * delay);
        }
        let z = Complex::from_polar(1.0, w * self.ts);
        let dim = self.m.nrows();
        let a = DMatrix::from_fn(dim, dim, |i, j| {
            let d = if i == j { z } else { Complex::new(0.0, 0.0) };
            d - Complex::new(self.m[(i, j)], 0.0)
        });
        let b = DVector::from_fn(dim, |i, _| Complex::new(self.n[i], 0.0));
        let x = a.lu().solve(&b)?;
        let l = -(0..dim)
            .map(|i| x[i] * self.c[i])
            .fold(Complex::new(0.0, 0.0), |acc, t| acc + t);
        l.is_finite().then_some(l)
    }
}

/// The eigenvalues of a real square matrix, or none if the iteration does not converge.
pub fn eigenvalues(a: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    if a.nrows() == 0 {
        return Some(Vec::new());
    }
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    let schur = nalgebra::linalg::Schur::try_new(a.clone(), f64::EPSILON, 100_000)?;
    Some(schur.complex_eigenvalues().iter().copied().collect())
}

/// The zero-order-hold discretisation `(Ad, Bd)` of `x'' = -a1 x' - a0 x + b0 u` at `ts` (s),
/// state `[x, x']`: the exponential of the augmented matrix `[A B; 0 0] ts`. None when it is
/// not finite (coefficients so large that the transition over one sample overflows).
pub fn zoh(
    model: &NominalModel<f64>,
    ts: f64,
) -> Option<(nalgebra::Matrix2<f64>, nalgebra::Vector2<f64>)> {
    let aug = nalgebra::Matrix3::new(
        0.0, 1.0, 0.0, //
        -model.a0, -model.a1, model.b0, //
        0.0, 0.0, 0.0,
    ) * ts;
    let e = expm(&aug)?;
    Some((
        nalgebra::Matrix2::new(e[(0, 0)], e[(0, 1)], e[(1, 0)], e[(1, 1)]),
        nalgebra::Vector2::new(e[(0, 2)], e[(1, 2)]),
    ))
}

/// `exp(a)` by scaling and squaring: `a / 2^s` with norm <= 1/2, its Taylor series to 20 terms
/// (a truncation below 1e-25), squared `s` times. None when `a` or the result is not finite.
fn expm(a: &nalgebra::Matrix3<f64>) -> Option<nalgebra::Matrix3<f64>> {
    // the largest absolute row sum bounds every induced norm that matters here
    let norm = (0..3)
        .map(|i| (0..3).map(|j| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if !norm.is_finite() {
        return None;
    }
    let squarings = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    if squarings > 1000 {
        return None;
    }
    let b = a / 2f64.powi(squarings);
    let mut term = nalgebra::Matrix3::identity();
    let mut sum = term;
    for k in 1..=20 {
        term = term * b / f64::from(k);
        sum += term;
    }
    for _ in 0..squarings {
        sum = sum * sum;
    }
    sum.iter().all(|x: &f64| x.is_finite()).then_some(sum)
}

/// A linear expression in the loop's state and the plant input (the last coefficient).
type Expr = DVector<f64>;

/// Builds the loop's matrices one signal at a time.
struct Builder {
    /// State dimension.
    dim: usize,
    /// The next state, row by row.
    next: Vec<Option<Expr>>,
}

impl Builder {
    fn new(dim: usize) -> Self {
        Self {
            dim,
            next: vec![None; dim],
        }
    }
    fn zero(&self) -> Expr {
        DVector::zeros(self.dim + 1)
    }
    fn state(&self, i: usize) -> Expr {
        let mut e = self.zero();
        e[i] = 1.0;
        e
    }
    fn input(&self) -> Expr {
        let mut e = self.zero();
        e[self.dim] = 1.0;
        e
    }
    fn set(&mut self, i: usize, e: Expr) {
        self.next[i] = Some(e);
    }
    /// A delay line of `n` states from `first`: returns `signal` delayed by `n` samples.
    fn delay(&mut self, signal: Expr, first: usize, n: usize) -> Expr {
        if n == 0 {
            return signal;
        }
        self.set(first, signal);
        for j in 1..n {
            let prev = self.state(first + j - 1);
            self.set(first + j, prev);
        }
        self.state(first + n - 1)
    }
    fn finish(self, ts: f64, output: &Expr) -> SampledLoop {
        let dim = self.dim;
        let mut m = DMatrix::zeros(dim, dim);
        let mut n = DVector::zeros(dim);
        for (i, row) in self.next.iter().enumerate() {
            // every state is given its next value below; an unset one stays 0
            if let Some(row) = row {
                for j in 0..dim {
                    m[(i, j)] = row[j];
                }
                n[i] = row[dim];
            }
        }
        let c = DVector::from_fn(dim, |i, _| output[i]);
        SampledLoop {
            ts,
            m,
            n,
            c,
            delay: 0,
            core: None,
        }
    }
}

/// The controller's linear part, as a function of the measured position, the controller's
/// velocity and the loop's controller states.
enum Law {
    /// ISMC-NN / ISMC: `u = cx x + cv v + cz z` (V), from eq. (22) with the reference at 0.
    Ismc { cx: f64, cv: f64, cz: f64 },
    /// PID: `u = -kp x - kd v + I`, `I_k = I_(k-1) - ki Ts x_k`.
    Pid { kp: f64, ki: f64, kd: f64 },
}

/// How the controller obtains its velocity.
enum Velocity {
    /// Measured, optionally through a low-pass with pole `p`.
    Measured(Option<f64>),
    /// The filtered differentiator with pole `p`.
    Estimated(f64),
}

/// The linear sampled loop of `law` on `model` at `ts`, with the delays (samples); none when
/// the plant's transition is not finite ([`zoh`]).
fn build_loop(
    model: &NominalModel<f64>,
    ts: f64,
    law: &Law,
    velocity: &Velocity,
    sensor_delay: usize,
    actuator_delay: usize,
) -> Option<SampledLoop> {
    let delay = sensor_delay + actuator_delay;
    let mut full = realise(model, ts, law, velocity, sensor_delay, actuator_delay)?;
    if delay > 0 {
        full.delay = delay;
        full.core = Some(Box::new(realise(model, ts, law, velocity, 0, 0)?));
    }
    Some(full)
}

/// The loop's matrices, the delay as states.
fn realise(
    model: &NominalModel<f64>,
    ts: f64,
    law: &Law,
    velocity: &Velocity,
    sensor_delay: usize,
    actuator_delay: usize,
) -> Option<SampledLoop> {
    // The sensor delays every measured signal alike: from the controller's output to what it
    // measures, that is the same transfer as a delay of the plant's input (the plant is linear
    // and time-invariant), and the loop is a scalar one. So the sensor's delay joins the
    // actuator's in one delay line: the loop's realisation stays minimal (a delay line on
    // both the position and the velocity would add poles at z = 0 that nothing excites).
    let input_delay = sensor_delay + actuator_delay;
    // state: x, v | the input's delay line | filter | integral
    let act = 2;
    let filter = act + input_delay;
    let has_filter = !matches!(velocity, Velocity::Measured(None));
    let integral = filter + usize::from(has_filter);
    // a PID without integral action has no integral state (it would be a pole at z = 1 that
    // nothing drives)
    let has_integral = !matches!(*law, Law::Pid { ki, .. } if ki == 0.0);
    let dim = integral + usize::from(has_integral);
    let mut b = Builder::new(dim);

    let (ad, bd) = zoh(model, ts)?;
    let u_plant = {
        let u = b.input();
        b.delay(u, act, input_delay)
    };
    let (x, v) = (b.state(0), b.state(1));
    let x_next = &x * ad[(0, 0)] + &v * ad[(0, 1)] + &u_plant * bd[0];
    let v_next = &x * ad[(1, 0)] + &v * ad[(1, 1)] + &u_plant * bd[1];
    b.set(0, x_next);
    b.set(1, v_next);

    let x_m = x;
    let v_c = match *velocity {
        Velocity::Measured(filter_pole) => {
            let v_m = v;
            match filter_pole {
                None => v_m,
                Some(p) => {
                    // y_k = p y_(k-1) + (1 - p) v_k
                    let y = b.state(filter) * p + v_m * (1.0 - p);
                    b.set(filter, y.clone());
                    y
                }
            }
        }
        Velocity::Estimated(p) => {
            // v_k = p v_(k-1) + g (x_k - x_(k-1)), g = (1 - p) / Ts, as v_k = r_k + g x_k with
            // r_(k+1) = p v_k - g x_k = p r_k + g (p - 1) x_k
            let g = (1.0 - p) / ts;
            let r = b.state(filter);
            let v_est = &r + &x_m * g;
            b.set(filter, &r * p + &x_m * (g * (p - 1.0)));
            v_est
        }
    };

    let output = match *law {
        Law::Ismc { cx, cv, cz } => {
            // z_k = z_(k-1) + Ts (e_(k-1) + e_k) / 2, as z_k = q_k + Ts e_k / 2 with
            // q_(k+1) = z_k + Ts e_k / 2 = q_k + Ts e_k (e = x_m, the reference at 0)
            let q = b.state(integral);
            let z = &q + &x_m * (ts / 2.0);
            b.set(integral, &q + &x_m * ts);
            &x_m * cx + &v_c * cv + z * cz
        }
        Law::Pid { kp, ki, kd } => {
            // e = x_d - x = -x_m; I_k = I_(k-1) + ki Ts e_k; u = kp e + I_k + kd (0 - v)
            let pd = -&x_m * kp - v_c * kd;
            if has_integral {
                let i_prev = b.state(integral);
                let i = &i_prev - &x_m * (ki * ts);
                b.set(integral, i.clone());
                pd + i
            } else {
                pd
            }
        }
    };
    Some(b.finish(ts, &output))
}

/// Analyses `scenario` under `kind` (see the module's documentation). `base_dir` is where a
/// CSV reference's relative path starts (the scenario is checked as `run` checks it).
///
/// # Errors
/// A [`ScenarioError`] when the scenario cannot be run, or its loop has no linearisation.
pub fn analyze<const N: usize>(
    scenario: &Scenario<N>,
    source: &Source,
    kind: ControllerKind,
    base_dir: &Path,
) -> Result<Analysis, ScenarioError> {
    runner::check(scenario, source, kind, base_dir)?;
    let mut resolved = scenario.clone();
    resolved.controller.kind = kind;
    let name = resolved.name.clone();
    resolved.resolve(&name, base_dir);
    let s = &resolved;
    let sensor_delay = s.sensor.delay;
    let actuator_delay = s.actuator.delay;
    if sensor_delay + actuator_delay > MAX_ANALYSED_DELAY {
        return Err(source.error_at(
            "sensor.delay",
            format!(
                "found a sensor delay of {sensor_delay} and an actuator delay of \
                 {actuator_delay} samples: analyze handles at most {MAX_ANALYSED_DELAY} \
                 samples of delay in all (each sample of delay is a state of the loop)"
            ),
        ));
    }
    let mut assumptions = Vec::new();
    let plant_model = NominalModel {
        a1: s.plant.a1,
        a0: s.plant.a0,
        b0: s.plant.b0,
    };
    let missing = |section: &str| {
        source.error_at(
            &format!("controller.{section}"),
            format!("is missing: controller {kind} needs its settings in [controller.{section}]"),
        )
    };
    let (ts, model, plant_source, law, velocity) = match kind {
        ControllerKind::IsmcNn | ControllerKind::Ismc => {
            let mut config = s
                .controller
                .ismc_nn
                .map(|c| c.config)
                .ok_or_else(|| missing("ismc-nn"))?;
            if kind == ControllerKind::Ismc {
                config = config.without_network();
            }
            let network_in_loop = config.friction_velocity == FrictionVelocity::Feedback
                && config.w0.iter().any(|w| *w != 0.0);
            if network_in_loop {
                return Err(source.error_at(
                    "controller.ismc-nn.w0",
                    format!(
                        "found {:?} with friction_velocity = \"feedback\": the network term \
                         W.Phi(v) sign(v) then depends on the feedback velocity and jumps at \
                         v = 0, so the loop has no linearisation; expected w0 = 0, \
                         friction_velocity = \"reference\" (the network as a feed-forward), \
                         or --controller ismc (the network off)",
                        config.w0.as_slice()
                    ),
                ));
            }
            let built = config.build().map_err(|e| {
                source.error_at("controller.ismc-nn", format!("cannot be built: {e}"))
            })?;
            let law = built.law();
            let g = *law.gains();
            // u of eq. (22) with the reference at 0 (e = x, e' = v), km = 0 and W frozen out
            // of the loop: linear in (x, v, z); its coefficients are the law's own numbers.
            let u = |x: f64, v: f64, z: f64| {
                let sv = SlidingVariables::new(&g, x, v, z);
                law.terms(x, v, 0.0, v, 0.0, 0.0, &sv).total()
            };
            let law = Law::Ismc {
                cx: u(1.0, 0.0, 0.0),
                cv: u(0.0, 1.0, 0.0),
                cz: u(0.0, 0.0, 1.0),
            };
            assumptions.push(
                "the robust term is off (km = 0) and the weights W are frozen: the network \
                 term is outside the loop"
                    .to_owned(),
            );
            let velocity = match config.velocity {
                VelocitySource::Measured => Velocity::Measured(None),
                VelocitySource::Estimated { cutoff_hz } => Velocity::Estimated(
                    Differentiator::new(cutoff_hz, config.ts)
                        .map_err(|e| {
                            source.error_at(
                                "controller.ismc-nn.velocity.estimated.cutoff_hz",
                                e.to_string(),
                            )
                        })?
                        .pole(),
                ),
            };
            let model = *built.law().model();
            let plant_source = if scenario
                .controller
                .ismc_nn
                .is_some_and(|c| c.model.is_some())
            {
                "controller.ismc-nn.model"
            } else {
                "plant"
            };
            (config.ts, model, plant_source, law, velocity)
        }
        ControllerKind::Pid => {
            let config = s.controller.pid.ok_or_else(|| missing("pid"))?;
            let velocity = match (config.velocity, config.derivative_cutoff_hz) {
                (VelocitySource::Measured, None) => Velocity::Measured(None),
                (VelocitySource::Measured, Some(f)) => Velocity::Measured(Some(
                    LowPass::new("derivative_cutoff_hz", f, config.ts)
                        .map_err(|e| {
                            source.error_at("controller.pid.derivative_cutoff_hz", e.to_string())
                        })?
                        .pole(),
                )),
                (VelocitySource::Estimated { cutoff_hz }, _) => Velocity::Estimated(
                    Differentiator::new(cutoff_hz, config.ts)
                        .map_err(|e| {
                            source.error_at(
                                "controller.pid.velocity.estimated.cutoff_hz",
                                e.to_string(),
                            )
                        })?
                        .pole(),
                ),
            };
            let (model, plant_source) = match config.feedforward {
                Some(m) => (m, "controller.pid.feedforward"),
                None => (plant_model, "plant"),
            };
            if config.integral_limit.is_some() {
                assumptions.push("the PID's integral_limit is not in the linear loop".to_owned());
            }
            let law = Law::Pid {
                kp: config.kp,
                ki: config.ki,
                kd: config.kd,
            };
            (config.ts, model, plant_source, law, velocity)
        }
    };
    assumptions.push(
        "not in the linear loop: output limits and anti-windup, the actuator's limits and dead \
         zone, the sensor's quantisation and noise, friction, disturbances, faults"
            .to_owned(),
    );
    let Some(sampled) = build_loop(&model, ts, &law, &velocity, sensor_delay, actuator_delay)
    else {
        return Err(source.error_at(
            &format!("controller.{}.ts", section(kind)),
            format!(
                "found {ts} s, at which the nominal plant's transition over one sample \
                 (a1 = {}, a0 = {}, b0 = {}) is not finite: expected a smaller ts or smaller \
                 model coefficients",
                model.a1, model.a0, model.b0
            ),
        ));
    };
    let closed = sampled.closed(1.0);
    let Some(eig) = eigenvalues(&closed) else {
        return Err(source.error_at(
            &format!("controller.{}", section(kind)),
            "the closed loop's poles could not be computed (its matrix is not finite or its \
             eigenvalue iteration did not converge): expected finite gains and model",
        ));
    };
    let mut poles: Vec<Pole> = eig.into_iter().map(|z| Pole::new(z, ts)).collect();
    poles.sort_by(|a, b| {
        let key = |p: &Pole| (p.wn.unwrap_or(f64::INFINITY), p.z[1]);
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let stable = poles.iter().all(|p| p.radius() < 1.0);
    let mut analysis = Analysis {
        scenario: s.name.clone(),
        controller: kind,
        ts,
        plant: AnalysedPlant {
            source: plant_source.to_owned(),
            a1: model.a1,
            a0: model.a0,
            b0: model.b0,
        },
        stable,
        poles,
        gain_margin_db: None,
        gain_margin_w: None,
        gain_reduction_margin_db: None,
        gain_reduction_margin_w: None,
        phase_margin_deg: None,
        phase_margin_w: None,
        sensitivity_peak: None,
        sensitivity_peak_w: None,
        assumptions,
    };
    if stable {
        let m = margins(&sampled);
        analysis.gain_margin_db = m.gain_up.map(|(g, _)| 20.0 * g.log10());
        analysis.gain_margin_w = m.gain_up.map(|(_, w)| w);
        analysis.gain_reduction_margin_db = m.gain_down.map(|(g, _)| 20.0 * g.log10());
        analysis.gain_reduction_margin_w = m.gain_down.map(|(_, w)| w);
        analysis.phase_margin_deg = m.phase.map(|(p, _)| p);
        analysis.phase_margin_w = m.phase.map(|(_, w)| w);
        analysis.sensitivity_peak = m.sensitivity.map(|(p, _)| p);
        analysis.sensitivity_peak_w = m.sensitivity.map(|(_, w)| w);
    }
    Ok(analysis)
}

/// The scenario section of a controller's settings.
fn section(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::IsmcNn | ControllerKind::Ismc => "ismc-nn",
        ControllerKind::Pid => "pid",
    }
}

/// The margins of a loop, each with its frequency (rad/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Margins {
    /// The smallest gain factor > 1 that puts a pole on the unit circle.
    pub gain_up: Option<(f64, f64)>,
    /// The largest gain factor < 1 that does.
    pub gain_down: Option<(f64, f64)>,
    /// The smallest phase margin (deg) over the gain crossovers.
    pub phase: Option<(f64, f64)>,
    /// `max |1 / (1 + L)|`.
    pub sensitivity: Option<(f64, f64)>,
}

/// Bisection of a sign change of `f` on `[a, b]` (`f(a)` and `f(b)` of opposite signs).
fn bisect(mut a: f64, mut b: f64, f: impl Fn(f64) -> Option<f64>) -> f64 {
    let Some(mut fa) = f(a) else { return a };
    for _ in 0..100 {
        let mid = 0.5 * (a + b);
        if mid <= a || mid >= b {
            break;
        }
        let Some(fm) = f(mid) else { break };
        if (fm < 0.0) == (fa < 0.0) {
            a = mid;
            fa = fm;
        } else {
            b = mid;
        }
    }
    0.5 * (a + b)
}

/// The loop's margins from its frequency response at the plant input.
pub fn margins(sampled: &SampledLoop) -> Margins {
    let nyquist = std::f64::consts::PI / sampled.ts;
    let points = GRID_PER_DECADE * GRID_DECADES;
    let w_min = nyquist * 10f64.powi(-(GRID_DECADES as i32));
    let grid: Vec<(f64, Complex<f64>)> = (0..=points)
        .filter_map(|i| {
            let w = if i == points {
                nyquist
            } else {
                w_min * (nyquist / w_min).powf(i as f64 / points as f64)
            };
            sampled.loop_gain(w).map(|l| (w, l))
        })
        .collect();
    let mut out = Margins::default();
    // the gain factors g = -1 / L where L is real and negative, with their frequencies
    let mut crossings: Vec<(f64, f64)> = Vec::new();
    let im = |w: f64| sampled.loop_gain(w).map(|l| l.im);
    let log_mag = |w: f64| sampled.loop_gain(w).map(|l| l.norm().ln());
    for pair in grid.windows(2) {
        let ((w0, l0), (w1, l1)) = (pair[0], pair[1]);
        // phase crossover: L real and negative (at the Nyquist frequency L is real: below)
        if w1 < nyquist && (l0.im < 0.0) != (l1.im < 0.0) && (l0.re < 0.0 || l1.re < 0.0) {
            let w = bisect(w0, w1, im);
            if let Some(l) = sampled.loop_gain(w)
                && l.re < 0.0
            {
                crossings.push((1.0 / l.norm(), w));
            }
        }
        // gain crossover: |L| = 1
        if (l0.norm() < 1.0) != (l1.norm() < 1.0) {
            let w = bisect(w0, w1, log_mag);
            if let Some(l) = sampled.loop_gain(w) {
                let pm = 180.0 + l.arg().to_degrees();
                let pm = if pm > 180.0 { pm - 360.0 } else { pm };
                if out.phase.is_none_or(|(p, _)| pm < p) {
                    out.phase = Some((pm, w));
                }
            }
        }
    }
    if let Some(&(w, l)) = grid.last()
        && w == nyquist
        && l.re < 0.0
    {
        crossings.push((1.0 / l.norm(), w));
    }
    for (g, w) in crossings {
        if !(g.is_finite() && g > 0.0) {
            continue;
        }
        if g > 1.0 && out.gain_up.is_none_or(|(u, _)| g < u) {
            out.gain_up = Some((g, w));
        }
        if g < 1.0 && out.gain_down.is_none_or(|(d, _)| g > d) {
            out.gain_down = Some((g, w));
        }
    }
    // sensitivity peak: the grid's maximum, refined by golden-section search between its
    // neighbours
    let sens = |w: f64| sampled.loop_gain(w).map(|l| 1.0 / (l + 1.0).norm());
    if let Some((i, _)) = grid
        .iter()
        .enumerate()
        .map(|(i, (_, l))| (i, 1.0 / (l + 1.0).norm()))
        .filter(|(_, s)| s.is_finite())
        .max_by(|a, b| a.1.total_cmp(&b.1))
    {
        let (mut a, mut b) = (
            grid[i.saturating_sub(1)].0,
            grid[(i + 1).min(grid.len() - 1)].0,
        );
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let c = b - phi * (b - a);
            let d = a + phi * (b - a);
            if sens(c).unwrap_or(0.0) > sens(d).unwrap_or(0.0) {
                b = d;
            } else {
                a = c;
            }
        }
        let w_best = 0.5 * (a + b);
        let at_grid = (grid[i].0, 1.0 / (grid[i].1 + 1.0).norm());
        let refined = sens(w_best).map(|s| (s, w_best));
        out.sensitivity = Some(match refined {
            Some((s, w)) if s >= at_grid.1 => (s, w),
            _ => (at_grid.1, at_grid.0),
        });
    }
    out
}

/// A number in the report: 4 significant digits.
fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".to_owned();
    }
    let a = x.abs();
    if (1e-3..1e6).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.3e}")
    }
}

impl Analysis {
    /// The report as text, for a person.
    pub fn to_text(&self) -> String {
        let mut t = String::new();
        let _ = writeln!(
            t,
            "{}: {}, the linear sampled loop at Ts = {} s",
            self.scenario, self.controller, self.ts
        );
        let p = &self.plant;
        let _ = writeln!(
            t,
            "plant: a1 = {} 1/s, a0 = {} 1/s^2, b0 = {} mm/(V s^2), with a zero-order hold",
            p.a1, p.a0, p.b0
        );
        let why = match (p.source.as_str(), self.controller) {
            ("plant", ControllerKind::Pid) => " (the PID has no feedforward model)",
            ("plant", _) => " (controller.ismc-nn.model is unset and defaults to it)",
            _ => "",
        };
        let _ = writeln!(t, "       from {}{why}", p.source);
        for a in &self.assumptions {
            t.push_str(&wrap(&format!("assumed: {a}"), 96, "       "));
        }
        let outside = self.poles.iter().filter(|p| p.radius() >= 1.0).count();
        let _ = writeln!(t);
        if self.stable {
            let _ = writeln!(
                t,
                "closed-loop poles ({}): stable, all inside the unit circle",
                self.poles.len()
            );
        } else {
            let _ = writeln!(
                t,
                "closed-loop poles ({}): UNSTABLE, {outside} on or outside the unit circle \
                 (marked *)",
                self.poles.len()
            );
        }
        let _ = writeln!(
            t,
            "  {:>24}  {:>28}  {:>10}  {:>7}",
            "z", "s = ln(z)/Ts (rad/s)", "wn (rad/s)", "zeta"
        );
        for pole in &self.poles {
            let z = format!(
                "{} {} {}i",
                num(pole.z[0]),
                sign(pole.z[1]),
                num(pole.z[1].abs())
            );
            let (s, wn, zeta) = match (pole.s, pole.wn, pole.zeta) {
                (Some(s), Some(wn), Some(zeta)) => (
                    format!("{} {} {}i", num(s[0]), sign(s[1]), num(s[1].abs())),
                    num(wn),
                    format!("{zeta:.3}"),
                ),
                _ => ("-inf (z = 0)".to_owned(), "-".to_owned(), "-".to_owned()),
            };
            let mark = if pole.radius() >= 1.0 { "*" } else { " " };
            let _ = writeln!(t, "{mark} {z:>24}  {s:>28}  {wn:>10}  {zeta:>7}");
        }
        let _ = writeln!(t);
        if !self.stable {
            let _ = writeln!(
                t,
                "margins and sensitivity peak: not defined, the closed loop is unstable"
            );
            return t;
        }
        let _ = writeln!(t, "loop broken at the plant input:");
        match (self.gain_margin_db, self.gain_margin_w) {
            (Some(db), Some(w)) => {
                let _ = writeln!(
                    t,
                    "  gain margin            {} dB at {} rad/s (the gain may grow {}-fold)",
                    num(db),
                    num(w),
                    num(10f64.powf(db / 20.0))
                );
            }
            _ => {
                let _ = writeln!(
                    t,
                    "  gain margin            inf (no gain increase makes the loop unstable)"
                );
            }
        }
        if let (Some(db), Some(w)) = (self.gain_reduction_margin_db, self.gain_reduction_margin_w) {
            let _ = writeln!(
                t,
                "  gain reduction margin  {} dB at {} rad/s (unstable below {} times the gain)",
                num(db),
                num(w),
                num(10f64.powf(db / 20.0))
            );
        }
        match (self.phase_margin_deg, self.phase_margin_w) {
            (Some(pm), Some(w)) => {
                let _ = writeln!(
                    t,
                    "  phase margin           {} deg at {} rad/s",
                    num(pm),
                    num(w)
                );
            }
            _ => {
                let _ = writeln!(t, "  phase margin           inf (|L| never crosses 1)");
            }
        }
        if let (Some(ms), Some(w)) = (self.sensitivity_peak, self.sensitivity_peak_w) {
            let _ = writeln!(
                t,
                "  sensitivity peak Ms    {} at {} rad/s (max |1/(1+L)|)",
                num(ms),
                num(w)
            );
        }
        t
    }
}

/// `text` wrapped at `width` columns, the lines after the first indented by `indent`.
fn wrap(text: &str, width: usize, indent: &str) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.len() + 1 + word.len() > width {
            out.push_str(&line);
            out.push('\n');
            line = indent.to_owned();
        } else if !line.is_empty() && line != indent {
            line.push(' ');
        }
        line.push_str(word);
    }
    out.push_str(&line);
    out.push('\n');
    out
}

fn sign(x: f64) -> char {
    if x < 0.0 { '-' } else { '+' }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ismc_nn::{Controller, IsmcNnConfig, Measurement, PidConfig, Reference};
    use std::collections::VecDeque;

    const TS: f64 = 1e-4;

    /// A pure delay of `n` samples from rest (zeros).
    struct Delay(VecDeque<f64>);
    impl Delay {
        fn new(n: usize) -> Self {
            Self(std::iter::repeat_n(0.0, n).collect())
        }
        fn push(&mut self, x: f64) -> f64 {
            self.0.push_back(x);
            self.0.pop_front().unwrap_or(x)
        }
    }

    /// The controller itself, stepped on the ZOH plant with the sensor's delay on what it
    /// measures and the actuator's on what it outputs, from rest, with a known input
    /// disturbance `d_k` added to its output, against the loop's matrices iterated from the zero
    /// state with the same `d_k`: the same outputs `u_k`, sample for sample.
    fn same_as_the_controller<C: Controller<f64>>(
        controller: &C,
        model: &NominalModel<f64>,
        sampled: &SampledLoop,
        sensor_delay: usize,
        actuator_delay: usize,
    ) {
        let (ad, bd) = zoh(model, TS).expect("finite");
        let mut p = nalgebra::Vector2::zeros();
        let mut state = controller.initial_state();
        let (mut dx, mut dv, mut du) = (
            Delay::new(sensor_delay),
            Delay::new(sensor_delay),
            Delay::new(actuator_delay),
        );
        let mut xi = DVector::<f64>::zeros(sampled.m.nrows());
        let (mut peak, mut worst) = (0.0_f64, 0.0_f64);
        for k in 0..400 {
            let d = 0.01 * (0.05 * k as f64).sin() + if k >= 50 { 0.02 } else { 0.0 };
            let (xm, vm) = (dx.push(p[0]), dv.push(p[1]));
            let out = controller.step(
                &mut state,
                &Reference {
                    x: 0.0,
                    v: 0.0,
                    a: 0.0,
                },
                &Measurement { x: xm, v: Some(vm) },
            );
            let u = ismc_nn::Telemetry::u(&out);
            let u_loop = sampled.c.dot(&xi);
            peak = peak.max(u.abs());
            worst = worst.max((u - u_loop).abs());
            let u_plant = du.push(u + d);
            p = ad * p + bd * u_plant;
            xi = &sampled.m * &xi + &sampled.n * (u_loop + d);
        }
        assert!(peak > 1e-3, "the test moved the loop: {peak}");
        // rounding only: a different order of operations or integral rule differs by percents
        assert!(
            worst <= 1e-10 * peak,
            "the controller and the loop's matrices differ by {worst} V (peak {peak} V)"
        );
    }

    fn ismc_law(config: &IsmcNnConfig<f64, 3>) -> Law {
        let built = config.build().expect("valid");
        let law = built.law();
        let g = *law.gains();
        let u = |x: f64, v: f64, z: f64| {
            let sv = SlidingVariables::new(&g, x, v, z);
            law.terms(x, v, 0.0, v, 0.0, 0.0, &sv).total()
        };
        Law::Ismc {
            cx: u(1.0, 0.0, 0.0),
            cv: u(0.0, 1.0, 0.0),
            cz: u(0.0, 0.0, 1.0),
        }
    }

    #[test]
    fn the_loop_is_the_ismc_as_it_runs() {
        let model = NominalModel::<f64>::paper();
        // km = 0 as the analysis assumes: its rate gamma (> 0) too small to move it
        let mut config = IsmcNnConfig::paper().without_network();
        config.gamma = 1e-300;
        let law = ismc_law(&config);
        for (sd, ad) in [(0, 0), (2, 1)] {
            let sampled =
                build_loop(&model, TS, &law, &Velocity::Measured(None), sd, ad).expect("finite");
            same_as_the_controller(&config.build().expect("valid"), &model, &sampled, sd, ad);
        }
        let mut estimated = config;
        estimated.velocity = VelocitySource::Estimated { cutoff_hz: 800.0 };
        let pole = Differentiator::new(800.0, TS).expect("valid").pole();
        for (sd, ad) in [(0, 0), (1, 3)] {
            let sampled =
                build_loop(&model, TS, &law, &Velocity::Estimated(pole), sd, ad).expect("finite");
            same_as_the_controller(&estimated.build().expect("valid"), &model, &sampled, sd, ad);
        }
    }

    #[test]
    fn the_loop_is_the_pid_as_it_runs() {
        let model = NominalModel::<f64>::paper();
        let config = PidConfig::new(151.77, 25304.0, 0.26275);
        let law = Law::Pid {
            kp: config.kp,
            ki: config.ki,
            kd: config.kd,
        };
        let sampled =
            build_loop(&model, TS, &law, &Velocity::Measured(None), 1, 2).expect("finite");
        same_as_the_controller(&config.build().expect("valid"), &model, &sampled, 1, 2);
        let mut filtered = config;
        filtered.derivative_cutoff_hz = Some(1500.0);
        let p = LowPass::new("f", 1500.0, TS).expect("valid").pole();
        let sampled =
            build_loop(&model, TS, &law, &Velocity::Measured(Some(p)), 0, 0).expect("finite");
        same_as_the_controller(&filtered.build().expect("valid"), &model, &sampled, 0, 0);
        let mut estimated = config;
        estimated.velocity = VelocitySource::Estimated { cutoff_hz: 700.0 };
        let p = Differentiator::new(700.0, TS).expect("valid").pole();
        let sampled = build_loop(&model, TS, &law, &Velocity::Estimated(p), 2, 0).expect("finite");
        same_as_the_controller(&estimated.build().expect("valid"), &model, &sampled, 2, 0);
        // without integral action: no integral state, and still the PID as it runs
        let pd = PidConfig::new(151.77, 0.0, 0.26275);
        let law = Law::Pid {
            kp: pd.kp,
            ki: 0.0,
            kd: pd.kd,
        };
        let sampled =
            build_loop(&model, TS, &law, &Velocity::Measured(None), 0, 1).expect("finite");
        assert_eq!(sampled.m.nrows(), 3);
        same_as_the_controller(&pd.build().expect("valid"), &model, &sampled, 0, 1);
    }

    /// The ZOH of `b0 / ((s - p1)(s - p2))` with distinct real poles in closed form: the
    /// position's response to a unit step held over one sample, from rest, is
    /// `b0 / (p1 p2) + b0 / (p1 - p2) (e^(p1 Ts) / p1 - e^(p2 Ts) / p2)`, and the state
    /// transition's trace is `e^(p1 Ts) + e^(p2 Ts)`, its determinant `e^(-a1 Ts)`.
    #[test]
    fn zoh_against_the_closed_form() {
        let m = NominalModel::<f64>::paper();
        let disc = (m.a1 * m.a1 - 4.0 * m.a0).sqrt();
        let (p1, p2) = ((-m.a1 + disc) / 2.0, (-m.a1 - disc) / 2.0);
        for ts in [1e-5, 1e-4, 1e-3, 1e-2] {
            let (ad, bd) = zoh(&m, ts).expect("finite");
            let (e1, e2) = ((p1 * ts).exp(), (p2 * ts).exp());
            let x1 = m.b0 / (p1 * p2) + m.b0 / (p1 - p2) * (e1 / p1 - e2 / p2);
            let v1 = m.b0 / (p1 - p2) * (e1 - e2);
            // the closed form cancels two terms of about b0 / (p1 p2) = 20 mm/V at small ts
            let tol = 1e-10 * x1.abs() + 1e-14 * (m.b0 / (p1 * p2)).abs();
            assert!((bd[0] - x1).abs() <= tol, "{ts}: {} vs {x1}", bd[0]);
            assert!(
                (bd[1] - v1).abs() <= 1e-10 * v1.abs(),
                "{ts}: {} vs {v1}",
                bd[1]
            );
            assert!((ad.trace() - (e1 + e2)).abs() < 1e-12);
            assert!((ad.determinant() - (-m.a1 * ts).exp()).abs() < 1e-12);
        }
    }

    /// The exponential of a rotation by 50 rad (many squarings) beside a decay: cos, sin and
    /// e^-3; an overflowing one is none, not inf.
    #[test]
    fn matrix_exponential() {
        let (theta, lambda) = (50.0_f64, 3.0_f64);
        let a = nalgebra::Matrix3::new(0.0, theta, 0.0, -theta, 0.0, 0.0, 0.0, 0.0, -lambda);
        let e = expm(&a).expect("finite");
        let exact = nalgebra::Matrix3::new(
            theta.cos(),
            theta.sin(),
            0.0,
            -theta.sin(),
            theta.cos(),
            0.0,
            0.0,
            0.0,
            (-lambda).exp(),
        );
        assert!((e - exact).abs().max() < 1e-12, "{e} vs {exact}");
        assert_eq!(expm(&(nalgebra::Matrix3::identity() * 1e300)), None);
        assert_eq!(expm(&(nalgebra::Matrix3::identity() * f64::NAN)), None);
    }

    /// The largest pole radius of the closed loop with the controller's output scaled by `g`.
    fn radius(sampled: &SampledLoop, g: f64) -> f64 {
        eigenvalues(&sampled.closed(g))
            .expect("converges")
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    /// At the gain margins found on the frequency grid, the closed loop recomputed by its
    /// eigenvalues has a pole on the unit circle; a little inside them it is stable, a little
    /// outside unstable. At the phase margin, the loop rotated by that phase (the matrix
    /// `M + e^(-j pm) N C`) has the eigenvalue `e^(j w_c Ts)`.
    #[test]
    fn margins_against_the_eigenvalues() {
        let model = NominalModel::<f64>::paper();
        let pid = Law::Pid {
            kp: 341.55,
            ki: 85400.0,
            kd: 0.41457,
        };
        let p = Differentiator::new(700.0, TS).expect("valid").pole();
        let ismc = ismc_law(&IsmcNnConfig::paper());
        let loops = [
            build_loop(&model, TS, &pid, &Velocity::Estimated(p), 0, 0).expect("finite"),
            build_loop(&model, TS, &pid, &Velocity::Measured(None), 1, 1).expect("finite"),
            build_loop(&model, TS, &ismc, &Velocity::Measured(None), 0, 0).expect("finite"),
            build_loop(&model, TS, &ismc, &Velocity::Estimated(p), 0, 2).expect("finite"),
        ];
        for (i, sampled) in loops.iter().enumerate() {
            assert!(radius(sampled, 1.0) < 1.0, "loop {i} is stable");
            let m = margins(sampled);
            let (g, _) = m.gain_up.expect("a finite gain margin");
            assert!((radius(sampled, g) - 1.0).abs() < 1e-6, "loop {i}: {g}");
            assert!(radius(sampled, g * 0.999) < 1.0, "loop {i}: {g}");
            assert!(radius(sampled, g * 1.001) > 1.0, "loop {i}: {g}");
            if let Some((g, _)) = m.gain_down {
                assert!((radius(sampled, g) - 1.0).abs() < 1e-6, "loop {i}: {g}");
                assert!(radius(sampled, g * 1.001) < 1.0, "loop {i}: {g}");
                assert!(radius(sampled, g * 0.999) > 1.0, "loop {i}: {g}");
            }
            let (pm, wc) = m.phase.expect("a phase margin");
            assert!(pm > 0.0 && pm < 180.0, "loop {i}: {pm}");
            let rot = Complex::from_polar(1.0, -pm.to_radians());
            let dim = sampled.m.nrows();
            let rotated = DMatrix::from_fn(dim, dim, |r, c| {
                Complex::new(sampled.m[(r, c)], 0.0) + rot * (sampled.n[r] * sampled.c[c])
            });
            let eig = rotated
                .schur()
                .eigenvalues()
                .expect("a complex matrix has complex eigenvalues");
            let target = Complex::from_polar(1.0, wc * TS);
            let nearest = eig
                .iter()
                .map(|z| (z - target).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-6, "loop {i}: nearest {nearest}");
        }
    }

    /// z = 0 has no s-plane equivalent; a real negative z is an oscillation at the Nyquist
    /// frequency; z = e^(s Ts) gives s back.
    #[test]
    fn poles_in_the_s_plane() {
        let p = Pole::new(Complex::new(0.0, 0.0), TS);
        assert_eq!((p.s, p.wn, p.zeta), (None, None, None));
        let s = Complex::new(-300.0, 400.0);
        let p = Pole::new((s * TS).exp(), TS);
        let [re, im] = p.s.expect("s");
        assert!(
            (re + 300.0).abs() < 1e-6 && (im - 400.0).abs() < 1e-6,
            "{re} {im}"
        );
        assert!((p.wn.expect("wn") - 500.0).abs() < 1e-6);
        assert!((p.zeta.expect("zeta") - 0.6).abs() < 1e-9);
        let p = Pole::new(Complex::new(-0.5, 0.0), TS);
        let [re, im] = p.s.expect("s");
        assert!((re - 0.5f64.ln() / TS).abs() < 1e-6);
        assert!((im - std::f64::consts::PI / TS).abs() < 1e-6);
    }
}
