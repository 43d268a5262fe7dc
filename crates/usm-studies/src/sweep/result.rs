//! What a sweep gives: each sample's values and each controller's metrics or how its run
//! failed, as a table, JSON, CSV and distributions.

use super::shard::Shard;
use usm_scenario::printable::printable;
use usm_scenario::scenario::ControllerKind;
use usm_sim::metrics::Metrics;
use usm_sim::runner::RunError;

/// How one run of a sample ended.
#[derive(Clone, Debug, PartialEq)]
pub enum RunStatus {
    /// It ran to its end: its metrics.
    Ended(Box<Metrics>),
    /// The closed loop diverged at `t` (s).
    Diverged {
        /// Simulated time (s) of the divergence.
        t: f64,
    },
    /// The simulation failed otherwise (a non-finite state, an overflowing metric).
    Failed {
        /// What went wrong.
        message: String,
    },
}

impl From<Result<Metrics, RunError>> for RunStatus {
    fn from(result: Result<Metrics, RunError>) -> Self {
        match result {
            Ok(m) => RunStatus::Ended(Box::new(m)),
            Err(RunError::Diverged { t, .. }) => RunStatus::Diverged { t },
            Err(other) => RunStatus::Failed {
                message: other.to_string(),
            },
        }
    }
}

impl RunStatus {
    /// The status column's word: `ok`, `diverged` or `failed`.
    pub fn word(&self) -> &'static str {
        match self {
            RunStatus::Ended(_) => "ok",
            RunStatus::Diverged { .. } => "diverged",
            RunStatus::Failed { .. } => "failed",
        }
    }
}

/// One sample's values and runs.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleRow {
    /// Its index in the whole sweep.
    pub sample: u64,
    /// Its value of each varied setting, as `--set` value text.
    pub values: Vec<String>,
    /// Its run under each controller, in the sweep's order.
    pub runs: Vec<RunStatus>,
}

/// What a sweep (or one shard of it) produced.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepResult {
    /// The sweep's identity ([`Plan::id`](crate::sweep::Plan::id)).
    pub id: String,
    /// The scenario's name.
    pub name: String,
    /// Grid or Monte Carlo.
    pub grid: bool,
    /// The seed of the draws.
    pub seed: u64,
    /// The whole sweep's sample count.
    pub samples: u64,
    /// The part run, if not all.
    pub shard: Option<Shard>,
    /// The varied keys, in column order.
    pub keys: Vec<String>,
    /// Their distributions' canonical texts.
    pub dists: Vec<String>,
    /// The controllers, in column order.
    pub controllers: Vec<ControllerKind>,
    /// What the results depend on besides the scenario and the sweep's settings
    /// ([`Plan::sources`](crate::sweep::Plan::sources)).
    pub sources: Vec<String>,
    /// The samples run, in order.
    pub rows: Vec<SampleRow>,
}

/// `n` and the noun, plural unless `n` is 1.
pub(super) fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// One metric's distribution over a sweep's samples, per controller, for a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution {
    /// The metric's name, e.g. `e_ss`.
    pub metric: &'static str,
    /// The figure's title.
    pub title: String,
    /// The value axis' label, with the unit, e.g. `e_ss (mm)`.
    pub value_label: &'static str,
    /// Per controller, its name and the metric of every sample whose run scored it.
    pub groups: Vec<(String, Vec<f64>)>,
}

impl SweepResult {
    /// Per controller, the e_ss (mm) of every sample whose run ended with one, in sample order
    /// (diverged and failed runs are left out): what a plot of its distribution draws.
    pub fn e_ss_by_controller(&self) -> Vec<(ControllerKind, Vec<f64>)> {
        self.metric_by_controller(|m| m.e_ss)
    }

    /// Per controller, `metric` of every sample whose run ended with it, in sample order
    /// (diverged and failed runs are left out).
    pub fn metric_by_controller(
        &self,
        metric: impl Fn(&usm_sim::metrics::Metrics) -> Option<f64>,
    ) -> Vec<(ControllerKind, Vec<f64>)> {
        self.controllers
            .iter()
            .enumerate()
            .map(|(c, &kind)| {
                let values = self
                    .rows
                    .iter()
                    .filter_map(|row| match &row.runs[c] {
                        RunStatus::Ended(m) => metric(m),
                        _ => None,
                    })
                    .collect();
                (kind, values)
            })
            .collect()
    }

    /// The figures of `sweep --plot`: per metric (e_ss, e_rms, u_tv), its distribution under
    /// each controller.
    pub fn distributions(&self) -> Vec<Distribution> {
        type Metric = fn(&usm_sim::metrics::Metrics) -> Option<f64>;
        let metrics: [(&'static str, &str, &'static str, Metric); 3] = [
            ("e_ss", "steady-state error e_ss", "e_ss (mm)", |m| m.e_ss),
            ("e_rms", "RMS error e_rms", "e_rms (mm)", |m| Some(m.e_rms)),
            (
                "u_tv",
                "total variation of the control u_tv",
                "u_tv (V/s)",
                |m| Some(m.u_tv),
            ),
        ];
        metrics
            .into_iter()
            .map(|(metric, what, value_label, values)| Distribution {
                metric,
                title: format!(
                    "{}: {what} over {} samples",
                    printable(&self.name),
                    self.rows.len()
                ),
                value_label,
                groups: self
                    .metric_by_controller(values)
                    .into_iter()
                    .map(|(kind, values)| (kind.to_string(), values))
                    .collect(),
            })
            .collect()
    }
}
