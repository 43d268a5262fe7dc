//! The gain and phase margins and the sensitivity peak of a stable sampled loop, on a
//! frequency grid refined by bisection.

use super::sampled::{SampledLoop, eigenvalues};
use nalgebra::Complex;

/// Points of the frequency grid per decade.
const GRID_PER_DECADE: usize = 2000;

/// Decades of the frequency grid below the Nyquist frequency.
const GRID_DECADES: usize = 6;

/// The margins of a loop, each with its frequency (rad/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Margins {
    /// The smallest gain factor > 1 that puts a pole on the unit circle.
    pub gain_up: Option<(f64, f64)>,
    /// The largest gain factor < 1 that does.
    pub gain_down: Option<(f64, f64)>,
    /// The smallest phase margin (deg) over the gain crossovers.
    pub phase: Option<(f64, f64)>,
    /// `max |1 / (1 + L)|`.
    pub sensitivity: Option<(f64, f64)>,
}

/// Bisection of a sign change of `f` on `[a, b]` (`f(a)` and `f(b)` of opposite signs).
fn bisect(mut a: f64, mut b: f64, f: impl Fn(f64) -> Option<f64>) -> f64 {
    let Some(mut fa) = f(a) else { return a };
    for _ in 0..100 {
        let mid = 0.5 * (a + b);
        if mid <= a || mid >= b {
            break;
        }
        let Some(fm) = f(mid) else { break };
        if (fm < 0.0) == (fa < 0.0) {
            a = mid;
            fa = fm;
        } else {
            b = mid;
        }
    }
    0.5 * (a + b)
}

/// Decibels of gain the spectral-radius check of a "no margin" answer covers ([`margins`]):
/// factors up to 1e6 and down to 1e-6.
const RADIUS_CHECK_DB: u32 = 120;

/// The spectral radius of the closed loop with the controller's output scaled by `g`.
fn radius(sampled: &SampledLoop, g: f64) -> Option<f64> {
    eigenvalues(&sampled.closed(g)).map(|e| e.iter().map(|z| z.norm()).fold(0.0, f64::max))
}

/// The first gain factor, going from 1 up (`direction` 1) or down (-1) in steps of 1 dB up to
/// [`RADIUS_CHECK_DB`], at which the closed loop's spectral radius reaches 1, refined by
/// bisection, with the frequency of the pole that reaches the unit circle (`|arg z| / Ts`,
/// rad/s); none if the loop stays stable. The frequency scan finds a crossing of the negative
/// real axis only where the phase changes sign on its grid: this catches what it cannot.
fn radius_crossing(sampled: &SampledLoop, direction: f64) -> Option<(f64, f64)> {
    let gain = |db: f64| 10f64.powf(direction * db / 20.0);
    let unstable = |g: f64| radius(sampled, g).is_some_and(|r| r >= 1.0);
    let step = (1..=RADIUS_CHECK_DB).find(|&db| unstable(gain(f64::from(db))))?;
    let (mut stable_db, mut unstable_db) = (f64::from(step - 1), f64::from(step));
    for _ in 0..60 {
        let mid = 0.5 * (stable_db + unstable_db);
        if unstable(gain(mid)) {
            unstable_db = mid;
        } else {
            stable_db = mid;
        }
    }
    let g = gain(unstable_db);
    let eig = eigenvalues(&sampled.closed(g))?;
    let pole = eig.iter().max_by(|a, b| a.norm().total_cmp(&b.norm()))?;
    Some((g, pole.arg().abs() / sampled.ts))
}

