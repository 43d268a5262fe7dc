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

use std::path::{Path, PathBuf};

use ismc_nn::JumpBasis;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use usm_plant::friction::{Friction, FrictionConfig, FrictionModel, FrictionSign, sign};

use crate::parse::{self, Format, Override, Source, WithScenario};
use crate::scenario::{MAX_NODES, Scenario};
use crate::trace::read::{ReadTraceError, TraceFile, read_trace};

pub mod measure;
use measure::{RangeMeasure, WorstRatio};

/// The weights the paper prints for Fig. 4: `W = [2, -2.68, 2.05]` (mm/s^2), 3 nodes.
pub const PAPER_WEIGHTS: [f64; 3] = [2.0, -2.68, 2.05];

/// The velocity scale (mm/s) of the paper's network, eq. (3): 1.
pub const PAPER_VS: f64 = 1.0;

/// The largest speed a `--range` may reach (mm/s): 1 km/s, far beyond any ultrasonic motor;
/// the basis of eq. (3) is flat there at any sensible `v_s`.
pub const RANGE_MAX_SPEED: f64 = 1e6;

/// The narrowest `--range` (mm/s): 1 nm/s. Narrower ones leave the quadrature's panels
/// (1e-7 of the range next to each end) below what `f64` resolves.
pub const RANGE_MIN_WIDTH: f64 = 1e-6;

/// Why `vmin`, `vmax` (mm/s) are not a range to fit over, if they are not.
fn range_problem(vmin: f64, vmax: f64) -> Option<String> {
    if !(vmin.is_finite() && vmax.is_finite()) {
        Some(format!(
            "found {vmin},{vmax}: two finite velocities are expected"
        ))
    } else if vmin >= vmax {
        Some(format!("found VMIN = {vmin} >= VMAX = {vmax}"))
    } else if vmin.abs().max(vmax.abs()) > RANGE_MAX_SPEED {
        Some(format!(
            "found {vmin},{vmax}: each bound must lie within +/-{RANGE_MAX_SPEED:e} mm/s"
        ))
    } else if vmax - vmin < RANGE_MIN_WIDTH {
        Some(format!(
            "found {vmin},{vmax}, {:e} mm/s wide: the range must be at least \
             {RANGE_MIN_WIDTH:e} mm/s wide",
            vmax - vmin
        ))
    } else {
        None
    }
}

/// Gauss-Legendre points per panel.
const POINTS: usize = 8;

/// Panels per piece grow from this fraction of the piece next to each end ...
const FIRST_PANEL: f64 = 1e-7;
/// ... by this factor from one panel to the next ...
const GROWTH: f64 = 1.3;
/// ... up to this fraction of the piece.
const WIDEST_PANEL: f64 = 1.0 / 40.0;

/// `--vs auto` searches `v_s` from this fraction of the largest speed fitted ...
pub const VS_SEARCH_FROM: f64 = 1e-3;
/// ... to this multiple of it, on a log grid of [`VS_GRID_PER_DECADE`] points per decade,
/// then refines the best point by golden-section search between its neighbours.
pub const VS_SEARCH_TO: f64 = 1e2;
/// Points per decade of the coarse `v_s` grid.
pub const VS_GRID_PER_DECADE: usize = 8;

/// What the friction is fitted over.
#[derive(Clone, Debug, PartialEq)]
pub enum Domain {
    /// The signal `v = sin(2 pi t)` mm/s, `t` in [0, 1] s: the input of Fig. 4.
    Sine,
    /// Velocities uniform in [`vmin`, `vmax`] (mm/s), `vmin < vmax`.
    Range {
        /// Lowest velocity (mm/s).
        vmin: f64,
        /// Highest velocity (mm/s).
        vmax: f64,
    },
    /// The samples of a run: velocity `v[k]` (mm/s) at time `t[k]` (s), `t` increasing; each
    /// sample weighs the time it stands for (the trapezoidal rule in `t`).
    Samples {
        /// Times (s).
        t: Vec<f64>,
        /// Velocities (mm/s).
        v: Vec<f64>,
    },
}

/// The rows of the least-squares problem: quadrature nodes with their weights, and the points
/// of the curve (nodes and panel ends, in order) on which the maximum error is taken.
#[derive(Clone, Debug)]
pub struct Quadrature {
    /// Velocity at each quadrature node (mm/s).
    pub v: Vec<f64>,
    /// Weight of each node; they sum to 1 (the integral is a mean over the domain).
    pub w: Vec<f64>,
    /// The curve's parameter at each point (time, s, for a signal or samples; velocity, mm/s,
    /// for a range), increasing.
    pub curve_s: Vec<f64>,
    /// Velocity at each point of the curve (mm/s).
    pub curve_v: Vec<f64>,
    /// Whether the curve's parameter is time (a signal or samples) rather than velocity.
    pub timed: bool,
    /// The velocity as a function of the curve's parameter, where it is continuous (a signal
    /// or a range; `None` for samples): the maximum error is refined between points with it.
    pub map: Option<fn(f64) -> f64>,
}

impl Quadrature {
    /// The rule for `domain`, each panel split into `refine >= 1` equal panels (2 doubles the
    /// rows).
    pub fn new(domain: &Domain, refine: usize) -> Result<Self, FitError> {
        let refine = refine.max(1);
        match domain {
            Domain::Sine => {
                fn v(t: f64) -> f64 {
                    (std::f64::consts::TAU * t).sin()
                }
                // v = 0 at t = 0, 0.5, 1 and |v| = 1 at 0.25, 0.75: the pieces of smooth |v|
                Ok(graded(&[0.0, 0.25, 0.5, 0.75, 1.0], v, refine, true))
            }
            Domain::Range { vmin, vmax } => {
                let (vmin, vmax) = (*vmin, *vmax);
                if let Some(problem) = range_problem(vmin, vmax) {
                    return Err(FitError::usage(format!(
                        "--range {vmin},{vmax}: {problem}; expected VMIN,VMAX in mm/s with \
                         VMIN < VMAX"
                    )));
                }
                let mut ends = vec![vmin];
                if vmin < 0.0 && vmax > 0.0 {
                    ends.push(0.0);
                }
                ends.push(vmax);
                Ok(graded(&ends, |v| v, refine, false))
            }
            Domain::Samples { t, v } => samples(t, v),
        }
    }

    /// The largest speed `|v|` of the rows (mm/s).
    pub fn max_speed(&self) -> f64 {
        self.curve_v.iter().fold(0.0, |m, v| m.max(v.abs()))
    }
}

