//! The runner: a checked plan ([`usm_scenario::plan::Plan`]) in, a run out. It runs the
//! discrete loop of docs/design.md §2 (the module `sample_loop`), scores it ([`crate::metrics`]) and
//! streams its trace ([`crate::trace`]); what it receives is already checked, so the only
//! errors it has are those of the run itself (a write that fails, a loop that diverges, a
//! signal).

mod error;
mod progress;
mod sample_loop;
mod step;

pub use error::RunError;
pub use progress::{PROGRESS_EVERY, Progress};

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use usm_scenario::ControllerKind;
use usm_scenario::parse::Parsed;
use usm_scenario::plan::{Plan, TraceTargets};

use crate::metrics::{Metrics, MetricsAccumulator};
use crate::trace::{CompletedTrace, TraceError, TraceWriter, Written, commit_together};
use sample_loop::{Loop, time_ns};

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The controller that ran.
    pub kind: ControllerKind,
    /// Its scores.
    pub metrics: Metrics,
    /// Trace records written (after decimation).
    pub records: u64,
    /// The MCAP file written, if any.
    pub mcap: Option<PathBuf>,
    /// The CSV file written, if any.
    pub csv: Option<PathBuf>,
}

/// Runs `plan`, streaming its trace to the plan's targets ([`Plan::trace_to`]); a trace file
/// appears under its final name only when complete. Setting `stop` (e.g. from a Ctrl-C
/// handler) ends the run at the next sample with [`RunError::Interrupted`], and no trace; a
/// state beyond the plan's divergence bounds ends it with [`RunError::Diverged`], and no
/// trace. [`run_staged`] is the same run with a progress observer, and its trace left to be
/// committed.
///
/// # Errors
/// How the run failed ([`RunError`]); never [`RunError::Scenario`]: the plan is checked.
pub fn run(plan: Plan, stop: &AtomicBool) -> Result<RunOutcome, RunError> {
    run_staged(plan, stop, &mut ())?.commit()
}

/// A finished run whose trace is complete but not yet under its final names: what
/// [`run_staged`] returns. [`Staged::commit`] renames the trace into place; [`commit_all`] does
/// so for several runs at once (all or nothing); dropped, it leaves no trace.
#[derive(Debug)]
pub struct Staged {
    /// The run's result; its `mcap` and `csv` are set by the commit.
    pub outcome: RunOutcome,
    trace: Option<CompletedTrace>,
}

impl Staged {
    /// Renames the run's trace files into place and returns the outcome with their paths.
    pub fn commit(self) -> Result<RunOutcome, RunError> {
        let mut outcome = self.outcome;
        if let Some(trace) = self.trace {
            let Written { mcap, csv } = trace.commit()?;
            (outcome.mcap, outcome.csv) = (mcap, csv);
        }
        Ok(outcome)
    }
}

/// Renames the traces of several runs into place together ([`commit_together`]): every final
/// name is checked before the first rename, and if one fails, the new files of the others are
/// removed again, so that the set of traces appears whole or not at all (as far as the
/// filesystem allows: a file that replaced an existing one cannot be restored).
pub fn commit_all(runs: Vec<Staged>) -> Result<Vec<RunOutcome>, RunError> {
    let (mut outcomes, traces): (Vec<RunOutcome>, Vec<Option<CompletedTrace>>) =
        runs.into_iter().map(|r| (r.outcome, r.trace)).unzip();
    let with_trace: Vec<usize> = (0..traces.len()).filter(|&i| traces[i].is_some()).collect();
    let written = commit_together(traces.into_iter().flatten().collect())?;
    for (i, Written { mcap, csv }) in with_trace.into_iter().zip(written) {
        outcomes[i].mcap = mcap;
        outcomes[i].csv = csv;
    }
    Ok(outcomes)
}