/// The loop's margins from its frequency response at the plant input.
pub fn margins(sampled: &SampledLoop) -> Margins {
    let nyquist = std::f64::consts::PI / sampled.ts;
    let points = GRID_PER_DECADE * GRID_DECADES;
    let w_min = nyquist * 10f64.powi(-(GRID_DECADES as i32));
    let grid: Vec<(f64, Complex<f64>)> = (0..=points)
        .filter_map(|i| {
            let w = if i == points {
                nyquist
            } else {
                w_min * (nyquist / w_min).powf(i as f64 / points as f64)
            };
            sampled.loop_gain(w).map(|l| (w, l))
        })
        .collect();
    let mut out = Margins::default();
    // the gain factors g = -1 / L where L is real and negative, with their frequencies
    let mut crossings: Vec<(f64, f64)> = Vec::new();
    let im = |w: f64| sampled.loop_gain(w).map(|l| l.im);
    let log_mag = |w: f64| sampled.loop_gain(w).map(|l| l.norm().ln());
    for pair in grid.windows(2) {
        let ((w0, l0), (w1, l1)) = (pair[0], pair[1]);
        // phase crossover: L real and negative (at the Nyquist frequency L is real: below)
        if w1 < nyquist && (l0.im < 0.0) != (l1.im < 0.0) && (l0.re < 0.0 || l1.re < 0.0) {
            let w = bisect(w0, w1, im);
            if let Some(l) = sampled.loop_gain(w)
                && l.re < 0.0
            {
                crossings.push((1.0 / l.norm(), w));
            }
        }
        // gain crossover: |L| = 1
        if (l0.norm() < 1.0) != (l1.norm() < 1.0) {
            let w = bisect(w0, w1, log_mag);
            if let Some(l) = sampled.loop_gain(w) {
                let pm = 180.0 + l.arg().to_degrees();
                let pm = if pm > 180.0 { pm - 360.0 } else { pm };
                if out.phase.is_none_or(|(p, _)| pm < p) {
                    out.phase = Some((pm, w));
                }
            }
        }
    }
    if let Some(&(w, l)) = grid.last()
        && w == nyquist
        && l.re < 0.0
    {
        crossings.push((1.0 / l.norm(), w));
    }
    // zero frequency: L(1) is real too, and a crossing there shows no sign change on the grid
    // (a PD on a plant with a0 < 0: L(1) = -kp b0 / |a0|); none with an integrator (infinite)
    if let Some(l) = sampled.loop_gain(0.0)
        && l.re < 0.0
    {
        crossings.push((1.0 / l.norm(), 0.0));
    }
    for (g, w) in crossings {
        if !(g.is_finite() && g > 0.0) {
            continue;
        }
        if g > 1.0 && out.gain_up.is_none_or(|(u, _)| g < u) {
            out.gain_up = Some((g, w));
        }
        if g < 1.0 && out.gain_down.is_none_or(|(d, _)| g > d) {
            out.gain_down = Some((g, w));
        }
    }
    // "no margin" checked on the closed loop itself: its spectral radius over the gain
    if out.gain_up.is_none() {
        out.gain_up = radius_crossing(sampled, 1.0);
    }
    if out.gain_down.is_none() {
        out.gain_down = radius_crossing(sampled, -1.0);
    }
    // sensitivity peak: the grid's maximum, refined by golden-section search between its
    // neighbours
    let sens = |w: f64| sampled.loop_gain(w).map(|l| 1.0 / (l + 1.0).norm());
    if let Some((i, _)) = grid
        .iter()
        .enumerate()
        .map(|(i, (_, l))| (i, 1.0 / (l + 1.0).norm()))
        .filter(|(_, s)| s.is_finite())
        .max_by(|a, b| a.1.total_cmp(&b.1))
    {
        let (mut a, mut b) = (
            grid[i.saturating_sub(1)].0,
            grid[(i + 1).min(grid.len() - 1)].0,
        );
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let c = b - phi * (b - a);
            let d = a + phi * (b - a);
            if sens(c).unwrap_or(0.0) > sens(d).unwrap_or(0.0) {
                b = d;
            } else {
                a = c;
            }
        }
        let w_best = 0.5 * (a + b);
        let at_grid = (grid[i].0, 1.0 / (grid[i].1 + 1.0).norm());
        let refined = sens(w_best).map(|s| (s, w_best));
        out.sensitivity = Some(match refined {
            Some((s, w)) if s >= at_grid.1 => (s, w),
            _ => (at_grid.1, at_grid.0),
        });
    }
    out
}