/// The composite Gauss-Legendre rule over the pieces between consecutive `ends` of the
/// parameter `s`, with velocity `v(s)`, weights normalised to sum to 1.
fn graded(ends: &[f64], v: fn(f64) -> f64, refine: usize, timed: bool) -> Quadrature {
    let (nodes, weights) = gauss_legendre(POINTS);
    let mut q = Quadrature {
        v: Vec::new(),
        w: Vec::new(),
        curve_s: Vec::new(),
        curve_v: Vec::new(),
        timed,
        map: Some(v),
    };
    let total = ends[ends.len() - 1] - ends[0];
    for piece in ends.windows(2) {
        let (a, b) = (piece[0], piece[1]);
        for panel in panels(a, b).windows(2) {
            let h = (panel[1] - panel[0]) / refine as f64;
            for r in 0..refine {
                let lo = panel[0] + h * r as f64;
                q.curve_s.push(lo);
                q.curve_v.push(v(lo));
                for (x, wx) in nodes.iter().zip(&weights) {
                    let s = lo + 0.5 * h * (x + 1.0);
                    q.v.push(v(s));
                    q.w.push(0.5 * h * wx / total);
                    q.curve_s.push(s);
                    q.curve_v.push(v(s));
                }
            }
        }
    }
    let last = ends[ends.len() - 1];
    q.curve_s.push(last);
    q.curve_v.push(v(last));
    q
}

/// Panel ends on [a, b]: widths growing from each end by [`GROWTH`], from [`FIRST_PANEL`] of
/// the piece up to [`WIDEST_PANEL`] of it.
fn panels(a: f64, b: f64) -> Vec<f64> {
    let len = b - a;
    let half = 0.5 * len;
    // distances from an end, to the middle
    let mut d = vec![0.0];
    let mut width = FIRST_PANEL * len;
    while d[d.len() - 1] + width < half {
        let next = d[d.len() - 1] + width;
        d.push(next);
        width = (width * GROWTH).min(WIDEST_PANEL * len);
    }
    let mut ends: Vec<f64> = d.iter().map(|x| a + x).collect();
    ends.push(a + half);
    ends.extend(d.iter().rev().map(|x| b - x));
    ends
}

/// Gauss-Legendre nodes and weights on [-1, 1], by Newton's method on the Legendre
/// polynomial of degree `n`.
fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = Vec::with_capacity(n);
    let mut weights = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // P_n(x) and P_n'(x) by the three-term recurrence
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let k = k as f64;
                let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            let p = if n == 0 { 1.0 } else { p1 };
            dp = n as f64 * (x * p - p0) / (x * x - 1.0);
            let step = p / dp;
            x -= step;
            if step.abs() < 1e-16 {
                break;
            }
        }
        // the roots come largest first: stored in increasing order
        nodes.insert(0, x);
        weights.insert(0, 2.0 / ((1.0 - x * x) * dp * dp));
    }
    (nodes, weights)
}

/// The rule of a run's samples: the trapezoidal weights in `t`, the samples as the curve.
fn samples(t: &[f64], v: &[f64]) -> Result<Quadrature, FitError> {
    let n = t.len().min(v.len());
    if n < 2 {
        return Err(FitError::usage(
            "the trace has fewer than 2 samples with a finite velocity: nothing to fit over"
                .to_owned(),
        ));
    }
    let total = t[n - 1] - t[0];
    if t[..n].iter().chain(&v[..n]).any(|x| !x.is_finite())
        || total <= 0.0
        || t[..n].windows(2).any(|p| p[1] < p[0])
    {
        return Err(FitError::usage(
            "the trace's sample times do not increase, or a time or velocity is not finite: \
             expected the samples of one run"
                .to_owned(),
        ));
    }
    let mut w = vec![0.0; n];
    for k in 0..n - 1 {
        let h = 0.5 * (t[k + 1] - t[k]) / total;
        w[k] += h;
        w[k + 1] += h;
    }
    Ok(Quadrature {
        v: v[..n].to_vec(),
        w,
        curve_s: t[..n].to_vec(),
        curve_v: v[..n].to_vec(),
        timed: true,
        map: None,
    })
}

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

fn basis(vs: f64) -> Result<JumpBasis<f64>, FitError> {
    JumpBasis::new(vs).map_err(|_| {
        FitError::usage(format!(
            "--vs {vs}: the velocity scale v_s of eq. (3) must be a finite number > 0 (mm/s), or \
             auto"
        ))
    })
}

fn check_nodes(nodes: usize) -> Result<(), FitError> {
    if (1..=MAX_NODES).contains(&nodes) {
        Ok(())
    } else {
        Err(FitError::usage(format!(
            "--nodes {nodes}: expected 1 to {MAX_NODES} nodes (the controller's range)"
        )))
    }
}

/// The least-squares weights (mm/s^2) of `nodes` nodes at velocity scale `vs` (mm/s) for
/// `friction` over the rows `q`, by nalgebra's SVD (singular values below
/// `eps * rows * sigma_max` count as 0, so a nearly dependent basis gives the least-norm
/// solution).
pub fn fit_weights(
    friction: &dyn Fn(f64) -> f64,
    nodes: usize,
    vs: f64,
    q: &Quadrature,
) -> Result<Vec<f64>, FitError> {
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
    let svd = nalgebra::SVD::try_new(a, true, true, f64::EPSILON, 100_000)
        .ok_or_else(|| FitError::failed("the SVD of the least-squares system did not converge"))?;
    let sigma_max = svd.singular_values.max();
    let eps = f64::EPSILON * rows.max(nodes) as f64 * sigma_max;
    let x = svd.solve(&b, eps).map_err(FitError::failed)?;
    Ok(x.iter().copied().collect())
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

/// The steady-state friction characteristic `F(v)` (mm/s^2) of a built model, as it enters
/// eq. (1): eq. (2) with its sign for `stribeck`, the slip branch (eq. (2), opposing) for
/// `karnopp`, and the steady state `-(Fmag(v) sign(v) + sigma2 v)` for `lugre`.
pub fn steady_friction(model: &FrictionModel, v: f64) -> f64 {
    match model {
        FrictionModel::None => 0.0,
        FrictionModel::Stribeck(m) => m.eval(v, 0.0, 0.0).force,
        FrictionModel::Karnopp(m) => -m.curve.magnitude(v) * sign(v),
        FrictionModel::LuGre(m) => m.eval(v, m.steady_state_z(v), 0.0).force,
    }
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

/// The curves of a fit, for a plot of the friction against the networks (Fig. 4): one value
/// per point of the curve, in order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitReport {
    /// Velocity at each point (mm/s).
    pub velocities: Vec<f64>,
    /// Time at each point (s), for a signal or a run's samples; `None` for a velocity range.
    pub times: Option<Vec<f64>>,
    /// The friction `F(v)` (mm/s^2).
    pub friction: Vec<f64>,
    /// The fitted network's `F_NN(v) sign(v)` (mm/s^2).
    pub network: Vec<f64>,
    /// The paper's network (W = [2, -2.68, 2.05], v_s = 1, with the friction's sign) (mm/s^2);
    /// `None` when it is not compared.
    pub paper_network: Option<Vec<f64>>,
    /// The network a traced run learned (its final W, or W at `--at`) (mm/s^2), for `--from`.
    pub learned_network: Option<Vec<f64>>,
}

/// The velocity scale asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VsChoice {
    /// A given `v_s` (mm/s).
    Fixed(f64),
    /// Search the best (see [`search_vs`]).
    Auto,
}

