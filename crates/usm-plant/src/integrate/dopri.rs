//! Adaptive Dormand-Prince 5(4) that lands exactly on every controller sample boundary.

use super::IntegratorStats;

// Dormand & Prince (1980), the RK5(4)7M tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// error weights: fifth-order minus embedded fourth-order weights
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Adaptive Dormand-Prince 5(4) with local extrapolation (the fifth-order solution is kept).
///
/// Error control per step, over the state components `i`:
///
/// ```text
/// err = sqrt(mean_i (e_i / (atol + rtol max(|y_i|, |y_new_i|)))^2),  e = h sum_j E_j k_j
/// accept if err <= 1;  h_new = h clamp(0.9 err^(-1/5), 0.2, 5)   (no growth right after a rejection)
/// ```
///
/// Every controller sample is integrated from `t_k` to exactly `t_k + Ts`: the last step is
/// shortened to land on the boundary (and stretched by up to 1% rather than leave a sliver).
/// The first stage is re-evaluated at each boundary because `u` changes there; the step-size
/// proposal carries over.
///
/// Discontinuities (`sign(v)` in eq. (2), the Karnopp band's edges, a step disturbance): a
/// step across one fails the error test, and the step shrinks towards the jump until it
/// reaches `h_min`; a step at `h_min` is accepted whatever its error (counted in
/// [`IntegratorStats::forced`]), with a local error of order `h_min * jump`. So the integrator
/// never stalls, and a chattering (Filippov sliding) phase costs at most `Ts / h_min` steps
/// per sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DormandPrince {
    /// Relative tolerance, `> 0`.
    pub rtol: f64,
    /// Absolute tolerance (in each state's unit: mm, mm/s, and the friction state's), `> 0`.
    pub atol: f64,
    /// Minimum step (s), `> 0`.
    pub h_min: f64,
    /// The current step-size proposal (s); 0 before the first step (then the first proposal
    /// is the whole sample).
    pub h: f64,
}

impl DormandPrince {
    /// A fresh integrator.
    pub fn new(rtol: f64, atol: f64, h_min: f64) -> Self {
        Self {
            rtol,
            atol,
            h_min,
            h: 0.0,
        }
    }

    /// Advances `y` from `t0` to exactly `t1`.
    pub fn advance<const N: usize, F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        y: &mut [f64; N],
        stats: &mut IntegratorStats,
    ) where
        F: FnMut(f64, &[f64; N]) -> [f64; N],
    {
        let span = t1 - t0;
        if span <= 0.0 {
            return;
        }
        let mut h_prop = if self.h > 0.0 { self.h } else { span };
        let mut t = t0;
        // k1 at the boundary: u changed, so the FSAL stage of the last sample is stale
        let mut k1 = f(t, y);
        stats.rhs_evals += 1;
        let mut rejected_last = false;
        loop {
            let remaining = t1 - t;
            let mut h = h_prop.max(self.h_min);
            // at the minimum step: accepted whatever its error (also when shortened below)
            let at_min = h <= self.h_min;
            let last = h >= remaining * 0.99;
            if last {
                h = remaining;
            }
            let (y_new, k7, err) = self.trial(f, t, y, &k1, h);
            stats.rhs_evals += 6;
            let err_ok = err <= 1.0;
            if err_ok || at_min {
                if !err_ok {
                    stats.forced += 1;
                }
                stats.steps += 1;
                *y = y_new;
                k1 = k7;
                // h_new = h clamp(0.9 err^(-1/5), 0.2, 5)
                let mut fac = if err > 0.0 {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                } else {
                    5.0
                };
                if rejected_last {
                    fac = fac.min(1.0);
                }
                rejected_last = false;
                let h_next = (h * fac).max(self.h_min);
                if last {
                    // a shortened last step says little about the step size: keep the
                    // proposal unless this step asks for a smaller one
                    self.h = if err_ok && fac >= 1.0 {
                        h_prop.max(h_next)
                    } else {
                        h_prop.min(h_next)
                    };
                    break;
                }
                h_prop = h_next;
                t += h;
            } else {
                stats.rejected += 1;
                rejected_last = true;
                let fac = if err.is_finite() {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 1.0)
                } else {
                    0.2
                };
                h_prop = (h * fac).max(self.h_min);
            }
        }
    }

    /// One trial step: the fifth-order solution, the last stage (FSAL) and the error norm.
    fn trial<const N: usize, F>(
        &self,
        f: &mut F,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
    ) -> ([f64; N], [f64; N], f64)
    where
        F: FnMut(f64, &[f64; N]) -> [f64; N],
    {
        let k2 = f(
            t + C2 * h,
            &core::array::from_fn(|i| y[i] + h * A21 * k1[i]),
        );
        let k3 = f(
            t + C3 * h,
            &core::array::from_fn(|i| y[i] + h * (A31 * k1[i] + A32 * k2[i])),
        );
        let k4 = f(
            t + C4 * h,
            &core::array::from_fn(|i| y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])),
        );
        let k5 = f(
            t + C5 * h,
            &core::array::from_fn(|i| {
                y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
            }),
        );
        let k6 = f(
            t + h,
            &core::array::from_fn(|i| {
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
            }),
        );
        // y5 = y + h (b1 k1 + b3 k3 + b4 k4 + b5 k5 + b6 k6)
        let y5: [f64; N] = core::array::from_fn(|i| {
            y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        });
        let k7 = f(t + h, &y5);
        let mut sum = 0.0;
        for i in 0..N {
            // e_i = h sum_j E_j k_j
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = self.atol + self.rtol * y[i].abs().max(y5[i].abs());
            sum += (e / sc) * (e / sc);
        }
        let err = (sum / N as f64).sqrt();
        // a non-finite trial counts as a failed one
        let err = if err.is_nan() { f64::INFINITY } else { err };
        (y5, k7, err)
    }
}
