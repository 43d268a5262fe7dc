//! Classical fourth-order Runge-Kutta with a fixed number of substeps per controller sample.

use super::IntegratorStats;

/// Fixed-step RK4: each controller sample `[t_k, t_k + Ts]` is split into `substeps` equal
/// substeps `h = Ts / substeps`, with `u` held (docs/design.md §2; default 10 substeps).
///
/// ```text
/// k1 = f(t, y)
/// k2 = f(t + h/2, y + h/2 k1)
/// k3 = f(t + h/2, y + h/2 k2)
/// k4 = f(t + h, y + h k3)
/// y <- y + h/6 (k1 + 2 k2 + 2 k3 + k4)
/// ```
///
/// Discontinuities (the `sign(v)` jump of eq. (2), the edges of the Karnopp stick band, a step
/// disturbance) are stepped across: the substep that contains one has a local error of order
/// `h * jump` instead of `h^5`, and no step is ever refined. The method is stable on the
/// negative real axis for `h |lambda| <= 2.78`; the simulator checks `h` against the plant's
/// and the friction's stiffness when built (docs/design.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rk4 {
    /// Substeps per controller sample, `>= 1`.
    pub substeps: u32,
}

impl Rk4 {
    /// Advances `y` from `t0` to `t1` in `substeps` equal substeps; the substep boundaries are
    /// `t0 + i (t1 - t0) / substeps` (computed from `i`, so they do not drift), the last is `t1`.
    pub fn advance<const N: usize, F>(
        &self,
        f: &mut F,
        t0: f64,
        t1: f64,
        y: &mut [f64; N],
        stats: &mut IntegratorStats,
    ) where
        F: FnMut(f64, &[f64; N]) -> [f64; N],
    {
        let n = self.substeps.max(1);
        let span = t1 - t0;
        let mut t = t0;
        for i in 1..=n {
            let t_next = if i == n {
                t1
            } else {
                t0 + span * f64::from(i) / f64::from(n)
            };
            *y = rk4_step(f, t, y, t_next - t);
            t = t_next;
        }
        stats.steps += u64::from(n);
        stats.rhs_evals += 4 * u64::from(n);
    }
}

/// One RK4 step of size `h` from `(t, y)`.
pub fn rk4_step<const N: usize, F>(f: &mut F, t: f64, y: &[f64; N], h: f64) -> [f64; N]
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let axpy = |a: f64, x: &[f64; N]| -> [f64; N] { core::array::from_fn(|i| y[i] + a * x[i]) };
    // k1 = f(t, y)
    let k1 = f(t, y);
    // k2 = f(t + h/2, y + h/2 k1)
    let k2 = f(t + 0.5 * h, &axpy(0.5 * h, &k1));
    // k3 = f(t + h/2, y + h/2 k2)
    let k3 = f(t + 0.5 * h, &axpy(0.5 * h, &k2));
    // k4 = f(t + h, y + h k3)
    let k4 = f(t + h, &axpy(h, &k3));
    // y + h/6 (k1 + 2 k2 + 2 k3 + k4)
    core::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
}