impl std::str::FromStr for VsChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim();
        if s.eq_ignore_ascii_case("auto") {
            return Ok(Self::Auto);
        }
        match s.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Ok(Self::Fixed(x)),
            _ => Err(format!(
                "found {s}, expected the velocity scale v_s of eq. (3) as a finite number > 0 \
                 (mm/s), or auto"
            )),
        }
    }
}

/// `--range VMIN,VMAX` (mm/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityRange {
    /// Lowest velocity (mm/s).
    pub vmin: f64,
    /// Highest velocity (mm/s).
    pub vmax: f64,
}

impl std::str::FromStr for VelocityRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let expected = "expected VMIN,VMAX: two finite velocities in mm/s with VMIN < VMAX, \
                        e.g. -2,2";
        let (a, b) = s
            .split_once(',')
            .ok_or_else(|| format!("found {s}, {expected}"))?;
        let (vmin, vmax) = match (a.trim().parse::<f64>(), b.trim().parse::<f64>()) {
            (Ok(a), Ok(b)) if a.is_finite() && b.is_finite() => (a, b),
            _ => return Err(format!("found {s}, {expected}")),
        };
        if let Some(problem) = range_problem(vmin, vmax) {
            return Err(format!("{problem}, {expected}"));
        }
        Ok(Self { vmin, vmax })
    }
}

/// `--nodes N`: 1 to [`MAX_NODES`].
pub fn parse_nodes(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_NODES).contains(&n) => Ok(n),
        _ => Err(format!(
            "found {s}, expected a whole number of nodes from 1 to {MAX_NODES} (the \
             controller's range)"
        )),
    }
}

/// Why a fit could not be made, with the exit status it gives.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FitError {
    /// 2 for bad input, 1 for a file that cannot be read or a numeric failure.
    pub code: u8,
    /// What is wrong, where, and what would be right.
    pub message: String,
}

impl FitError {
    fn usage(message: String) -> Self {
        Self { code: 2, message }
    }

    fn failed(message: &str) -> Self {
        Self {
            code: 1,
            message: message.to_owned(),
        }
    }
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for FitError {}

/// What `usm-cli fit` is asked.
#[derive(Clone, Debug, Default)]
pub struct FitArgs {
    /// A scenario whose `[plant.friction]` (and network) is fitted; default eq. (2) with the
    /// paper's parameters.
    pub scenario: Option<PathBuf>,
    /// `--set` overrides of the scenario.
    pub set: Vec<Override>,
    /// Node count; default the scenario's or trace's network's, else 3.
    pub nodes: Option<usize>,
    /// Velocity scale; default the scenario's or trace's network's, else 1.
    pub vs: Option<VsChoice>,
    /// A velocity range instead of the signal.
    pub range: Option<VelocityRange>,
    /// A trace whose velocities are fitted over, and whose learned W is compared.
    pub from: Option<PathBuf>,
    /// `--at T` (s): score the W of the trace's sample at or before `T`, over the samples up
    /// to it; default the trace's last sample. Needs `from`.
    pub at: Option<f64>,
    /// `--after T0` (s): the worst ratio learned / floor on the range measure over every
    /// sample from `T0` on (up to `at`, if given). Needs `from`.
    pub after: Option<f64>,
}

/// A fit: the least-squares network, the others compared, and the curves.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitOutcome {
    /// Where the friction came from, in words.
    pub friction_source: String,
    /// The friction model fitted (as a scenario's `[plant.friction]`).
    pub friction: FrictionConfig,
    /// What it was fitted over, in words.
    pub domain: String,
    /// The least-squares network.
    pub fit: Network,
    /// What `--vs auto` searched, if it did.
    pub vs_search: Option<VsSearch>,
    /// The paper's network (negated for a friction that opposes motion).
    pub paper: Network,
    /// Whether the paper's weights were negated.
    pub paper_negated: bool,
    /// The final weights of a traced run, and the controller that ran.
    pub learned: Option<(String, Network)>,
    /// Rows of the least-squares system (quadrature nodes or samples).
    pub rows: usize,
    /// With `--at`: the time asked (s) and that of the sample scored (s).
    pub at: Option<(f64, f64)>,
    /// With `--from`: the learned W and the floor on the range measure, over `|v|` uniform in
    /// `[0, vmax]` (`None` if the run never moved).
    pub range: Option<RangeMeasure>,
    /// With `--after`: the worst sample on the range measure.
    pub worst: Option<WorstRatio>,
    /// The curves, for a plot.
    #[serde(skip)]
    pub report: FitReport,
}

/// The friction and network of a scenario, for [`WithScenario`].
struct ScenarioNetwork;

/// A scenario's friction, its network's node count and `v_s` (if it has ISMC-NN settings).
type FromScenario = (FrictionConfig, Option<(usize, f64)>);

impl WithScenario for ScenarioNetwork {
    type Output = FromScenario;
    fn call<const N: usize>(self, scenario: Scenario<N>, _source: &Source) -> FromScenario {
        let net = scenario.controller.ismc_nn.as_ref().map(|c| (N, c.v_s));
        (scenario.plant.friction, net)
    }
}

/// Reads `path` (with `set`) as a scenario: its friction and network.
fn read_scenario(path: &Path, set: &[Override]) -> Result<FromScenario, FitError> {
    let bytes = parse::read_scenario_file(path).map_err(|e| FitError {
        code: if matches!(e, parse::ReadError::TooLarge) {
            2
        } else {
            1
        },
        message: format!("cannot read the scenario {}: {e}", path.display()),
    })?;
    parse::parse(&bytes, Format::from_path(path), set, ScenarioNetwork)
        .map_err(|e| FitError::usage(e.in_file(path.display().to_string()).to_string()))
}

/// What a trace gives a fit: its friction, its velocities, the learned network.
struct FromTrace {
    friction: FrictionConfig,
    t: Vec<f64>,
    v: Vec<f64>,
    controller: String,
    learned: Vec<f64>,
    vs: f64,
    /// W at each of the samples `t`, `v` (`None` where the trace has none).
    w: Vec<Option<Vec<f64>>>,
    /// The time of the sample scored (s).
    t_scored: f64,
    /// The samples left out for want of a finite time or velocity (a `null` in the trace).
    skipped: usize,
}

/// A time in seconds, for `--at` and `--after`: a finite number.
pub fn parse_time(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if t.is_finite() => Ok(t),
        _ => Err(format!(
            "found {s}, expected a time of the traced run in s, e.g. 1.5"
        )),
    }
}

