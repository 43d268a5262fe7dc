//! `usm-cli run`: one scenario under one controller; its metrics printed, its traces written.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use usm_scenario::plan::{Plan, TraceTargets};
use usm_sim::report;
use usm_sim::runner::{self, RunOutcome};
use usm_sim::trace::STDOUT;

use super::figures::PlotDir;
use super::scenario_file::ScenarioFile;
use super::warn;
use usm_scenario::printable::printable;

use crate::cli::RunArgs;
use crate::inputs::{Inputs, same_file};
use crate::output::{Failure, emit};
use crate::progress::RunBar;
use crate::signals::Signals;

/// Runs `args.scenario`: checks every output path and the scenario before the first sample,
/// shows a progress bar on a terminal, then prints the report.
pub fn run(args: RunArgs, signals: &Signals) -> Result<(), Failure> {
    let file = ScenarioFile::read(&args.scenario, &args.set, signals)?;
    let kind = args.controller.unwrap_or(file.scenario.controller.kind);
    let stdout = Path::new(STDOUT);
    if args.output.as_deref() == Some(stdout) {
        return Err(Failure::usage(
            "-o -: the MCAP trace cannot go to stdout (an MCAP file is written with its index \
             at the end and needs a file); give a file name, or --no-trace --csv - for the \
             trace as CSV on stdout"
                .to_owned(),
        ));
    }
    let csv = args.csv;
    let csv_on_stdout = csv.as_deref() == Some(stdout);
    if csv_on_stdout && args.json {
        return Err(Failure::usage(
            "--csv - and --json would both write to stdout: write the CSV to a file, or leave \
             out --json (with --csv -, the report goes to stderr)"
                .to_owned(),
        ));
    }
    let mut mcap = if args.no_trace {
        None
    } else {
        Some(
            args.output
                .unwrap_or_else(|| PathBuf::from(format!("{}.mcap", file.stem))),
        )
    };
    let inputs = file.inputs();
    check_outputs(
        &inputs,
        mcap.as_ref(),
        csv.as_ref().filter(|_| !csv_on_stdout),
    )?;
    let mut plot = args
        .plot
        .map(|dir| PlotDir::new(&dir, "run --plot", args.plot_format))
        .transpose()?;
    if let Some(plot) = &mut plot {
        let mut inputs = inputs.clone();
        if let Some(m) = &mcap {
            inputs.push("the trace", m);
        }
        if let Some(c) = &csv {
            inputs.push("the CSV trace", c);
        }
        plot.check(&plot.trace_paths(&file.stem), &inputs)?;
        plot.trace_target(&mut mcap, &format!("{}.mcap", file.stem))?;
    }
    let plan = Plan::new(&file.scenario, &file.source, kind, &file.base_dir)
        .and_then(|plan| plan.trace_to(&file.source, TraceTargets { mcap, csv }))
        .map_err(|e| file.failure(e))?;
    // warnings only on a scenario that can run
    warn::settings(&file.scenario, &[kind], &file.base_dir);
    let mut bar = RunBar::new(kind.name().to_owned(), Instant::now());
    // The CSV on the same terminal would be broken up by the bar's redraws.
    bar.on &= !(csv_on_stdout && std::io::stdout().is_terminal());
    let staged = runner::run_staged(plan, signals.stop(), &mut bar);
    // The bar is gone before anything else is printed.
    drop(bar);
    let mut outcome = staged
        .and_then(runner::Staged::commit)
        .map_err(|e| Failure::run(e, &file.file, signals.status()))?;
    if let Some(plot) = &plot {
        plot.after_run(&mut outcome, &file.stem, signals)?;
    }
    warn::faults(&outcome);
    warn::unused_band(file.scenario.metrics.band, &[&outcome]);
    emit(
        &report_text(&file.scenario.name, &outcome, args.json),
        csv_on_stdout,
    )
}

/// No trace may overwrite the scenario file or its CSV reference, nor the MCAP and CSV traces
/// be one file.
fn check_outputs(
    inputs: &Inputs,
    mcap: Option<&PathBuf>,
    csv: Option<&PathBuf>,
) -> Result<(), Failure> {
    for (flag, out) in [("run -o", mcap), ("run --csv", csv)] {
        if let Some(out) = out {
            inputs.check(flag, out).map_err(Failure::usage)?;
        }
    }
    if let (Some(m), Some(c)) = (mcap, csv)
        && same_file(m, c)
    {
        return Err(Failure::usage(format!(
            "the MCAP and the CSV trace are both {}: give them different names",
            m.display()
        )));
    }
    Ok(())
}

/// The report of a run: its metrics as a table, or as JSON for scripts.
fn report_text(name: &str, outcome: &RunOutcome, json: bool) -> String {
    if json {
        let value = serde_json::json!({
            "scenario": name,
            "controller": outcome.kind.name(),
            "metrics": outcome.metrics,
            // u at a limit for more than 1 % of the samples (usm_sim::report::is_saturated)
            "saturated": usm_sim::report::is_saturated(&outcome.metrics),
            "trace": outcome.mcap,
            "csv": outcome.csv,
        });
        return format!("{value:#}\n");
    }
    let mut text = format!(
        "{}: {}, {} samples\n\n",
        printable(name),
        outcome.kind,
        outcome.metrics.samples
    );
    text.push_str(&report::table(&[(outcome.kind.name(), &outcome.metrics)]));
    for (what, path) in [("trace", &outcome.mcap), ("csv", &outcome.csv)] {
        if let Some(path) = path {
            let shown = if path == Path::new(STDOUT) {
                "stdout".to_owned()
            } else {
                path.display().to_string()
            };
            text.push_str(&format!(
                "\n{what}: {shown} ({} records)\n",
                outcome.records
            ));
        }
    }
    text
}
