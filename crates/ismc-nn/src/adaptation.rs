//! The adaptive laws of the network weights and the robust gain, eq. (20), (21), (25), as
//! corrected in docs/design.md §1, made discrete by explicit Euler.

use nalgebra::SVector;

use crate::error::{ConfigError, Problem, check};
use crate::real::{Real, c, to_f64};

/// The discrete adaptive laws, with every rate multiplied by `Ts` once:
///
/// ```text
/// W_(k+1)  = (1 - Ts Lambda) W_k + Ts L Phi sign(v) theta          eq. (20), (25)
/// km_(k+1) = proj_[0, km_max]((1 - Ts km_leak) km_k + Ts gamma |theta|)   eq. (21)
/// ```
///
/// Eq. (25) as printed drops `theta`; docs/design.md §1 restores it. `Lambda = 0` gives eq. (20).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Adaptation<T, const N: usize> {
    /// `Ts L` (1/s): `W` (mm/s^2) moves by `Ts L Phi theta`, `theta` in mm/s.
    ts_l: SVector<T, N>,
    /// `1 - Ts lambda_i`, each in [0, 1].
    w_decay: SVector<T, N>,
    /// Whether any `lambda_i` is non-zero (without leakage, `W * 1` is skipped: it is exact).
    leaky: bool,
    /// `Ts gamma` (1/s): `km` (mm/s^2) moves by `Ts gamma |theta|`, `theta` in mm/s.
    ts_gamma: T,
    /// `1 - Ts km_leak`, in [0, 1].
    km_decay: T,
    /// Whether `km_leak` is non-zero (without leakage, `km * 1` is skipped: it is exact).
    km_leaky: bool,
    /// The projection bound on `km` (mm/s^2), infinite when none.
    km_max: T,
}

/// The settings of the adaptive laws, as `IsmcNnConfig` holds them (its fields of the same
/// names give their units).
pub(crate) struct AdaptationSettings<T: Real, const N: usize> {
    /// The adaptation rates `L` of eq. (20) (1/s^2).
    pub l: SVector<T, N>,
    /// The weights' leakage `Lambda` of eq. (25) (1/s).
    pub lambda: SVector<T, N>,
    /// The initial weights `W0` (mm/s^2).
    pub w0: SVector<T, N>,
    /// The robust gain's adaptation rate `gamma` of eq. (21) (1/s^2).
    pub gamma: T,
    /// The robust gain's leakage `km_leak` (1/s).
    pub km_leak: T,
    /// The initial robust gain `km0` (mm/s^2).
    pub km0: T,
    /// The projection bound on `km` (mm/s^2), if any.
    pub km_max: Option<T>,
}

impl<T: Real, const N: usize> Adaptation<T, N> {
    /// Validates the adaptation parameters `config` at sample time `ts` (s).
    pub(crate) fn new(config: &AdaptationSettings<T, N>, ts: T) -> Result<Self, ConfigError> {
        for i in 0..N {
            check::non_negative("l", config.l[i]).map_err(|e| e.at(i))?;
            check::euler_rate("lambda", config.lambda[i], ts).map_err(|e| e.at(i))?;
            check::finite("w0", config.w0[i]).map_err(|e| e.at(i))?;
        }
        let gamma = check::positive("gamma", config.gamma)?;
        let km_leak = check::euler_rate("km_leak", config.km_leak, ts)?;
        let km0 = check::non_negative("km0", config.km0)?;
        let km_max = match config.km_max {
            Some(max) => {
                let max = check::positive("km_max", max)?;
                if km0 > max {
                    return Err(ConfigError::new(
                        "km0",
                        to_f64(km0),
                        Problem::Above {
                            other: "km_max",
                            bound: to_f64(max),
                        },
                    ));
                }
                max
            }
            None => c(f64::INFINITY),
        };
        Ok(Self {
            ts_l: config.l * ts,
            w_decay: config.lambda.map(|lambda| T::one() - ts * lambda),
            leaky: config.lambda.iter().any(|lambda| *lambda != T::zero()),
            ts_gamma: ts * gamma,
            km_decay: T::one() - ts * km_leak,
            km_leaky: km_leak != T::zero(),
            km_max,
        })
    }

    /// One Euler step of the adaptive laws from `W_k`, `km_k`, the basis `Phi`, `sign(v)` and
    /// `theta` (mm/s); returns `(W_(k+1), km_(k+1))`.
    #[inline]
    pub(crate) fn advance(
        &self,
        w: &SVector<T, N>,
        km: T,
        phi: &SVector<T, N>,
        sign_v: T,
        theta: T,
    ) -> (SVector<T, N>, T) {
        // W' = L Phi sign(v) theta - Lambda W
        let drive = sign_v * theta;
        let step = self.ts_l.component_mul(phi) * drive;
        let w_next = if self.leaky {
            w.component_mul(&self.w_decay) + step
        } else {
            w + step
        };
        // km' = gamma |theta| - km_leak km, projected onto [0, km_max]
        let km_kept = if self.km_leaky {
            self.km_decay * km
        } else {
            km
        };
        let km_next = (km_kept + self.ts_gamma * theta.abs()).clamp(T::zero(), self.km_max);
        (w_next, km_next)
    }
}