/// The samples of `steps` at or before `at` (s), if given, refused when `at` lies outside
/// the trace's times.
fn samples_up_to<'a>(
    steps: &'a [crate::trace::read::TraceStep],
    at: Option<f64>,
    shown: &std::path::Display<'_>,
) -> Result<&'a [crate::trace::read::TraceStep], FitError> {
    let Some(at) = at else {
        return Ok(steps);
    };
    let (first, last) = match (steps.first(), steps.last()) {
        (Some(a), Some(b)) => (a.t, b.t),
        _ => {
            return Err(FitError::usage(format!(
                "--from {shown}: the trace holds no samples, so --at {at} has nothing to score"
            )));
        }
    };
    if !(first..=last).contains(&at) {
        return Err(FitError::usage(format!(
            "--at {at}: the trace {shown} runs from t = {first} s to t = {last} s: expected a \
             time in that span"
        )));
    }
    let n = steps.partition_point(|s| s.t <= at);
    if n < 2
        && let Some(second) = steps.get(1)
    {
        return Err(FitError::usage(format!(
            "--at {at}: up to t = {at} s the trace {shown} holds only its first sample (t = \
             {first} s), and a fit needs the velocities of two or more: expected --at {} or \
             later (its second sample)",
            second.t
        )));
    }
    Ok(&steps[..n])
}

fn read_from(path: &Path, at: Option<f64>) -> Result<FromTrace, FitError> {
    let trace: TraceFile = read_trace(path).map_err(|e| FitError {
        code: match e {
            ReadTraceError::Io { .. } => 1,
            _ => 2,
        },
        message: format!("--from: {e}"),
    })?;
    let shown = path.display();
    let controller = trace.controller().unwrap_or("unknown").to_owned();
    let friction = trace
        .scenario
        .get("plant")
        .and_then(|p| p.get("friction"))
        .cloned()
        .unwrap_or(serde_json::json!({ "model": "none" }));
    let friction: FrictionConfig = serde_json::from_value(friction).map_err(|e| {
        FitError::usage(format!(
            "--from {shown}: the trace's `plant.friction` cannot be read: {e}"
        ))
    })?;
    let steps = samples_up_to(&trace.steps, at, &shown)?;
    if let (Some(at), Some(s)) = (at, steps.last())
        && !s
            .w
            .as_ref()
            .is_some_and(|w| w.iter().all(|x| x.is_finite()))
    {
        return Err(FitError::usage(format!(
            "--at {at}: the trace's sample at t = {} s has no finite network weights W (its \
             controller is {controller}): expected the trace of an ismc-nn run",
            s.t
        )));
    }
    let (learned, t_scored) = steps
        .iter()
        .rev()
        .find_map(|s| {
            s.w.clone()
                .filter(|w| w.iter().all(|x| x.is_finite()))
                .map(|w| (w, s.t))
        })
        .ok_or_else(|| {
            FitError::usage(format!(
                "--from {shown}: the trace holds no network weights W (its controller is \
                 {controller}): expected the trace of an ismc-nn run, whose learned W the fit \
                 is compared with"
            ))
        })?;
    if !(1..=MAX_NODES).contains(&learned.len()) {
        return Err(FitError::usage(format!(
            "--from {shown}: the trace's W has {} values, expected 1 to {MAX_NODES}",
            learned.len()
        )));
    }
    let vs = match trace
        .scenario
        .pointer("/controller/ismc-nn/v_s")
        .and_then(serde_json::Value::as_f64)
    {
        Some(vs) if vs.is_finite() && vs > 0.0 => vs,
        None => PAPER_VS,
        Some(vs) => {
            return Err(FitError::usage(format!(
                "--from {shown}: the trace's `controller.ismc-nn.v_s` = {vs} is not a velocity \
                 scale (expected a finite number > 0, mm/s)"
            )));
        }
    };
    let (t, v): (Vec<f64>, Vec<f64>) = steps
        .iter()
        .filter(|s| s.t.is_finite() && s.v.is_finite())
        .map(|s| (s.t, s.v))
        .unzip();
    let w = steps
        .iter()
        .filter(|s| s.t.is_finite() && s.v.is_finite())
        .map(|s| s.w.clone())
        .collect();
    let skipped = steps.len() - t.len();
    if t.len() < 2 && at.is_none() {
        let every = trace
            .scenario
            .pointer("/trace/every")
            .and_then(serde_json::Value::as_u64)
            .map_or(String::new(), |every| {
                format!(" (trace.every = {every}: one sample in {every} kept)")
            });
        return Err(FitError::usage(format!(
            "--from {shown}: the trace holds {} sample(s){every}, {} with a finite time and \
             velocity, and a fit needs the velocities of two or more: expected a trace of more \
             samples (run again with a smaller `trace.every`, or a longer `duration`)",
            steps.len(),
            t.len()
        )));
    }
    Ok(FromTrace {
        skipped,
        friction,
        t,
        v,
        controller,
        learned,
        vs,
        w,
        t_scored,
    })
}

