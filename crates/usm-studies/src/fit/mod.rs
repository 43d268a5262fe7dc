//! The least-squares weights of the jump-basis network for a friction model (Fig. 4 of the
//! paper): the best `W` such that `F(v) ~ W . Phi(v / v_s) sign(v)`, eq. (3)-(5), over a
//! velocity signal, a velocity range or the velocities a traced run visited.
//!
//! The fit solves the continuous problem
//!
//! ```text
//! min_W  integral over s of ( F(v(s)) - W . Phi(v(s)) sign(v(s)) )^2 ds / |S|
//! ```
//!
//! with `s` the time `t` of the signal `v = sin(2 pi t)`, `t` in [0, 1] s (the input of
//! Fig. 4), or the velocity `v` itself for a range. The rows of the least-squares system are the
//! nodes of a composite Gauss-Legendre rule on panels graded towards each end of the pieces on
//! which the integrand is smooth (the Stribeck term of eq. (2) changes on a scale of
//! `1 / beta1` = 0.05 mm/s next to `v = 0`), each row weighted by the square root of its
//! quadrature weight; nalgebra's SVD solves it. The basis is the controller's own,
//! [`ismc_nn::JumpBasis`], evaluated at `v / v_s` as the controller's `v_s` setting does.

mod args;
mod error;
mod format;
mod input;
mod lsq;
pub mod measure;
mod outcome;
mod quadrature;
mod report;
mod run;
#[cfg(test)]
mod tests;

pub use args::{FitArgs, VelocityRange, VsChoice, parse_nodes, parse_time};
pub use error::FitError;
pub use lsq::Network;
pub use lsq::{
    Errors, PAPER_VS, PAPER_WEIGHTS, VS_GRID_PER_DECADE, VS_SEARCH_FROM, VS_SEARCH_TO, VsSearch,
    errors, fit_weights, network, paper_direction, paper_friction, search_vs,
};
pub use outcome::{FitOutcome, FitReport};
pub use quadrature::{Domain, Quadrature, RANGE_MAX_SPEED, RANGE_MIN_WIDTH};
pub use report::{chart, json, text};
pub use run::run;
