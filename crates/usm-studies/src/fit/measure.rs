//! The range measure of a learned curve: how far a network is from the friction over the
//! speeds a run visited, each speed counted once, against the best such network (the
//! least-squares floor), at one time of a run (`fit --from TRACE --at T`) or at its worst over
//! every sample from a time on (`fit --from TRACE --after T0`).
//!
//! The time-weighted RMS of `fit --from` counts each speed by the time the run spent there:
//! on a sine most of it near the peaks, little near `v = 0` where the Stribeck drop is. The
//! range measure weighs every speed of `[0, vmax]` alike, `vmax` the largest `|v|` the run
//! visited up to the time scored:
//!
//! ```text
//! E(W, vmax) = sqrt( integral over [0, vmax] of ( F(v) - W . Phi(v / v_s) )^2 dv / vmax )
//! ```
//!
//! with the signed friction `F` and network of eq. (4) (`sign(v) = 1` on the range), and its
//! floor `min_W E(W, vmax)`, the fit of `fit --range 0,VMAX` (the same quadrature and SVD).
//! The claims about composite learning (docs/design.md §9) use this measure: the learned curve
//! as a curve over the speeds visited, not as it was weighted by one reference's dwell times.

use ismc_nn::JumpBasis;
use serde::Serialize;

use super::error::FitError;
use super::lsq::{Errors, Network, errors, fit_weights, network};
use super::quadrature::{Domain, Quadrature, RANGE_MIN_WIDTH};
use usm_scenario::MAX_NODES;

/// A network against the floor on the range measure over `[0, vmax]` (mm/s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RangeMeasure {
    /// The largest speed `|v|` visited up to the time scored (mm/s): the range is `[0, vmax]`.
    pub vmax: f64,
    /// The least-squares network over `[0, vmax]` uniformly and its errors (mm/s^2): the floor.
    pub floor: Network,
    /// The scored network's errors over `[0, vmax]` (mm/s^2).
    pub learned: Errors,
    /// `learned.rms_error / floor.errors.rms_error` (infinite when the floor is 0 and the
    /// network is not).
    pub ratio: f64,
}

/// `a / b`, with `0 / 0 = 1` (a network as good as a perfect floor) and `a / 0 = inf`.
fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else if a > 0.0 {
        f64::INFINITY
    } else {
        1.0
    }
}

/// Why `vmax` (mm/s) leaves no range to score over, if it does.
fn too_slow(vmax: f64) -> bool {
    !(vmax.is_finite() && vmax >= RANGE_MIN_WIDTH)
}

/// The range measure of the network `weights` at velocity scale `vs` (mm/s) against
/// `friction` (mm/s^2) over `[0, vmax]`, beside the floor of a `nodes`-node network at
/// velocity scale `floor_vs` (mm/s). `None` when `vmax` is below [`RANGE_MIN_WIDTH`] (the run
/// had not moved): there is no range to score over.
pub fn range_measure(
    friction: &dyn Fn(f64) -> f64,
    weights: &[f64],
    vs: f64,
    nodes: usize,
    floor_vs: f64,
    vmax: f64,
) -> Result<Option<RangeMeasure>, FitError> {
    if too_slow(vmax) {
        return Ok(None);
    }
    let q = Quadrature::new(&Domain::Range { vmin: 0.0, vmax }, 1)?;
    let floor_weights = fit_weights(friction, nodes, floor_vs, &q)?;
    let floor = Network {
        errors: errors(friction, &floor_weights, floor_vs, &q)?,
        weights: floor_weights,
        vs: floor_vs,
    };
    let learned = errors(friction, weights, vs, &q)?;
    Ok(Some(RangeMeasure {
        vmax,
        ratio: ratio(learned.rms_error, floor.errors.rms_error),
        floor,
        learned,
    }))
}

/// The worst ratio of the range measure over the samples of a run: [`worst_ratio`]'s answer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WorstRatio {
    /// The first time scored (s): `--after`.
    pub after: f64,
    /// The last sample's time (s).
    pub until: f64,
    /// Samples scored.
    pub samples: usize,
    /// Times the floor was solved (once, then each time `vmax` grew).
    pub floors_solved: usize,
    /// The time of the worst sample (s).
    pub t: f64,
    /// The worst `learned / floor` on the range measure.
    pub ratio: f64,
    /// The learned curve's RMS error there (mm/s^2).
    pub learned_rms_error: f64,
    /// The floor there (mm/s^2).
    pub floor_rms_error: f64,
    /// The range's upper end there (mm/s).
    pub vmax: f64,
}

/// The quadrature over `[0, vmax]` with what each sample's score needs: the basis evaluated
/// once per node, the moments `G = sum w Phi Phi^T`, `b = sum w F Phi`, `c = sum w F^2` of the
/// learned network's basis, and the floor.
struct RangeRule {
    vmax: f64,
    gram: [[f64; MAX_NODES]; MAX_NODES],
    moment: [f64; MAX_NODES],
    square: f64,
    floor: f64,
}