/// `usm-cli fit`: reads what `args` names, fits, and compares.
pub fn run(args: &FitArgs) -> Result<FitOutcome, FitError> {
    if args.from.is_none() {
        for (flag, value) in [("--at", args.at), ("--after", args.after)] {
            if let Some(t) = value {
                return Err(FitError::usage(format!(
                    "{flag} {t} picks a time of a traced run, and no trace is given: expected \
                     fit --from TRACE.mcap {flag} {t}"
                )));
            }
        }
    }
    if let (Some(at), Some(after)) = (args.at, args.after)
        && after > at
    {
        return Err(FitError::usage(format!(
            "--after {after} is later than --at {at}: the worst sample is sought from --after \
             up to --at, so expected --after <= --at"
        )));
    }
    let from = args
        .from
        .as_deref()
        .map(|p| read_from(p, args.at))
        .transpose()?;
    let scenario = args
        .scenario
        .as_deref()
        .map(|p| read_scenario(p, &args.set))
        .transpose()?;
    if scenario.is_none() && !args.set.is_empty() {
        return Err(FitError::usage(
            "--set changes a scenario, and none is given: fit SCENARIO --set KEY=VALUE".to_owned(),
        ));
    }
    let (friction, friction_source, net) = match (&scenario, &from) {
        (Some((f, net)), _) => (
            f.clone(),
            format!(
                "the [plant.friction] of {}",
                args.scenario.as_deref().unwrap_or(Path::new("")).display()
            ),
            *net,
        ),
        (None, Some(tr)) => (
            tr.friction.clone(),
            format!(
                "the [plant.friction] of the trace {}",
                args.from.as_deref().unwrap_or(Path::new("")).display()
            ),
            Some((tr.learned.len(), tr.vs)),
        ),
        (None, None) => (
            paper_friction(),
            "eq. (2) with the paper's parameters (sign = \"paper\")".to_owned(),
            None,
        ),
    };
    let net = match (&from, net) {
        (Some(tr), _) => Some((tr.learned.len(), tr.vs)),
        (None, net) => net,
    };
    let nodes = args.nodes.or(net.map(|n| n.0)).unwrap_or(3);
    check_nodes(nodes)?;
    let model = friction.build().map_err(|e| {
        FitError::usage(format!("{friction_source}: {}", e.within("plant.friction")))
    })?;
    let f = |v: f64| steady_friction(&model, v);
    let (domain, domain_text) = match (&from, args.range) {
        (Some(_), Some(_)) => {
            return Err(FitError::usage(
                "--range and --from both say what to fit over: give one".to_owned(),
            ));
        }
        (Some(tr), None) => (
            Domain::Samples {
                t: tr.t.clone(),
                v: tr.v.clone(),
            },
            format!(
                "the {} velocities the run visited, t in [{}, {}] s{}",
                tr.v.len(),
                tr.t.first().copied().unwrap_or(0.0),
                tr.t.last().copied().unwrap_or(0.0),
                match tr.skipped {
                    0 => String::new(),
                    1 => " (1 sample without a finite time or velocity left out)".to_owned(),
                    k => format!(" ({k} samples without a finite time or velocity left out)"),
                }
            ),
        ),
        (None, Some(r)) => (
            Domain::Range {
                vmin: r.vmin,
                vmax: r.vmax,
            },
            format!("v uniform in [{}, {}] mm/s", sig(r.vmin), sig(r.vmax)),
        ),
        (None, None) => (
            Domain::Sine,
            "v = sin(2 pi t) mm/s, t in [0, 1] s (Fig. 4)".to_owned(),
        ),
    };
    let q = Quadrature::new(&domain, 1)?;
    let (vs, vs_search) = match args.vs {
        Some(VsChoice::Auto) => {
            let s = search_vs(&f, nodes, &q)?;
            (s.vs, Some(s))
        }
        Some(VsChoice::Fixed(vs)) => (vs, None),
        None => (net.map_or(PAPER_VS, |n| n.1), None),
    };
    let weights = fit_weights(&f, nodes, vs, &q)?;
    let fit = Network {
        errors: errors(&f, &weights, vs, &q)?,
        weights,
        vs,
    };
    let direction = paper_direction(&friction);
    let paper_weights: Vec<f64> = PAPER_WEIGHTS.iter().map(|w| direction * w).collect();
    let paper = Network {
        errors: errors(&f, &paper_weights, PAPER_VS, &q)?,
        weights: paper_weights,
        vs: PAPER_VS,
    };
    let learned = from
        .as_ref()
        .map(|tr| -> Result<(String, Network), FitError> {
            Ok((
                tr.controller.clone(),
                Network {
                    errors: errors(&f, &tr.learned, tr.vs, &q)?,
                    weights: tr.learned.clone(),
                    vs: tr.vs,
                },
            ))
        })
        .transpose()?;
    let curve = |n: &Network| -> Result<Vec<f64>, FitError> {
        let b = basis(n.vs)?;
        Ok(q.curve_v
            .iter()
            .map(|&v| network(&b, &n.weights, v))
            .collect())
    };
    let report = FitReport {
        velocities: q.curve_v.clone(),
        times: q.timed.then(|| q.curve_s.clone()),
        friction: q.curve_v.iter().map(|&v| f(v)).collect(),
        network: curve(&fit)?,
        paper_network: Some(curve(&paper)?),
        learned_network: learned.as_ref().map(|(_, n)| curve(n)).transpose()?,
    };
    let range = match (&from, &learned) {
        (Some(tr), Some((_, n))) => measure::range_measure(
            &f,
            &n.weights,
            n.vs,
            nodes,
            fit.vs,
            tr.v.iter().fold(0.0, |m: f64, v| m.max(v.abs())),
        )?,
        _ => None,
    };
    let worst = match (&from, args.after) {
        (Some(tr), Some(after)) => Some(measure::worst_ratio(
            &f,
            &tr.t,
            &tr.v,
            &tr.w,
            tr.vs,
            (nodes, fit.vs),
            after,
        )?),
        _ => None,
    };
    Ok(FitOutcome {
        friction_source,
        friction,
        domain: domain_text,
        fit,
        vs_search,
        paper,
        paper_negated: direction < 0.0,
        learned,
        rows: q.v.len(),
        at: match (&from, args.at) {
            (Some(tr), Some(at)) => Some((at, tr.t_scored)),
            _ => None,
        },
        range,
        worst,
        report,
    })
}

/// A number as the fit's table prints it: 4 decimals from 0.01 to 1e7 (and 0), else in
/// exponent form with 4 significant digits (a fit's error of 3e-5 is not 0.0000, a v_s of
/// 1e300 not 301 digits).
fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-2..1e7).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.3e}")
    }
}

/// A number to 4 significant digits (exponent form outside 1e-4 to 1e7).
fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor();
    if (-4.0..7.0).contains(&magnitude) {
        format!("{x:.*}", (3.0 - magnitude).max(0.0) as usize)
    } else {
        format!("{x:.3e}")
    }
}

/// The figure of a fit (Fig. 4): the friction model against the least-squares network, the
/// paper's network and, for a traced run, the network it learned (mm/s^2). Against the time
/// t (s) of the signal v = sin(2 pi t) (as Fig. 4), or against the velocity v (mm/s), in
/// increasing order, for a velocity range or the velocities of a run.
pub fn chart(o: &FitOutcome) -> crate::plot::Chart {
    use crate::plot::{Chart, Series};
    let r = &o.report;
    let by_time = r.times.as_ref().filter(|_| o.learned.is_none());
    // The points' order along the x axis: as computed for a signal, by velocity otherwise.
    let mut order: Vec<usize> = (0..r.velocities.len()).collect();
    if by_time.is_none() {
        order.sort_by(|&a, &b| r.velocities[a].total_cmp(&r.velocities[b]));
    }
    let x = |k: usize| by_time.map_or(r.velocities[k], |t| t[k]);
    let series = |label: String, y: &[f64]| Series {
        label,
        points: order.iter().map(|&k| (x(k), y[k])).collect(),
    };
    let mut lines = vec![
        series("F (friction model)".to_owned(), &r.friction),
        series(
            format!(
                "least squares, {} nodes, v_s = {} mm/s",
                o.fit.weights.len(),
                sig(o.fit.vs)
            ),
            &r.network,
        ),
    ];
    if let Some(paper) = &r.paper_network {
        lines.push(series("paper's W = [2, -2.68, 2.05]".to_owned(), paper));
    }
    if let (Some(learned), Some((controller, _))) = (&r.learned_network, &o.learned) {
        // the time at which the run had learned this W: --at's sample, else the trace's last
        let at =
            o.at.map(|(_, t)| t)
                .or_else(|| r.times.as_ref().and_then(|t| t.last().copied()))
                .map_or_else(
                    || "final W".to_owned(),
                    |t| format!("W at t = {} s", sig(t)),
                );
        lines.push(series(format!("learned by {controller} ({at})"), learned));
    }
    Chart {
        title: format!("{}: friction and the network", o.friction_source),
        x_label: if by_time.is_some() {
            "t (s)"
        } else {
            "v (mm/s)"
        }
        .to_owned(),
        y_label: "friction (mm/s^2)".to_owned(),
        series: lines,
    }
}

