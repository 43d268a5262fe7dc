//! The least-squares weights of the network, eq. (3)-(5), for a friction model over a
//! quadrature, and the search for the best `v_s`.

use super::error::FitError;
use super::quadrature::Quadrature;
use ismc_nn::JumpBasis;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use usm_plant::friction::{FrictionConfig, FrictionSign, sign};
use usm_scenario::MAX_NODES;

/// The weights the paper prints for Fig. 4: `W = [2, -2.68, 2.05]` (mm/s^2), 3 nodes.
pub const PAPER_WEIGHTS: [f64; 3] = [2.0, -2.68, 2.05];

/// The velocity scale (mm/s) of the paper's network, eq. (3): 1.
pub const PAPER_VS: f64 = 1.0;

/// `--vs auto` searches `v_s` from this fraction of the largest speed fitted ...
pub const VS_SEARCH_FROM: f64 = 1e-3;

/// ... to this multiple of it, on a log grid of [`VS_GRID_PER_DECADE`] points per decade,
/// then refines the best point by golden-section search between its neighbours.
pub const VS_SEARCH_TO: f64 = 1e2;

/// Points per decade of the coarse `v_s` grid.
pub const VS_GRID_PER_DECADE: usize = 8;

/// The network output with its sign, `F_NN(v) sign(v) = W . Phi(v / v_s) sign(v)` (eq. (4),
/// mm/s^2), with `weights.len()` nodes (1 to [`MAX_NODES`]) of the basis of eq. (3).
pub fn network(basis: &JumpBasis<f64>, weights: &[f64], v: f64) -> f64 {
    let phi = basis.eval::<MAX_NODES>(v);
    weights
        .iter()
        .zip(phi.iter())
        .map(|(w, p)| w * p)
        .sum::<f64>()
        * sign(v)
}

/// The maximum and RMS of `F(v) - F_NN(v) sign(v)` (mm/s^2): the RMS over the quadrature
/// (the continuous mean square), the maximum over the curve's points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Errors {
    /// `max |F - F_NN sign(v)|` (mm/s^2).
    pub max_error: f64,
    /// `sqrt(mean (F - F_NN sign(v))^2)` (mm/s^2).
    pub rms_error: f64,
}

