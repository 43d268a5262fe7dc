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
//!   the sample at `t_k`, held over `[t_k, t_k + Ts)`. The robust term is off (`km = 0`), except
//!   inside a boundary layer `phi`, where `km sat(theta/phi) = (km/phi) theta` is linear: the loop
//!   is then analysed at `km0` and (as [`AtKmMax`]) at `km_max`. The weights `W` are frozen at
//!   `W(0)`: with `W(0) = 0`, or with the network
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
//! `L(1)`, at zero frequency, is evaluated too, and a margin the frequency scan does not find is
//! looked for on the closed loop's spectral radius with the gains scaled (1 dB steps, 120 dB
//! either way).
//!
//! An unstable loop (a pole on or outside the unit circle) is a result, not a failure: it is
//! said so, and its margins and sensitivity peak, which measure a distance to instability, are
//! none.
//!
//! When the controller's model is not the scenario's `[plant]`, the same law is closed around
//! the plant as well ([`ActualPlant`]): the loop a run simulates.

mod linearise;
mod margins;
mod result;
mod sampled;
#[cfg(test)]
mod tests;
mod text;

pub use linearise::{MAX_ANALYSED_DELAY, analyze};
pub use margins::{Margins, margins};
pub use result::{ActualPlant, AnalysedPlant, Analysis, AtKmMax, LoopFigures, Pole};
pub use sampled::{SampledLoop, eigenvalues, zoh};