/// The fit's report as text: the networks side by side.
pub fn text(o: &FitOutcome) -> String {
    let mut s = format!(
        "fit: {}\nover {} ({} rows)\n",
        o.friction_source, o.domain, o.rows
    );
    if let Some(search) = &o.vs_search {
        s.push_str(&format!(
            "v_s searched in [{}, {}] mm/s: best {} mm/s{}\n",
            sig(search.from),
            sig(search.to),
            sig(search.vs),
            if search.at_edge {
                " (at an end of the range: a better one may lie beyond)"
            } else {
                ""
            }
        ));
    }
    s.push('\n');
    let paper_label = if o.paper_negated {
        "paper's -W".to_owned()
    } else {
        "paper's W".to_owned()
    };
    let mut columns: Vec<(String, &Network)> = vec![("least squares".to_owned(), &o.fit)];
    columns.push((paper_label, &o.paper));
    if let Some((controller, n)) = &o.learned {
        columns.push((format!("learned ({controller})"), n));
    }
    let rows = columns
        .iter()
        .map(|(_, n)| n.weights.len())
        .max()
        .unwrap_or(0);
    let mut cells: Vec<Vec<String>> = Vec::new();
    let mut header = vec![String::new()];
    header.extend(columns.iter().map(|(l, _)| l.clone()));
    header.push("unit".to_owned());
    cells.push(header);
    for i in 0..rows {
        let mut line = vec![format!("W{}", i + 1)];
        line.extend(
            columns
                .iter()
                .map(|(_, n)| n.weights.get(i).map_or(String::new(), |w| num(*w))),
        );
        line.push("mm/s^2".to_owned());
        cells.push(line);
    }
    for (name, unit, value) in [
        ("v_s", "mm/s", (|n: &Network| n.vs) as fn(&Network) -> f64),
        ("max error", "mm/s^2", |n: &Network| n.errors.max_error),
        ("rms error", "mm/s^2", |n: &Network| n.errors.rms_error),
    ] {
        let mut line = vec![name.to_owned()];
        line.extend(columns.iter().map(|(_, n)| num(value(n))));
        line.push(unit.to_owned());
        cells.push(line);
    }
    let widths: Vec<usize> = (0..cells[0].len())
        .map(|c| cells.iter().map(|l| l[c].len()).max().unwrap_or(0))
        .collect();
    for line in &cells {
        let mut out = String::new();
        for (c, cell) in line.iter().enumerate() {
            if c == 0 {
                out.push_str(&format!("{cell:<w$}", w = widths[c]));
            } else if c == line.len() - 1 {
                out.push_str(&format!("  {cell}"));
            } else {
                out.push_str(&format!("  {cell:>w$}", w = widths[c]));
            }
        }
        s.push_str(out.trim_end());
        s.push('\n');
    }
    if let Some((_, n)) = &o.learned {
        s.push_str(&format!(
            "\nover the run's velocities, the least-squares floor is {} mm/s^2 RMS and the\n\
             weights the run learned are {} mm/s^2 RMS from the friction\n",
            num(o.fit.errors.rms_error),
            num(n.errors.rms_error)
        ));
    }
    if let Some((asked, t)) = o.at {
        s.push_str(&format!(
            "(the weights W of the sample at t = {} s, --at {asked}, over the samples up to it)\n",
            sig(t),
        ));
    }
    if let Some(r) = &o.range {
        s.push_str(&format!(
            "\nover |v| uniform in [0, {}] mm/s (the largest speed visited), the floor is {} \
             mm/s^2 RMS\nand the learned curve {} mm/s^2 RMS: {} (the range measure)\n",
            sig(r.vmax),
            num(r.floor.errors.rms_error),
            num(r.learned.rms_error),
            if r.ratio.is_finite() {
                format!("{:.4} x the floor", r.ratio)
            } else {
                NO_RATIO.to_owned()
            }
        ));
    }
    if let Some(w) = &o.worst {
        s.push_str(&format!(
            "from t = {} s to {} s ({} samples), {}\n\
             (range measure), at t = {} s: {} mm/s^2 RMS against {} over [0, {}] mm/s\n",
            sig(w.after),
            sig(w.until),
            w.samples,
            if w.ratio.is_finite() {
                format!("the learned curve is at worst {:.4} x the floor", w.ratio)
            } else {
                format!("the learned curve has {NO_RATIO} at some sample")
            },
            sig(w.t),
            num(w.learned_rms_error),
            num(w.floor_rms_error),
            sig(w.vmax)
        ));
    }
    s
}

/// What the text says for a ratio to a floor of 0: a network of these nodes fits the friction
/// exactly (as with no friction at all), so there is no ratio, rather than `inf`.
const NO_RATIO: &str = "no ratio to a floor of 0 (these nodes fit the friction exactly)";