/// [`run`], telling `progress` how far it has come, and leaving its trace complete under
/// temporary names until the returned [`Staged`] is committed. The samples, metrics and trace
/// are the same with any `progress`: it only observes.
///
/// # Errors
/// As [`run`].
pub fn run_staged(
    plan: Plan,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<Staged, RunError> {
    let scenario_json = serde_json::to_string(&plan.resolved).map_err(TraceError::from)?;
    let mut trace = TraceWriter::start(
        plan.targets.mcap.as_deref(),
        plan.targets.csv.as_deref(),
        &scenario_json,
        &plan.mcap,
    )?;
    let Plan {
        kind,
        controller,
        ts,
        sim,
        reference,
        mut sensor,
        mut actuator,
        mut sensor_faults,
        actuator_faults,
        samples,
        bounds,
        motion,
        resolved,
        ..
    } = plan;
    let mut metrics = MetricsAccumulator::new(ts, resolved.metrics.t_settle);
    if let Some(motion) = motion {
        metrics = metrics.with_move(motion);
    }
    let samples_loop = Loop {
        controller: &controller,
        reference: &reference,
        sensor: &mut sensor,
        actuator: &mut actuator,
        sensor_faults: &mut sensor_faults,
        actuator_faults: &actuator_faults,
        ts,
        samples,
        metrics,
        trace: trace.as_mut(),
        every: resolved.trace.every,
        records: 0,
        stop,
        bounds,
        kind,
        progress,
    };
    // The loop is compiled for each friction model and controller: no dispatch per stage.
    let (mut metrics, records) = sim.specialise(samples_loop)?;
    metrics.controller = Some(kind);
    if let Some(err) = overflow(&metrics, trace.is_some()) {
        // The trace is dropped unfinished: its temporary files are removed.
        return Err(err);
    }
    let end_ns = time_ns(samples.saturating_sub(1), ts);
    let trace = trace.map(|t| t.complete(end_ns, &metrics)).transpose()?;
    Ok(Staged {
        outcome: RunOutcome {
            kind,
            metrics,
            records,
            mcap: None,
            csv: None,
        },
        trace,
    })
}

/// [`RunError::Overflow`] for the first metric of `m` that is not finite though the signal it
/// sums is (the state stayed inside its divergence bounds); `trace`: whether a trace was asked
/// for.
fn overflow(m: &Metrics, trace: bool) -> Option<RunError> {
    let sums = [
        ("e_rms", m.e_rms, "e", m.e_max, "mm"),
        ("iae", m.iae, "e", m.e_max, "mm"),
        ("u_rms", m.u_rms, "u", m.u_max, "V"),
        ("u_tv", m.u_tv, "u", m.u_max, "V"),
    ];
    sums.into_iter()
        .find(|s| !s.1.is_finite())
        .map(|(metric, _, signal, largest, unit)| RunError::Overflow {
            metric,
            signal,
            largest,
            unit,
            trace,
        })
}

/// A run of a parsed scenario, with the settings a caller gives beside it: the plan of
/// [`Plan::new`] with its trace to `targets` ([`Plan::trace_to`]), run by [`run`].
///
/// ```no_run
/// use std::path::Path;
/// use std::sync::atomic::AtomicBool;
/// use usm_scenario::parse::{self, Format};
/// use usm_scenario::plan::TraceTargets;
/// use usm_sim::runner::Run;
///
/// let bytes = std::fs::read("configs/paper.toml")?;
/// let stop = AtomicBool::new(false);
/// let run = Run { controller: None, base_dir: Path::new("configs"), targets: &TraceTargets::default(), stop: &stop };
/// let outcome = run.on(&parse::parse(&bytes, Format::Toml, &[])?)?;
/// println!("e_ss = {:?} mm", outcome.metrics.e_ss);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Run<'a> {
    /// The controller to run; `None`: the scenario's `controller.kind`.
    pub controller: Option<ControllerKind>,
    /// The folder relative CSV reference paths are taken from.
    pub base_dir: &'a Path,
    /// Where the traces go.
    pub targets: &'a TraceTargets,
    /// Set to stop the run at the next sample.
    pub stop: &'a AtomicBool,
}

impl Run<'_> {
    /// Checks `parsed` into a plan and runs it.
    ///
    /// # Errors
    /// The scenario's first error ([`RunError::Scenario`]), or how the run failed.
    pub fn on(self, parsed: &Parsed) -> Result<RunOutcome, RunError> {
        let kind = self.controller.unwrap_or(parsed.scenario.controller.kind);
        let plan = Plan::new(&parsed.scenario, &parsed.source, kind, self.base_dir)?
            .trace_to(&parsed.source, self.targets.clone())?;
        run(plan, self.stop)
    }
}