impl RangeRule {
    fn new(
        friction: &dyn Fn(f64) -> f64,
        learned: &JumpBasis<f64>,
        nodes: usize,
        floor_vs: f64,
        vmax: f64,
    ) -> Result<Self, FitError> {
        let q = Quadrature::new(&Domain::Range { vmin: 0.0, vmax }, 1)?;
        let floor_weights = fit_weights(friction, nodes, floor_vs, &q)?;
        let floor_basis = super::lsq::basis(floor_vs)?;
        let mut rule = Self {
            vmax,
            gram: [[0.0; MAX_NODES]; MAX_NODES],
            moment: [0.0; MAX_NODES],
            square: 0.0,
            floor: 0.0,
        };
        let mut floor_square = 0.0;
        for (&v, &w) in q.v.iter().zip(&q.w) {
            let f = friction(v);
            let phi = learned.eval::<MAX_NODES>(v);
            for i in 0..MAX_NODES {
                rule.moment[i] += w * f * phi[i];
                for k in 0..MAX_NODES {
                    rule.gram[i][k] += w * phi[i] * phi[k];
                }
            }
            rule.square += w * f * f;
            floor_square += w * (f - network(&floor_basis, &floor_weights, v)).powi(2);
        }
        rule.floor = floor_square.max(0.0).sqrt();
        Ok(rule)
    }

    /// `E(W, vmax)` from the moments: `sqrt(c - 2 W.b + W^T G W)`.
    fn rms(&self, weights: &[f64]) -> f64 {
        let mut s = self.square;
        for (i, wi) in weights.iter().enumerate() {
            s -= 2.0 * wi * self.moment[i];
            for (k, wk) in weights.iter().enumerate() {
                s += wi * wk * self.gram[i][k];
            }
        }
        s.max(0.0).sqrt()
    }
}

