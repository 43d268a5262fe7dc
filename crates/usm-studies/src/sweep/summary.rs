//! A sweep's summary: percentiles of each controller's metrics over the samples, and how often
//! each controller wins.
//!
//! Percentiles are nearest-rank: the p-th percentile of n values is the ceil(p n / 100)-th
//! smallest (the first for p = 0), always one of the values; p50 of 1, 2, 3, 4 is 2, p95 of
//! twenty values is the 19th smallest, p100 the largest. They are taken over the runs that
//! ended (diverged and failed runs have no metrics, and are counted apart).
//!
//! A sample's winner is the controller with the lowest `e_ss` among those whose run ended,
//! when every other's is more than [`TIE_MARGIN`] (2 %) above it; a sample in which another
//! comes within that margin is a tie (no winner: 3.0935 against 3.0938 mm is not a victory),
//! and one in which no run ended has no winner either.

use serde::Serialize;

use usm_scenario::scenario::ControllerKind;

use super::result::{RunStatus, SweepResult};

/// The nearest-rank `p`-th percentile (0 <= p <= 100) of `values`; none when empty. NaN sorts
/// last (a metric is finite for a run that ended).
pub fn percentile(values: &[f64], p: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let rank = ((p / 100.0) * n as f64).ceil() as usize;
    Some(sorted[rank.clamp(1, n) - 1])
}

/// p50, p95 and the largest value of one metric.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// The median (nearest rank).
    pub p50: f64,
    /// The 95th percentile (nearest rank).
    pub p95: f64,
    /// The largest value.
    pub max: f64,
}

impl Spread {
    /// The spread of `values`; none when empty.
    pub fn of(values: &[f64]) -> Option<Self> {
        Some(Self {
            p50: percentile(values, 50.0)?,
            p95: percentile(values, 95.0)?,
            max: percentile(values, 100.0)?,
        })
    }
}

/// One controller's results over the samples.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerSummary {
    /// The controller.
    pub controller: ControllerKind,
    /// Runs that ended, with metrics.
    pub ended: usize,
    /// Runs that diverged ([`usm_sim::runner::RunError::Diverged`]).
    pub diverged: usize,
    /// Runs that failed otherwise (a simulation error or an overflowing metric).
    pub failed: usize,
    /// Samples this controller won (lowest e_ss, by more than [`TIE_MARGIN`]).
    pub wins: usize,
    /// Runs that ended with `u` at a limit for more than 1 % of their samples
    /// ([`usm_sim::report::is_saturated`]): their errors are the drive's as much as the
    /// controller's.
    pub saturated: usize,
    /// Steady-state error band (mm) over the runs that ended and scored one.
    pub e_ss: Option<Spread>,
    /// RMS error (mm).
    pub e_rms: Option<Spread>,
    /// Control total variation per second (V/s).
    pub u_tv: Option<Spread>,
}

/// The summary of a sweep's samples.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Per controller, in the sweep's order.
    pub controllers: Vec<ControllerSummary>,
    /// Samples in which two or more controllers came within [`TIE_MARGIN`] of the lowest e_ss.
    pub ties: usize,
    /// Samples in which no controller's run ended with an e_ss.
    pub no_winner: usize,
}

/// Who won a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Winner {
    /// The controller at this index, alone with the lowest e_ss.
    One(usize),
    /// Two or more share the lowest e_ss exactly.
    Tie,
    /// No run ended with an e_ss.
    Nobody,
}

/// The relative margin by which a sample's lowest `e_ss` must beat every other to win: 2 %.
pub const TIE_MARGIN: f64 = 0.02;

/// The winner among `e_ss`, one per controller (none for a run without one): the lowest, if
/// every other is above it by more than [`TIE_MARGIN`] of it, else a tie.
pub fn winner(e_ss: &[Option<f64>]) -> Winner {
    let Some(best) = e_ss.iter().flatten().copied().min_by(f64::total_cmp) else {
        return Winner::Nobody;
    };
    let close: Vec<usize> = (0..e_ss.len())
        .filter(|&i| e_ss[i].is_some_and(|e| e <= best + TIE_MARGIN * best.abs()))
        .collect();
    match close[..] {
        [one] => Winner::One(one),
        _ => Winner::Tie,
    }
}