/// The errors of the network `weights` at velocity scale `vs` (mm/s) against `friction`.
pub fn errors(
    friction: &dyn Fn(f64) -> f64,
    weights: &[f64],
    vs: f64,
    q: &Quadrature,
) -> Result<Errors, FitError> {
    let basis = basis(vs)?;
    let mean_square: f64 =
        q.v.iter()
            .zip(&q.w)
            .map(|(&v, w)| w * (friction(v) - network(&basis, weights, v)).powi(2))
            .sum();
    let error = |v: f64| (friction(v) - network(&basis, weights, v)).abs();
    let (k, mut max_error) =
        q.curve_v
            .iter()
            .map(|&v| error(v))
            .enumerate()
            .fold(
                (0, 0.0),
                |best, (k, e)| if e > best.1 { (k, e) } else { best },
            );
    if let Some(map) = q.map {
        // golden-section search for the maximum between the neighbours of the best point
        let n = q.curve_s.len();
        let (mut lo, mut hi) = (
            q.curve_s[k.saturating_sub(1)],
            q.curve_s[(k + 1).min(n - 1)],
        );
        let ratio = (5f64.sqrt() - 1.0) / 2.0;
        let (mut x1, mut x2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
        let (mut f1, mut f2) = (error(map(x1)), error(map(x2)));
        for _ in 0..200 {
            if hi - lo <= 1e-15 * (1.0 + lo.abs()) {
                break;
            }
            if f1 >= f2 {
                hi = x2;
                (x2, f2) = (x1, f1);
                x1 = hi - ratio * (hi - lo);
                f1 = error(map(x1));
            } else {
                lo = x1;
                (x1, f1) = (x2, f2);
                x2 = lo + ratio * (hi - lo);
                f2 = error(map(x2));
            }
            max_error = max_error.max(f1).max(f2);
        }
    }
    Ok(Errors {
        max_error,
        rms_error: mean_square.max(0.0).sqrt(),
    })
}

pub(super) fn basis(vs: f64) -> Result<JumpBasis<f64>, FitError> {
    JumpBasis::new(vs).map_err(|_| {
        FitError::usage(format!(
            "--vs {vs}: the velocity scale v_s of eq. (3) must be a finite number > 0 (mm/s), or \
             auto"
        ))
    })
}

pub(super) fn check_nodes(nodes: usize) -> Result<(), FitError> {
    if (1..=MAX_NODES).contains(&nodes) {
        Ok(())
    } else {
        Err(FitError::usage(format!(
            "--nodes {nodes}: expected 1 to {MAX_NODES} nodes (the controller's range)"
        )))
    }
}

/// The least-squares weights (mm/s^2) of `nodes` nodes at velocity scale `vs` (mm/s) for
/// `friction` over the rows `q` (`fit_ranked`'s weights).
pub fn fit_weights(
    friction: &dyn Fn(f64) -> f64,
    nodes: usize,
    vs: f64,
    q: &Quadrature,
) -> Result<Vec<f64>, FitError> {
    fit_ranked(friction, nodes, vs, q).map(|fit| fit.weights)
}

/// A least-squares fit and the numerical rank of its basis.
#[derive(Clone, Debug, PartialEq)]
pub struct RankedFit {
    /// The least-norm least-squares weights (mm/s^2).
    pub weights: Vec<f64>,
    /// How many of the basis's columns are numerically independent over the rows: the
    /// diagonal entries of the pivoted QR's `R` above `|R_11| max(rows, nodes) eps`, as
    /// LAPACK's and numpy's least squares count singular values. Below `nodes` (a `v_s` far below the speeds
    /// fitted makes every node 1, far above makes every node but the first 0), the nodes
    /// beyond the rank add nothing.
    pub rank: usize,
}

/// The least-squares weights of eq. (4) from the weighted basis `A` (rows
/// `sqrt(w_j) Phi(v_j) sign(v_j)`) and friction `b` (`sqrt(w_j) F(v_j)`), by a rank-revealing
/// (column-pivoted) QR: numerically dependent columns give the least-norm solution over the
/// independent ones ([`RankedFit::rank`]), so that a fit with more nodes is never worse than
/// one with fewer (its columns contain theirs).
pub fn fit_ranked(
    friction: &dyn Fn(f64) -> f64,
    nodes: usize,
    vs: f64,
    q: &Quadrature,
) -> Result<RankedFit, FitError> {
    check_nodes(nodes)?;
    let basis = basis(vs)?;
    let rows = q.v.len();
    let mut a = DMatrix::<f64>::zeros(rows, nodes);
    let mut b = DVector::<f64>::zeros(rows);
    for (j, (&v, &w)) in q.v.iter().zip(&q.w).enumerate() {
        let root = w.sqrt();
        let phi = basis.eval::<MAX_NODES>(v);
        for i in 0..nodes {
            a[(j, i)] = root * phi[i] * sign(v);
        }
        let f = friction(v);
        if !f.is_finite() {
            return Err(FitError::usage(format!(
                "the friction is not finite at v = {v} mm/s: nothing to fit"
            )));
        }
        b[j] = root * f;
    }
    // Householder QR first (backward stable), then the SVD of the small triangle R: nalgebra's
    // SVD of the tall A itself is inaccurate when its columns are dependent (its U S V^T was
    // 1 % off A with three equal columns, and the weights with it).
    // Column-pivoted Householder QR, A P = Q R, whose |R_kk| fall: the rank is where they
    // drop below the tolerance. Then the least-norm solution of the first `rank` rows
    // T x = c of R (full row rank), through the QR of T^T = Q2 R2: x = Q2 R2^-T c. (nalgebra's
    // SVD is not used: on R = [[1, 1, 1], [0, 5e-16, 5e-16], [0, 0, 0]] it gave a largest
    // singular value of 1.797 for sqrt(3), and the weights with it.)
    let qr = a.col_piv_qr();
    let r = qr.r();
    qr.q_tr_mul(&mut b);
    let diagonal = r.nrows().min(nodes);
    let largest = if diagonal > 0 { r[(0, 0)].abs() } else { 0.0 };
    let tolerance = largest * rows.max(nodes) as f64 * f64::EPSILON;
    let rank = (0..diagonal)
        .take_while(|&k| r[(k, k)].abs() > tolerance)
        .count();
    let mut weights = DVector::<f64>::zeros(nodes);
    if rank > 0 {
        let t_transposed = r.rows(0, rank).transpose();
        let qr2 = t_transposed.qr();
        let r2 = qr2.r();
        let y = r2
            .transpose()
            .solve_lower_triangular(&b.rows(0, rank).into_owned())
            .ok_or_else(|| FitError::failed("the least-squares triangle is singular"))?;
        weights = qr2.q() * y;
        qr.p().inv_permute_rows(&mut weights);
    }
    Ok(RankedFit {
        weights: weights.iter().copied().collect(),
        rank,
    })
}

/// What `--vs auto` found: the best `v_s` and the range searched (mm/s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct VsSearch {
    /// The `v_s` of least RMS error (mm/s).
    pub vs: f64,
    /// The lowest `v_s` searched (mm/s).
    pub from: f64,
    /// The highest `v_s` searched (mm/s).
    pub to: f64,
    /// Whether the best lies at an end of the range (a better one may lie beyond it).
    pub at_edge: bool,
}