/// The worst `learned / floor` on the range measure over every sample `k` with
/// `t[k] >= after` (s): the network `w[k]` (mm/s^2, velocity scale `vs`, mm/s) scored over
/// `[0, vmax_k]`, `vmax_k = max |v[j]|, j <= k` (mm/s), against the floor of a `nodes`-node
/// network at velocity scale `floor_vs` (mm/s), solved again only when `vmax_k` grows. The basis is evaluated
/// once per quadrature node for each floor, and each sample costs `O(nodes^2)` from the
/// moments. `t`, `v` and `w` are the run's samples in order, of one length.
pub fn worst_ratio(
    friction: &dyn Fn(f64) -> f64,
    t: &[f64],
    v: &[f64],
    w: &[Option<Vec<f64>>],
    vs: f64,
    (nodes, floor_vs): (usize, f64),
    after: f64,
) -> Result<WorstRatio, FitError> {
    let n = t.len().min(v.len()).min(w.len());
    let first = t[..n].iter().position(|&s| s >= after).ok_or_else(|| {
        FitError::usage(format!(
            "--after {after}: the trace's last sample is at t = {} s, expected a time up to it",
            t[..n].last().copied().unwrap_or(0.0)
        ))
    })?;
    let learned = super::lsq::basis(vs)?;
    let mut vmax = v[..first].iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let mut rule: Option<RangeRule> = None;
    let mut worst = WorstRatio {
        after,
        until: t[n - 1],
        samples: 0,
        floors_solved: 0,
        t: t[first],
        ratio: f64::NEG_INFINITY,
        learned_rms_error: 0.0,
        floor_rms_error: 0.0,
        vmax: 0.0,
    };
    for k in first..n {
        vmax = vmax.max(v[k].abs());
        if too_slow(vmax) {
            // the first sample by which the run had moved, if it ever did
            let mut moved = vmax;
            let earliest = (k..n).find(|&j| {
                moved = moved.max(v[j].abs());
                !too_slow(moved)
            });
            return Err(FitError::usage(format!(
                "--after {after}: the run had not moved by t = {} s (max |v| = {vmax:e} mm/s), \
                 so there is no range [0, max |v|] to score the curve over: expected {}",
                t[k],
                match earliest {
                    Some(j) => format!(
                        "--after {} or later (the first sample by which the run had moved)",
                        t[j]
                    ),
                    None => format!(
                        "a trace in which the run moves (up to t = {} s it never did)",
                        t[n - 1]
                    ),
                }
            )));
        }
        let weights = w[k]
            .as_deref()
            .filter(|w| w.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                FitError::usage(format!(
                    "--after {after}: the trace's sample at t = {} s has no finite network \
                     weights W: expected W at every sample scored",
                    t[k]
                ))
            })?;
        if rule.as_ref().is_none_or(|r| vmax > r.vmax) {
            rule = Some(RangeRule::new(friction, &learned, nodes, floor_vs, vmax)?);
            worst.floors_solved += 1;
        }
        let r = rule.as_ref().expect("the rule was just built");
        let e = r.rms(weights);
        let q = ratio(e, r.floor);
        worst.samples += 1;
        if q > worst.ratio {
            worst.ratio = q;
            worst.t = t[k];
            worst.learned_rms_error = e;
            worst.floor_rms_error = r.floor;
            worst.vmax = vmax;
        }
    }
    Ok(worst)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A network's signed output written out: sum_i w_i (1 - exp(-|v|/vs))^(i-1) sign(v).
    fn net(w: &[f64], vs: f64, v: f64) -> f64 {
        let q = 1.0 - (-v.abs() / vs).exp();
        w.iter().rev().fold(0.0, |acc, wi| acc * q + wi) * v.signum()
    }

    /// A friction the 2-node network cannot represent: the scores from the moments equal
    /// those of `errors` to 1e-12, the floor that of `range_measure`, and the worst sample
    /// is the one whose weights are farthest from the fit.
    #[test]
    fn the_scores_from_the_moments_are_the_direct_ones() {
        let f = |v: f64| (1.0 + 0.8 * (-5.0 * v.abs()).exp()) * v.signum();
        let t: Vec<f64> = (0..50).map(|k| k as f64 * 0.1).collect();
        let v: Vec<f64> = t.iter().map(|t| 2.0 * (3.0 * t).sin()).collect();
        let w: Vec<Option<Vec<f64>>> = (0..50)
            .map(|k| Some(vec![1.0 + 0.01 * k as f64, 0.3 - 0.02 * (k % 7) as f64]))
            .collect();
        let worst = worst_ratio(&f, &t, &v, &w, 0.5, (2, 0.5), 1.0).expect("scored");
        assert_eq!(worst.samples, 40);
        let mut best = (0.0, f64::NEG_INFINITY);
        let mut vmax: f64 = 0.0;
        for k in 0..50 {
            vmax = vmax.max(v[k].abs());
            if t[k] < 1.0 {
                continue;
            }
            let w = w[k].as_deref().expect("W");
            let m = range_measure(&f, w, 0.5, 2, 0.5, vmax)
                .expect("measure")
                .expect("moving");
            if m.ratio > best.1 {
                best = (t[k], m.ratio);
            }
        }
        assert_eq!(worst.t, best.0);
        assert!(
            (worst.ratio - best.1).abs() < 1e-10 * best.1,
            "{worst:?} {best:?}"
        );
        assert!(worst.floors_solved >= 1 && worst.floors_solved <= 40);
        // a network the friction is built from scores 0 against a floor of 0: ratio 1
        let exact = |v: f64| net(&[1.0, -0.5, 0.25], 0.4, v);
        let m = range_measure(&exact, &[1.0, -0.5, 0.25], 0.4, 3, 0.4, 3.0)
            .expect("measure")
            .expect("moving");
        assert!(m.floor.errors.rms_error < 1e-9 && m.learned.rms_error < 1e-9);
        assert!(
            range_measure(&exact, &[1.0], 0.4, 1, 0.4, 0.0)
                .expect("ok")
                .is_none()
        );
    }

    #[test]
    fn a_run_that_never_moved_or_a_late_start_is_refused() {
        let f = |v: f64| v.signum();
        let t = [0.0, 1.0, 2.0];
        let w = vec![Some(vec![1.0]); 3];
        let still = worst_ratio(&f, &t, &[0.0; 3], &w, 1.0, (1, 1.0), 0.0).expect_err("still");
        assert_eq!(still.code, 2);
        assert!(still.message.contains("had not moved"), "{}", still.message);
        assert!(
            still.message.contains("up to t = 2 s it never did"),
            "{}",
            still.message
        );
        // at rest at 0 and 1 s, moving at 2 s: --after 2 is the earliest that works
        let starts = worst_ratio(&f, &t, &[0.0, 0.0, 1.0], &w, 1.0, (1, 1.0), 0.0)
            .expect_err("at rest first");
        assert!(
            starts.message.contains(
                "expected --after 2 or later (the first sample by which the run had moved)"
            ),
            "{}",
            starts.message
        );
        assert!(worst_ratio(&f, &t, &[0.0, 0.0, 1.0], &w, 1.0, (1, 1.0), 2.0).is_ok());
        let late = worst_ratio(&f, &t, &[1.0; 3], &w, 1.0, (1, 1.0), 3.0).expect_err("late");
        assert!(
            late.message.contains("last sample is at t = 2 s"),
            "{}",
            late.message
        );
        let none = vec![Some(vec![1.0]), None, Some(vec![1.0])];
        let gap = worst_ratio(&f, &t, &[1.0; 3], &none, 1.0, (1, 1.0), 0.0).expect_err("no W");
        assert!(gap.message.contains("t = 1 s"), "{}", gap.message);
    }
}
