//! The paper scenario as one flat function: the floor that the product's runner is measured
//! against (`cargo bench`, group `scenario`).
//!
//! The same numerical scheme as the runner on `configs/paper.toml` (docs/design.md §2): at
//! sample `k`, the controller of eq. (22) with the adaptive laws (20), (21) from the exact state
//! at `t_k`; `u_k` held while RK4 integrates eq. (26) with friction eq. (2) (the paper's sign)
//! over `[t_k, t_k + Ts]` in 10 substeps, friction evaluated at every stage. Here there are no
//! traits, no settings to validate, no limits, no fault checks, no trace and no metrics beyond
//! `e_ss`: every number is the paper's, written in.
//!
//! Each formula is evaluated in the same order as the product evaluates it, with the same
//! functions (`exp` from the platform's libm, `sin_cos`), so that the two agree to the bit on
//! the paper scenario; a test (`tests/workspace/bare_loop.rs`) holds them to the last printed digit of
//! `e_ss`.

use core::f64::consts::TAU;

/// What the flat loop reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BareResult {
    /// `e_ss = max |x - x_d|` over `t >= 1 s` (mm).
    pub e_ss: f64,
    /// The weights `W` the last sample used (mm/s^2), as the runner's metrics report them.
    pub w: [f64; 3],
    /// The robust gain `km` the last sample used (mm/s^2).
    pub km: f64,
}

/// The paper scenario, `configs/paper.toml`: 5 s at `Ts = 1e-4` s (50001 samples).
pub fn paper_scenario() -> BareResult {
    run(50_001)
}

/// The paper scenario for `samples` controller samples (the last at `(samples - 1) Ts`).
pub fn run(samples: u64) -> BareResult {
    // Plant (26) and friction eq. (2), the paper's values and sign: F = +Fmag(v) sign(v).
    let (a1, a0, b0) = (202.0_f64, 248.4_f64, 4940.0_f64);
    let (alpha0, alpha1, alpha2, beta1, beta2) = (1.0_f64, 1.1_f64, 0.5_f64, 20.0_f64, 1.5_f64);
    // Above this |v|, alpha1 exp(-beta1 |v|) < ulp(alpha0) / 8 cannot change alpha0 + it.
    let stribeck_negligible_above = (8.0 * alpha1 / (alpha0.next_up() - alpha0)).ln() / beta1;
    // Controller, section IV-B.
    let (k1, k2, xi1, xi2) = (10.0_f64, 2000.0_f64, 800.0_f64, 700.0_f64);
    let ts = 1e-4_f64;
    let ts_l = [100.0 * ts, 200.0 * ts, 200.0 * ts];
    let ts_gamma = ts * 0.1;
    let (inv_b0, inv_b0k1) = (1.0 / b0, 1.0 / (b0 * k1));
    let half_ts = ts * 0.5;
    let substeps = 10_u32;
    let t_settle = 1.0;

    let sign = |x: f64| {
        if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        }
    };
    // x'' = -a1 x' - a0 x + b0 u + F(x'), as (x', x'')
    let rhs = |x: f64, v: f64, u: f64| -> (f64, f64) {
        let f_ext = -a1 * v - a0 * x + b0 * u;
        let s = v.abs();
        let coulomb_stribeck = if s > stribeck_negligible_above {
            alpha0
        } else {
            alpha0 + alpha1 * (-beta1 * s).exp()
        };
        let fmag = coulomb_stribeck - alpha2 * (-beta2 * s).exp_m1();
        (v, f_ext + fmag * sign(v))
    };

    let (mut x, mut v) = (0.0_f64, 0.0_f64);
    let (mut z, mut e_prev) = (0.0_f64, 0.0_f64);
    let mut w = [0.0_f64; 3];
    let mut km = 0.0_f64;
    let mut e_ss = 0.0_f64;
    let (mut w_used, mut km_used) = (w, km);
    for k in 0..samples {
        let t = k as f64 * ts;
        // x_d = sin(2 pi t) mm and its derivatives
        let (s, c) = (TAU * t).sin_cos();
        let (x_d, v_d, a_d) = (s, TAU * c, -TAU * TAU * s);

        // eq. (7)-(12), trapezoidal integral of e
        let e = x - x_d;
        let e_dot = v - v_d;
        if k > 0 {
            z += half_ts * (e_prev + e);
        }
        let sigma1 = k1 * e + k2 * z;
        let sigma2 = k1 * e_dot + k2 * e;
        let sigma2d = -xi1 * sigma1;
        let sigma2d_dot = -xi1 * sigma2;
        let theta = sigma2 - sigma2d;
        // eq. (3): phi_i = q^(i-1), q = 1 - exp(-|v|)
        let q = 1.0 - (-v.abs()).exp();
        let phi = [1.0, q, q * q];
        let sign_v = sign(v);
        let f_nn = w[0] * phi[0] + w[1] * phi[1] + w[2] * phi[2];
        // eq. (22)
        let model = (a1 * v + a0 * x + a_d) * inv_b0;
        let nn = -(f_nn * sign_v) * inv_b0;
        let robust = -(km * sign(theta)) * inv_b0;
        let surface = -(sigma1 + k2 * e_dot - sigma2d_dot + xi2 * theta) * inv_b0k1;
        let u = model + nn + robust + surface;
        (w_used, km_used) = (w, km);
        // eq. (20), (21), explicit Euler
        let drive = sign_v * theta;
        for i in 0..3 {
            w[i] += ts_l[i] * phi[i] * drive;
        }
        km = (km + ts_gamma * theta.abs()).max(0.0);
        e_prev = e;
        if t >= t_settle {
            e_ss = e_ss.max(e.abs());
        }

        // RK4, 10 substeps over [t_k, t_k + Ts], u held
        if k + 1 < samples {
            let t1 = (k + 1) as f64 * ts;
            let span = t1 - t;
            let mut ti = t;
            for i in 1..=substeps {
                let t_next = if i == substeps {
                    t1
                } else {
                    t + span * f64::from(i) / f64::from(substeps)
                };
                let h = t_next - ti;
                let (k1x, k1v) = rhs(x, v, u);
                let (k2x, k2v) = rhs(x + 0.5 * h * k1x, v + 0.5 * h * k1v, u);
                let (k3x, k3v) = rhs(x + 0.5 * h * k2x, v + 0.5 * h * k2v, u);
                let (k4x, k4v) = rhs(x + h * k3x, v + h * k3v, u);
                x += h / 6.0 * (k1x + 2.0 * (k2x + k3x) + k4x);
                v += h / 6.0 * (k1v + 2.0 * (k2v + k3v) + k4v);
                ti = t_next;
            }
        }
    }
    BareResult {
        e_ss,
        w: w_used,
        km: km_used,
    }
}
