//! What a fit gives: its networks against the friction, and their curves.

use serde::Serialize;
use usm_plant::friction::FrictionConfig;

use super::lsq::{Network, VsSearch};
use super::measure::{RangeMeasure, WorstRatio};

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
    /// The numerical rank of the least-squares basis (`RankedFit::rank` of the least-squares solve): below
    /// the node count when `v_s` makes the nodes' columns dependent over the speeds fitted.
    pub rank: usize,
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
