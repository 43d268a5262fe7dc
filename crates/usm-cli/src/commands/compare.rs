//! `usm-cli compare`: one scenario under several controllers, their metrics side by side and
//! their traces written all together or none.

use std::time::Instant;

use usm_scenario::ControllerKind;
use usm_scenario::plan::{Plan, TraceTargets};
use usm_sim::metrics::Metrics;
use usm_sim::report;
use usm_sim::runner::{self, RunError, RunOutcome};

use super::figures::PlotDir;
use super::outputs::TraceFolders;
use super::scenario_file::ScenarioFile;
use super::warn;
use usm_scenario::printable::printable;

use crate::cli::CompareArgs;
use crate::output::{Failure, emit};
use crate::progress::RunBar;
use crate::signals::Signals;

/// A controller whose run diverged: its time (s) and the message.
type Diverged = (ControllerKind, f64, String);

/// Runs `args.scenario` under each controller: every controller's plan and every output path
/// checked before any runs; a controller that diverges does not stop the others.
pub fn compare(args: CompareArgs, signals: &Signals) -> Result<(), Failure> {
    let file = ScenarioFile::read(&args.scenario, &args.set, signals)?;
    let kinds = if args.controllers.is_empty() {
        file.available()
    } else {
        args.controllers
    };
    let folders = TraceFolders::new(args.output, args.csv, &file.scenario.name)?;
    let mut targets: Vec<TraceTargets> = kinds.iter().map(|&kind| folders.targets(kind)).collect();
    let inputs = file.inputs();
    folders.check_paths(&targets, &inputs)?;
    let mut plot = args
        .plot
        .map(|dir| PlotDir::new(&dir, "compare --plot", args.plot_format))
        .transpose()?;
    if let Some(plot) = &mut plot {
        let mut inputs = inputs.clone();
        for t in &targets {
            if let Some(m) = &t.mcap {
                inputs.push("a trace", m);
            }
            if let Some(c) = &t.csv {
                inputs.push("a CSV trace", c);
            }
        }
        plot.check(&plot.comparison_paths(&file.stem), &inputs)?;
        for (kind, t) in kinds.iter().zip(&mut targets) {
            plot.trace_target(&mut t.mcap, &format!("{}.mcap", kind.name()))?;
        }
    }
    // Every controller's plan before any runs.
    let plans = kinds
        .iter()
        .zip(targets)
        .map(|(&kind, targets)| {
            Plan::new(&file.scenario, &file.source, kind, &file.base_dir)
                .and_then(|plan| plan.trace_to(&file.source, targets))
                .map_err(|e| file.failure(e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    warn::settings(&file.scenario, &kinds, &file.base_dir);
    let created = folders.create()?;
    // A controller that diverges does not stop the others: their results are printed, the
    // diverged one named with its time, and the exit status is 1. Their traces are committed
    // together, and only if none diverged.
    let started = Instant::now();
    let count = plans.len();
    let mut staged = Vec::new();
    let mut diverged: Vec<Diverged> = Vec::new();
    for (i, plan) in plans.into_iter().enumerate() {
        let kind = plan.kind;
        let mut bar = RunBar::new(format!("{kind} ({}/{count})", i + 1), started);
        let result = runner::run_staged(plan, signals.stop(), &mut bar);
        drop(bar);
        match result {
            Ok(run) => {
                warn::faults(&run.outcome);
                staged.push(run);
            }
            Err(err @ RunError::Diverged { t, .. }) => diverged.push((kind, t, err.to_string())),
            Err(err) => {
                drop(staged);
                created.remove_if_empty();
                return Err(match err {
                    RunError::Overflow { .. } => Failure::io(format!("{kind}: {err}")),
                    RunError::Interrupted { .. } => Failure {
                        code: signals.status(),
                        message: format!("{kind}: {err}"),
                    },
                    err => Failure::run(err, &file.file, signals.status()),
                });
            }
        }
    }
    let ran: Vec<&RunOutcome> = staged.iter().map(|run| &run.outcome).collect();
    warn::unused_band(file.scenario.metrics.band, &ran);
    let outcomes = if diverged.is_empty() {
        let mut outcomes = runner::commit_all(staged).map_err(|e| {
            created.remove_if_empty();
            Failure::run(e, &file.file, signals.status())
        })?;
        if let Some(plot) = &plot {
            plot.after_compare(&mut outcomes, &file.stem, signals)?;
        }
        outcomes
    } else {
        // No partial set: the traces of the runs that ended are dropped (removed).
        let outcomes = staged.into_iter().map(|run| run.outcome).collect();
        created.remove_if_empty();
        outcomes
    };
    emit(
        &report_text(&file.scenario.name, &outcomes, &diverged, args.json),
        false,
    )?;
    match diverged.len() {
        0 => Ok(()),
        n => Err(Failure::io(
            diverged
                .iter()
                .map(|(kind, _, message)| format!("{kind}: {message}"))
                .chain([format!("{n} of {} controllers diverged", kinds.len())])
                .chain(folders.any().then(|| {
                    "no trace was written: the traces of a comparison are written all \
                     together or not at all"
                        .to_owned()
                }))
                .collect::<Vec<_>>()
                .join("\nerror: "),
        )),
    }
}

/// The report of a comparison: the controllers' metrics side by side, or as JSON; `diverged`:
/// the controllers whose runs diverged, with the time (s) and the message.
fn report_text(name: &str, outcomes: &[RunOutcome], diverged: &[Diverged], json: bool) -> String {
    if json {
        let results: Vec<_> = outcomes
            .iter()
            .map(|o| {
                let mut result = serde_json::json!({
                    "controller": o.kind.name(),
                    "metrics": o.metrics,
                    // u at a limit for more than 1 % of the samples
                    "saturated": usm_sim::report::is_saturated(&o.metrics),
                });
                for (key, path) in [("trace", &o.mcap), ("csv", &o.csv)] {
                    if let Some(path) = path {
                        result[key] = serde_json::json!(path);
                    }
                }
                result
            })
            .chain(diverged.iter().map(|(kind, t, message)| {
                serde_json::json!({
                    "controller": kind.name(),
                    "diverged": { "t": t, "message": message },
                })
            }))
            .collect();
        let value = serde_json::json!({ "scenario": name, "results": results });
        return format!("{value:#}\n");
    }
    let columns: Vec<(&str, &Metrics)> = outcomes
        .iter()
        .map(|o| (o.kind.name(), &o.metrics))
        .collect();
    let mut text = format!("{}\n\n", printable(name));
    if !columns.is_empty() {
        text.push_str(&report::table(&columns));
    }
    for (kind, t, _) in diverged {
        text.push_str(&format!("\n{kind}: diverged at t = {t} s (no metrics)\n"));
    }
    let written: Vec<String> = outcomes
        .iter()
        .flat_map(|o| {
            [("trace", &o.mcap), ("csv", &o.csv)]
                .into_iter()
                .filter_map(move |(what, path)| {
                    path.as_ref().map(|p| {
                        format!("{what} {}: {} ({} records)", o.kind, p.display(), o.records)
                    })
                })
        })
        .collect();
    if !written.is_empty() {
        text.push('\n');
        for line in written {
            text.push_str(&line);
            text.push('\n');
        }
    }
    text
}