/// The summary of `result`'s samples.
pub fn summarize(result: &SweepResult) -> Summary {
    let kinds = &result.controllers;
    let mut wins = vec![0; kinds.len()];
    let (mut ties, mut no_winner) = (0, 0);
    for row in &result.rows {
        let e_ss: Vec<Option<f64>> = row
            .runs
            .iter()
            .map(|r| match r {
                RunStatus::Ended(m) => m.e_ss.filter(|e| e.is_finite()),
                _ => None,
            })
            .collect();
        match winner(&e_ss) {
            Winner::One(i) => wins[i] += 1,
            Winner::Tie => ties += 1,
            Winner::Nobody => no_winner += 1,
        }
    }
    let controllers = kinds
        .iter()
        .enumerate()
        .map(|(c, &controller)| {
            let runs = result.rows.iter().map(|row| &row.runs[c]);
            let ended: Vec<&usm_sim::metrics::Metrics> = runs
                .clone()
                .filter_map(|r| match r {
                    RunStatus::Ended(m) => Some(m.as_ref()),
                    _ => None,
                })
                .collect();
            let metric = |f: &dyn Fn(&usm_sim::metrics::Metrics) -> Option<f64>| {
                let values: Vec<f64> = ended.iter().filter_map(|m| f(m)).collect();
                Spread::of(&values)
            };
            ControllerSummary {
                controller,
                ended: ended.len(),
                diverged: runs
                    .clone()
                    .filter(|r| matches!(r, RunStatus::Diverged { .. }))
                    .count(),
                failed: runs
                    .filter(|r| matches!(r, RunStatus::Failed { .. }))
                    .count(),
                wins: wins[c],
                saturated: ended
                    .iter()
                    .filter(|m| usm_sim::report::is_saturated(m))
                    .count(),
                e_ss: metric(&|m| m.e_ss),
                e_rms: metric(&|m| Some(m.e_rms)),
                u_tv: metric(&|m| Some(m.u_tv)),
            }
        })
        .collect();
    Summary {
        controllers,
        ties,
        no_winner,
    }
}

/// How one metric's numbers are printed, the same for every controller and column, so that
/// they compare at a glance: 4 significant digits of the smallest, in fixed point when every
/// value lies in [1e-3, 1e4), else all in exponent form (`2.300e-3` beside `9.865e-4`, never
/// `0.0023` beside `9.865e-4`); `-` for none.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Style {
    /// Fixed point with this many decimals.
    Fixed(usize),
    /// `{:.3e}`.
    Exponent,
}

impl Style {
    /// The style for `values` (finite, non-zero ones decide).
    fn of(values: impl Iterator<Item = f64>) -> Self {
        let magnitudes: Vec<f64> = values
            .filter(|x| x.is_finite() && *x != 0.0)
            .map(f64::abs)
            .collect();
        let (Some(lo), Some(hi)) = (
            magnitudes.iter().copied().reduce(f64::min),
            magnitudes.iter().copied().reduce(f64::max),
        ) else {
            return Style::Fixed(0);
        };
        if lo >= 1e-3 && hi < 1e4 {
            Style::Fixed((3 - lo.log10().floor() as i32).max(0) as usize)
        } else {
            Style::Exponent
        }
    }

    fn cell(self, x: Option<f64>) -> String {
        match (x, self) {
            (None, _) => "-".to_owned(),
            (Some(0.0), _) => "0".to_owned(),
            (Some(x), _) if !x.is_finite() => format!("{x}"),
            (Some(x), Style::Fixed(d)) => format!("{x:.d$}"),
            (Some(x), Style::Exponent) => format!("{x:.3e}"),
        }
    }
}

