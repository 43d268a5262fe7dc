//! The quadrature of the fit's integral: the domain of velocities it runs over (a sine, a
//! range, or the samples of a run) and a composite Gauss-Legendre rule graded towards the
//! ends of each smooth piece.

use super::error::FitError;

/// The largest speed a `--range` may reach (mm/s): 1 km/s, far beyond any ultrasonic motor;
/// the basis of eq. (3) is flat there at any sensible `v_s`.
pub const RANGE_MAX_SPEED: f64 = 1e6;

/// The narrowest `--range` (mm/s): 1 nm/s. Narrower ones leave the quadrature's panels
/// (1e-7 of the range next to each end) below what `f64` resolves.
pub const RANGE_MIN_WIDTH: f64 = 1e-6;

/// Why `vmin`, `vmax` (mm/s) are not a range to fit over, if they are not.
pub(super) fn range_problem(vmin: f64, vmax: f64) -> Option<String> {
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
pub(super) const POINTS: usize = 8;

/// Panels per piece grow from this fraction of the piece next to each end ...
const FIRST_PANEL: f64 = 1e-7;

/// ... by this factor from one panel to the next ...
const GROWTH: f64 = 1.3;

/// ... up to this fraction of the piece.
const WIDEST_PANEL: f64 = 1.0 / 40.0;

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
pub(super) fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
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
pub(super) fn samples(t: &[f64], v: &[f64]) -> Result<Quadrature, FitError> {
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
