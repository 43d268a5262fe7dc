//! What a fit is asked for: the node count, `v_s`, the range, the time of a run, as the
//! command line gives them.

use super::quadrature::range_problem;
use std::path::PathBuf;
use usm_scenario::MAX_NODES;
use usm_scenario::parse::Override;

/// The velocity scale asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VsChoice {
    /// A given `v_s` (mm/s).
    Fixed(f64),
    /// Search the best (see [`search_vs`](crate::fit::search_vs)).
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

/// A time in seconds, for `--at` and `--after`: a finite number.
pub fn parse_time(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if t.is_finite() => Ok(t),
        _ => Err(format!(
            "found {s}, expected a time of the traced run in s, e.g. 1.5"
        )),
    }
}
