//! `usm-cli analyze`: the linear sampled loop of a scenario's controller.

use usm_scenario::plan::Plan;
use usm_studies::analysis;

use super::scenario_file::ScenarioFile;
use super::warn;
use crate::cli::AnalyzeArgs;
use crate::output::{Failure, emit};
use crate::signals::Signals;

/// Checks `args.scenario` for its controller (or `--controller`), analyses the loop and prints
/// the analysis as text or JSON, after the scenario's warnings on stderr. A setting the analysis cannot handle is located in the file
/// as any scenario error is.
pub fn analyze(args: AnalyzeArgs, signals: &Signals) -> Result<(), Failure> {
    let file = ScenarioFile::read(&args.scenario, &args.set, signals)?;
    let kind = args.controller.unwrap_or(file.scenario.controller.kind);
    let plan = Plan::new(&file.scenario, &file.source, kind, &file.base_dir)
        .map_err(|e| file.failure(e))?;
    // as `run`, warnings only for a scenario that can run (a reference the drive cannot
    // follow is a limit the linear analysis does not see)
    warn::settings(&file.scenario, &[kind], &file.base_dir);
    let analysis = analysis::analyze(&file.scenario, &plan)
        .map_err(|e| file.failure(file.source.error_at(&e.key, e.message)))?;
    let text = if args.json {
        let json =
            serde_json::to_string_pretty(&analysis).map_err(|e| Failure::io(e.to_string()))?;
        format!("{json}\n")
    } else {
        analysis.to_text()
    };
    emit(&text, false)
}