/// The fit's report as JSON: `weights`, `vs`, `max_error`, `rms_error` of the least-squares
/// network, then `nodes`, `friction`, `domain`, `rows`, `vs_search`, `paper` and `learned`;
/// with `--from`, `at` (`--at`'s time and the sample's, s), `range` (the range measure:
/// `vmax`, the `floor` network, the `learned` errors, their `ratio`) and `after` (`--after`'s
/// worst sample, [`WorstRatio`]).
pub fn json(o: &FitOutcome) -> serde_json::Value {
    serde_json::json!({
        "weights": o.fit.weights,
        "vs": o.fit.vs,
        "max_error": o.fit.errors.max_error,
        "rms_error": o.fit.errors.rms_error,
        "nodes": o.fit.weights.len(),
        "friction": o.friction,
        "friction_source": o.friction_source,
        "domain": o.domain,
        "rows": o.rows,
        "vs_search": o.vs_search,
        "paper": {
            "weights": o.paper.weights,
            "vs": o.paper.vs,
            "max_error": o.paper.errors.max_error,
            "rms_error": o.paper.errors.rms_error,
            "negated": o.paper_negated,
        },
        "learned": o.learned.as_ref().map(|(controller, n)| serde_json::json!({
            "controller": controller,
            "weights": n.weights,
            "vs": n.vs,
            "max_error": n.errors.max_error,
            "rms_error": n.errors.rms_error,
        })),
        "at": o.at.map(|(asked, t)| serde_json::json!({ "asked": asked, "t": t })),
        "range": o.range.as_ref().map(|r| serde_json::json!({
            "vmax": r.vmax,
            "floor": {
                "weights": r.floor.weights,
                "vs": r.floor.vs,
                "max_error": r.floor.errors.max_error,
                "rms_error": r.floor.errors.rms_error,
            },
            "learned": {
                "max_error": r.learned.max_error,
                "rms_error": r.learned.rms_error,
            },
            "ratio": r.ratio,
        })),
        "after": o.worst,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use std::f64::consts::TAU;

    /// Eq. (2) with the paper's parameters and sign, written out here.
    fn stribeck(v: f64) -> f64 {
        let s = v.abs();
        (1.0 + 1.1 * (-20.0 * s).exp() + 0.5 * (1.0 - (-1.5 * s).exp())) * sign(v)
    }

    /// The network of eq. (3)-(4) written out here: sum_i w_i (1 - exp(-|v|/vs))^(i-1) sign(v).
    fn net(w: &[f64], vs: f64, v: f64) -> f64 {
        let q = 1.0 - (-v.abs() / vs).exp();
        w.iter().rev().fold(0.0, |acc, wi| acc * q + wi) * sign(v)
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    /// Adaptive Simpson to an absolute tolerance, independent of the fit's Gauss-Legendre rule.
    fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
        /// Simpson's estimate `whole` on [a, b] (with f at a, the middle and b), refined.
        fn step(
            f: &dyn Fn(f64) -> f64,
            (a, fa): (f64, f64),
            fm: f64,
            (b, fb): (f64, f64),
            whole: f64,
            tol: f64,
            depth: u32,
        ) -> f64 {
            let m = 0.5 * (a + b);
            let (flm, frm) = (f(0.5 * (a + m)), f(0.5 * (m + b)));
            let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
            let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
            let delta = left + right - whole;
            if depth == 0 || delta.abs() <= 15.0 * tol {
                return left + right + delta / 15.0;
            }
            step(f, (a, fa), flm, (m, fm), left, tol / 2.0, depth - 1)
                + step(f, (m, fm), frm, (b, fb), right, tol / 2.0, depth - 1)
        }
        let (fa, fm, fb) = (f(a), f(0.5 * (a + b)), f(b));
        let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
        step(f, (a, fa), fm, (b, fb), whole, tol, 50)
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_of_degree_15_exactly() {
        let (x, w) = gauss_legendre(POINTS);
        assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-14);
        for degree in 0..=15 {
            let exact = if degree % 2 == 1 {
                0.0
            } else {
                2.0 / (degree as f64 + 1.0)
            };
            let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(degree)).sum();
            assert!(
                (got - exact).abs() < 1e-14,
                "degree {degree}: {got} vs {exact}"
            );
        }
    }

    #[test]
    fn weights_sum_to_one_and_the_curve_covers_the_domain() {
        let q = Quadrature::new(&Domain::Sine, 1).expect("rule");
        assert!((q.w.iter().sum::<f64>() - 1.0).abs() < 1e-13);
        assert_eq!(q.curve_s.first(), Some(&0.0));
        assert_eq!(q.curve_s.last(), Some(&1.0));
        assert!(q.curve_s.windows(2).all(|p| p[1] > p[0]));
        let q = Quadrature::new(
            &Domain::Range {
                vmin: -2.0,
                vmax: 3.0,
            },
            1,
        )
        .expect("rule");
        assert!((q.w.iter().sum::<f64>() - 1.0).abs() < 1e-13);
        // the mean of v over [-2, 3] is 0.5, of v^2 is (8 + 27) / 15
        let mean: f64 = q.v.iter().zip(&q.w).map(|(v, w)| v * w).sum();
        let square: f64 = q.v.iter().zip(&q.w).map(|(v, w)| v * v * w).sum();
        assert!((mean - 0.5).abs() < 1e-13 && (square - 35.0 / 15.0).abs() < 1e-13);
    }

    /// A friction the network represents exactly is recovered to 1e-9, over the signal and a
    /// range, whatever the node count and velocity scale.
    #[test]
    fn recovers_the_weights_a_friction_was_built_from() {
        for (w, vs) in [
            (vec![2.0, -2.68, 2.05], 1.0),
            (vec![1.5, -0.7, 2.2, 0.4], 0.6),
            (vec![-3.0], 2.0),
            (vec![0.5, 1.0, -1.0, 2.0, 0.25, -0.5], 3.0),
        ] {
            let f = |v: f64| net(&w, vs, v);
            for domain in [
                Domain::Sine,
                Domain::Range {
                    vmin: -1.5,
                    vmax: 4.0,
                },
            ] {
                let q = Quadrature::new(&domain, 1).expect("rule");
                let got = fit_weights(&f, w.len(), vs, &q).expect("fit");
                assert!(max_diff(&got, &w) < 1e-9, "{domain:?}: {got:?} vs {w:?}");
                let e = errors(&f, &got, vs, &q).expect("errors");
                assert!(e.max_error < 1e-9 && e.rms_error < 1e-9, "{e:?}");
            }
        }
    }

    /// The normal equations of the continuous problem, G W = r with G_ik = mean phi_i phi_k
    /// and r_i = mean F sign(v) phi_i over t in [0, 1], integrated by adaptive Simpson (over a
    /// quarter period: |sin(2 pi t)| repeats it) and solved by Cholesky: the fit matches to 1e-6.
    #[test]
    fn matches_an_independent_least_squares_solution_for_eq_2() {
        for nodes in [1, 2, 3, 4] {
            let phi = |i: usize, t: f64| (1.0 - (-(TAU * t).sin()).exp()).powi(i as i32);
            let mut g = DMatrix::<f64>::zeros(nodes, nodes);
            let mut r = DVector::<f64>::zeros(nodes);
            for i in 0..nodes {
                for k in 0..nodes {
                    g[(i, k)] = simpson(&|t| phi(i, t) * phi(k, t), 0.0, 0.25, 1e-14);
                }
                r[i] = simpson(&|t| stribeck((TAU * t).sin()) * phi(i, t), 0.0, 0.25, 1e-14);
            }
            let w = g.cholesky().expect("positive definite").solve(&r);
            let q = Quadrature::new(&Domain::Sine, 1).expect("rule");
            let got = fit_weights(&stribeck, nodes, 1.0, &q).expect("fit");
            assert!(
                max_diff(&got, w.as_slice()) < 1e-6,
                "{nodes} nodes: {got:?} vs {w}"
            );
        }
    }

    /// Doubling the rows moves no weight even in the ninth decimal, where 1001 plain samples of
    /// the signal are off in the third: the rule solves the continuous problem.
    #[test]
    fn doubling_the_sampling_moves_no_weight() {
        for nodes in [3, 5] {
            let once = Quadrature::new(&Domain::Sine, 1).expect("rule");
            let twice = Quadrature::new(&Domain::Sine, 2).expect("rule");
            assert_eq!(twice.v.len(), 2 * once.v.len());
            let a = fit_weights(&stribeck, nodes, 1.0, &once).expect("fit");
            let b = fit_weights(&stribeck, nodes, 1.0, &twice).expect("fit");
            assert!(max_diff(&a, &b) < 1e-9, "{a:?} vs {b:?}");
            let t: Vec<f64> = (0..1001).map(|k| k as f64 / 1000.0).collect();
            let plain = Quadrature {
                v: t.iter().map(|t| (TAU * t).sin()).collect(),
                w: vec![1.0 / 1001.0; 1001],
                curve_s: t.clone(),
                curve_v: t.iter().map(|t| (TAU * t).sin()).collect(),
                timed: true,
                map: None,
            };
            let c = fit_weights(&stribeck, nodes, 1.0, &plain).expect("fit");
            assert!(max_diff(&a, &c) > 1e-3, "{a:?} vs {c:?}");
        }
    }

    /// The paper's W against a brute-force evaluation on 2 000 001 uniform times (the maximum
    /// over them, the RMS by the trapezoidal rule), and the error at v = 1 (t = 0.25) by hand.
    #[test]
    fn the_paper_weights_errors_against_brute_force() {
        let q = Quadrature::new(&Domain::Sine, 1).expect("rule");
        let e = errors(&stribeck, &PAPER_WEIGHTS, 1.0, &q).expect("errors");
        let n = 2_000_000;
        let (mut max, mut sum) = (0.0_f64, 0.0);
        for k in 0..=n {
            let v = (TAU * k as f64 / n as f64).sin();
            let r = stribeck(v) - net(&PAPER_WEIGHTS, 1.0, v);
            max = max.max(r.abs());
            let w = if k == 0 || k == n { 0.5 } else { 1.0 };
            sum += w * r * r / n as f64;
        }
        assert!((e.max_error - max).abs() < 1e-6, "{} vs {max}", e.max_error);
        assert!(
            (e.rms_error - sum.sqrt()).abs() < 1e-6,
            "{} vs {}",
            e.rms_error,
            sum.sqrt()
        );
        // at v = 1: F = 1 + 1.1 e^-20 + 0.5 (1 - e^-1.5); F_NN = 2 - 2.68 p + 2.05 p^2, p = 1 - e^-1
        let p = 1.0 - (-1.0f64).exp();
        let at_one = 1.0 + 1.1 * (-20.0f64).exp() + 0.5 * (1.0 - (-1.5f64).exp())
            - (2.0 - 2.68 * p + 2.05 * p * p);
        assert!((at_one - 0.2634).abs() < 1e-4, "{at_one}");
        assert!(e.max_error >= at_one);
    }

    /// On a friction built with v_s = 0.3 the search finds it; on eq. (2) it does at least as
    /// well as v_s = 1.
    #[test]
    fn vs_auto_finds_the_scale_a_friction_was_built_from() {
        let w = [1.0, -1.5, 2.0];
        let f = |v: f64| net(&w, 0.3, v);
        let q = Quadrature::new(&Domain::Sine, 1).expect("rule");
        let s = search_vs(&f, 3, &q).expect("search");
        assert!((s.vs - 0.3).abs() < 1e-5, "{s:?}");
        assert!(!s.at_edge && s.from == 1e-3 && s.to == 100.0);
        let fit = fit_weights(&f, 3, s.vs, &q).expect("fit");
        assert!(max_diff(&fit, &w) < 1e-3, "{fit:?}");
        for nodes in [2, 3, 4] {
            let s = search_vs(&stribeck, nodes, &q).expect("search");
            let rms = |vs| {
                let w = fit_weights(&stribeck, nodes, vs, &q).expect("fit");
                errors(&stribeck, &w, vs, &q).expect("errors").rms_error
            };
            assert!(
                rms(s.vs) <= rms(1.0),
                "{nodes}: {} at {} vs {}",
                rms(s.vs),
                s.vs,
                rms(1.0)
            );
        }
    }

    /// Over a run's samples the weights are the trapezoidal mean: samples of v = sin(2 pi t)
    /// at 1e-5 s recover a friction the network represents to 1e-9.
    #[test]
    fn samples_are_weighted_by_the_time_they_stand_for() {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 / 1000.0).collect();
        let v: Vec<f64> = t.iter().map(|t| 0.7 * (TAU * t).sin()).collect();
        let q = Quadrature::new(&Domain::Samples { t, v }, 1).expect("rule");
        assert!((q.w.iter().sum::<f64>() - 1.0).abs() < 1e-13);
        assert!((q.w[0] - 0.0005).abs() < 1e-15 && (q.w[1] - 0.001).abs() < 1e-15);
        let w = [0.5, 1.0, -0.5];
        let got = fit_weights(&|v| net(&w, 1.0, v), 3, 1.0, &q).expect("fit");
        assert!(max_diff(&got, &w) < 1e-9);
        let bad = Domain::Samples {
            t: vec![0.0, 1.0, 0.5],
            v: vec![0.0; 3],
        };
        assert_eq!(Quadrature::new(&bad, 1).expect_err("refused").code, 2);
    }

    /// The curves for a plot: each point's friction is eq. (2) at its velocity, each network's
    /// value its weights through eq. (3)-(4), and the velocity that of the signal at its time.
    #[test]
    fn the_report_holds_the_curves_point_by_point() {
        let o = run(&FitArgs::default()).expect("fit");
        let r = &o.report;
        let times = r.times.as_ref().expect("a signal has times");
        let n = r.velocities.len();
        assert!(n > 1000);
        assert!(times.len() == n && r.friction.len() == n && r.network.len() == n);
        let paper = r.paper_network.as_ref().expect("the paper's network");
        assert!(r.learned_network.is_none());
        for k in 0..n {
            let v = r.velocities[k];
            assert!((v - (TAU * times[k]).sin()).abs() < 1e-15);
            assert!((r.friction[k] - stribeck(v)).abs() < 1e-14);
            assert!((r.network[k] - net(&o.fit.weights, 1.0, v)).abs() < 1e-12);
            assert!((paper[k] - net(&PAPER_WEIGHTS, 1.0, v)).abs() < 1e-12);
        }
        let args = FitArgs {
            range: Some(VelocityRange {
                vmin: -1.0,
                vmax: 2.0,
            }),
            ..FitArgs::default()
        };
        let o = run(&args).expect("fit");
        assert!(o.report.times.is_none());
        assert_eq!(o.report.velocities.first(), Some(&-1.0));
        assert_eq!(o.report.velocities.last(), Some(&2.0));
    }

    #[test]
    fn bad_settings_are_refused() {
        let q = Quadrature::new(&Domain::Sine, 1).expect("rule");
        assert_eq!(
            fit_weights(&stribeck, 0, 1.0, &q)
                .expect_err("0 nodes")
                .code,
            2
        );
        assert_eq!(
            fit_weights(&stribeck, 9, 1.0, &q)
                .expect_err("9 nodes")
                .code,
            2
        );
        assert_eq!(
            fit_weights(&stribeck, 3, -1.0, &q)
                .expect_err("vs < 0")
                .code,
            2
        );
        assert!("-1".parse::<VsChoice>().is_err() && "0".parse::<VsChoice>().is_err());
        assert_eq!("auto".parse::<VsChoice>(), Ok(VsChoice::Auto));
        assert!("2,1".parse::<VelocityRange>().is_err() && "1".parse::<VelocityRange>().is_err());
        assert!(parse_nodes("0").is_err() && parse_nodes("9").is_err());
        let r = Domain::Range {
            vmin: 1.0,
            vmax: 1.0,
        };
        assert_eq!(Quadrature::new(&r, 1).expect_err("empty").code, 2);
    }
}