/// The velocity scale `v_s` whose least-squares fit has the least RMS error: a log grid from
/// [`VS_SEARCH_FROM`] to [`VS_SEARCH_TO`] times the largest speed of the rows, then
/// golden-section search in `log v_s` between the best point's neighbours, to 1e-9 in
/// `ln v_s`.
pub fn search_vs(
    friction: &dyn Fn(f64) -> f64,
    nodes: usize,
    q: &Quadrature,
) -> Result<VsSearch, FitError> {
    check_nodes(nodes)?;
    let speed = q.max_speed();
    if !(speed > 0.0 && speed.is_finite()) {
        return Err(FitError::usage(
            "--vs auto: every velocity fitted over is 0, so no velocity scale can be chosen; \
             give --vs S"
                .to_owned(),
        ));
    }
    let (from, to) = (VS_SEARCH_FROM * speed, VS_SEARCH_TO * speed);
    let rms = |ln_vs: f64| -> Result<f64, FitError> {
        let vs = ln_vs.exp();
        let w = fit_weights(friction, nodes, vs, q)?;
        Ok(errors(friction, &w, vs, q)?.rms_error)
    };
    let decades = (to / from).log10();
    let points = (decades * VS_GRID_PER_DECADE as f64).round() as usize + 1;
    let grid: Vec<f64> = (0..points)
        .map(|i| from.ln() + (to / from).ln() * i as f64 / (points - 1) as f64)
        .collect();
    let mut best = (0, f64::INFINITY);
    for (i, &g) in grid.iter().enumerate() {
        let r = rms(g)?;
        if r < best.1 {
            best = (i, r);
        }
    }
    let i = best.0;
    let (mut lo, mut hi) = (grid[i.saturating_sub(1)], grid[(i + 1).min(points - 1)]);
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let mut x1 = hi - ratio * (hi - lo);
    let mut x2 = lo + ratio * (hi - lo);
    let (mut f1, mut f2) = (rms(x1)?, rms(x2)?);
    while hi - lo > 1e-9 {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - ratio * (hi - lo);
            f1 = rms(x1)?;
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + ratio * (hi - lo);
            f2 = rms(x2)?;
        }
    }
    let (x, fx) = if f1 <= f2 { (x1, f1) } else { (x2, f2) };
    // the grid's best stays if the refinement did not beat it
    let ln_vs = if fx <= best.1 { x } else { grid[i] };
    Ok(VsSearch {
        vs: ln_vs.exp(),
        from,
        to,
        at_edge: i == 0 || i == points - 1,
    })
}

/// `+1` when the model's friction has the paper's sign (`F = +Fmag sign(v)`), `-1` when it
/// opposes motion: the sign with which the paper's weights apply to it.
pub fn paper_direction(config: &FrictionConfig) -> f64 {
    match config {
        FrictionConfig::None => 1.0,
        FrictionConfig::Stribeck(p) => p.sign.factor(),
        FrictionConfig::Karnopp(_) | FrictionConfig::Lugre(_) => -1.0,
    }
}

/// The default friction of `fit`: eq. (2) with the paper's parameters and its sign, as in
/// `configs/paper.toml`.
pub fn paper_friction() -> FrictionConfig {
    FrictionConfig::Stribeck(usm_plant::friction::StribeckParams {
        sign: FrictionSign::Paper,
        ..Default::default()
    })
}

/// A network and its errors: weights (mm/s^2), velocity scale (mm/s), the errors (mm/s^2).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Network {
    /// `W` (mm/s^2), one per node.
    pub weights: Vec<f64>,
    /// `v_s` (mm/s).
    pub vs: f64,
    /// Its errors against the friction.
    #[serde(flatten)]
    pub errors: Errors,
}
