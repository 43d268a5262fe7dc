//! The exact linear sampled loop: the nominal plant with a zero-order hold, the delays, the
//! velocity estimator and the controller's integral, as state-space matrices.

use ismc_nn::NominalModel;
use nalgebra::{Complex, DMatrix, DVector};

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
pub(super) fn expm(a: &nalgebra::Matrix3<f64>) -> Option<nalgebra::Matrix3<f64>> {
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
pub(super) enum Law {
    /// ISMC-NN / ISMC: `u = cx x + cv v + cz z` (V), from eq. (22) with the reference at 0.
    Ismc { cx: f64, cv: f64, cz: f64 },
    /// PID: `u = -kp x - kd v + I`, `I_k = I_(k-1) - ki Ts x_k`.
    Pid { kp: f64, ki: f64, kd: f64 },
}

/// How the controller obtains its velocity.
pub(super) enum Velocity {
    /// Measured, optionally through a low-pass with pole `p`.
    Measured(Option<f64>),
    /// The filtered differentiator with pole `p`.
    Estimated(f64),
}

/// The linear sampled loop of `law` on `model` at `ts`, with the delays (samples); none when
/// the plant's transition is not finite ([`zoh`]).
pub(super) fn build_loop(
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