impl Summary {
    /// The table `sweep` prints: one line per controller and metric with p50, p95 and max, then
    /// the wins, ties and the runs that did not end.
    pub fn table(&self, samples: usize) -> String {
        let mut rows: Vec<[String; 5]> =
            vec![["controller", "metric", "p50", "p95", "max"].map(str::to_owned)];
        type Pick = fn(&ControllerSummary) -> Option<Spread>;
        let metrics: [(&str, Pick); 3] = [
            ("e_ss (mm)", |c| c.e_ss),
            ("e_rms (mm)", |c| c.e_rms),
            ("u_tv (V/s)", |c| c.u_tv),
        ];
        let styles: Vec<Style> = metrics
            .iter()
            .map(|(_, pick)| {
                Style::of(
                    self.controllers
                        .iter()
                        .filter_map(pick)
                        .flat_map(|s| [s.p50, s.p95, s.max]),
                )
            })
            .collect();
        for c in &self.controllers {
            for ((name, pick), style) in metrics.iter().zip(&styles) {
                let spread = pick(c);
                rows.push([
                    c.controller.name().to_owned(),
                    (*name).to_owned(),
                    style.cell(spread.map(|s| s.p50)),
                    style.cell(spread.map(|s| s.p95)),
                    style.cell(spread.map(|s| s.max)),
                ]);
            }
        }
        let widths: Vec<usize> = (0..5)
            .map(|i| rows.iter().map(|r| r[i].len()).max().unwrap_or(0))
            .collect();
        let mut text = String::new();
        for row in &rows {
            let line: Vec<String> = row
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    if i < 2 {
                        format!("{s:<w$}", w = widths[i])
                    } else {
                        format!("{s:>w$}", w = widths[i])
                    }
                })
                .collect();
            text.push_str(line.join("  ").trim_end());
            text.push('\n');
        }
        let share = |n: usize| {
            if samples == 0 {
                String::new()
            } else {
                format!(" ({:.0} %)", 100.0 * n as f64 / samples as f64)
            }
        };
        let wins: Vec<String> = self
            .controllers
            .iter()
            .map(|c| format!("{} {}{}", c.controller, c.wins, share(c.wins)))
            .collect();
        text.push_str(&format!(
            "\nwins (lowest e_ss of a sample, by more than 2 %): {}; ties {}, no winner {}\n",
            wins.join(", "),
            self.ties,
            self.no_winner
        ));
        let saturated: Vec<String> = self
            .controllers
            .iter()
            .filter(|c| c.saturated > 0)
            .map(|c| format!("{} in {} of {} runs", c.controller, c.saturated, c.ended))
            .collect();
        if !saturated.is_empty() {
            text.push_str(&format!(
                "saturated (u at a limit for more than 1 % of the run): {}\n",
                saturated.join(", ")
            ));
        }
        let lost: Vec<String> = self
            .controllers
            .iter()
            .filter(|c| c.diverged + c.failed > 0)
            .map(|c| {
                format!(
                    "{} diverged in {} and failed in {} of {samples} samples",
                    c.controller, c.diverged, c.failed
                )
            })
            .collect();
        if samples == 0 {
            text.push_str(
                "e_ss: none scored (no sample to run: this part of the sweep is empty)\n",
            );
        } else if self.controllers.iter().all(|c| c.ended == 0) {
            text.push_str(
                "e_ss: none scored (no run ended: each diverged or failed), so no sample has a \
                 winner\n",
            );
        } else if self.controllers.iter().all(|c| c.e_ss.is_none()) {
            text.push_str(
                "e_ss: none scored (the runs end before `metrics.t_settle`), so no sample has \
                 a winner\n",
            );
        }
        if lost.is_empty() {
            text.push_str("diverged: none\n");
        } else {
            text.push_str(&format!("diverged: {}\n", lost.join("; ")));
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Nearest rank by hand: for 1..=20, p50 is the 10th value, p95 the 19th; for five values
    /// 3, 1, 4, 1, 5 (sorted 1, 1, 3, 4, 5): p50 is the ceil(2.5) = 3rd, 3; p95 the
    /// ceil(4.75) = 5th, 5; p20 the 1st, 1; p0 the smallest.
    #[test]
    fn percentiles_are_nearest_rank() {
        let twenty: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(percentile(&twenty, 50.0), Some(10.0));
        assert_eq!(percentile(&twenty, 95.0), Some(19.0));
        assert_eq!(percentile(&twenty, 100.0), Some(20.0));
        let five = [3.0, 1.0, 4.0, 1.0, 5.0];
        assert_eq!(percentile(&five, 50.0), Some(3.0));
        assert_eq!(percentile(&five, 95.0), Some(5.0));
        assert_eq!(percentile(&five, 20.0), Some(1.0));
        assert_eq!(percentile(&five, 0.0), Some(1.0));
        assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0], 50.0), Some(2.0));
        assert_eq!(percentile(&[], 50.0), None);
    }

    /// The winner is the lowest e_ss alone; an exact tie is no one's; runs without a value do
    /// not compete; none with a value: no winner.
    #[test]
    fn winners_by_hand() {
        assert_eq!(winner(&[Some(2.0), Some(1.0), Some(3.0)]), Winner::One(1));
        assert_eq!(winner(&[Some(1.0), Some(1.0), Some(3.0)]), Winner::Tie);
        // within 2 % of the lowest is a tie; beyond it, a win
        assert_eq!(winner(&[Some(3.0938), Some(3.0935)]), Winner::Tie);
        assert_eq!(winner(&[Some(1.0199), Some(1.0)]), Winner::Tie);
        assert_eq!(winner(&[Some(1.0201), Some(1.0)]), Winner::One(1));
        assert_eq!(winner(&[Some(0.0), Some(0.0)]), Winner::Tie);
        assert_eq!(winner(&[Some(0.0), Some(1e-300)]), Winner::One(0));
        assert_eq!(winner(&[None, Some(5.0), Some(3.0)]), Winner::One(2));
        assert_eq!(winner(&[None, None]), Winner::Nobody);
    }
}

#[cfg(test)]
mod style_tests {
    use super::Style;

    /// One style per metric, by hand: 4 significant digits of the smallest value in fixed
    /// point inside [1e-3, 1e4), else exponent form for all.
    #[test]
    fn a_metric_is_printed_in_one_style() {
        let fixed = Style::of([0.0017, 0.0018].into_iter());
        assert_eq!(fixed, Style::Fixed(6));
        assert_eq!(fixed.cell(Some(0.0017)), "0.001700");
        assert_eq!(fixed.cell(Some(0.0018)), "0.001800");
        let mixed = Style::of([0.0023, 9.865e-4].into_iter());
        assert_eq!(mixed, Style::Exponent);
        assert_eq!(mixed.cell(Some(0.0023)), "2.300e-3");
        assert_eq!(mixed.cell(Some(9.865e-4)), "9.865e-4");
        let volts = Style::of([751.8382, 830.6635].into_iter());
        assert_eq!(volts.cell(Some(751.8382)), "751.8");
        assert_eq!(Style::of([1e5, 2.0].into_iter()), Style::Exponent);
        assert_eq!(volts.cell(None), "-");
        assert_eq!(volts.cell(Some(0.0)), "0");
    }
}
