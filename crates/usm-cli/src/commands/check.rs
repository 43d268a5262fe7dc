//! `usm-cli check`: a scenario checked for every controller it has, and printed fully resolved.

use usm_scenario::plan::Plan;

use super::scenario_file::ScenarioFile;
use super::warn;
use crate::cli::CheckArgs;
use crate::output::{Failure, emit};
use crate::signals::Signals;

/// Checks `args.scenario` as `run` would for each of its controllers, then prints it with
/// every default filled in: annotated TOML, or JSON.
pub fn check(args: CheckArgs, signals: &Signals) -> Result<(), Failure> {
    let ScenarioFile {
        mut scenario,
        source,
        file,
        stem,
        base_dir,
    } = ScenarioFile::read(&args.scenario, &args.set, signals)?;
    let kinds = scenario.available();
    for &kind in &kinds {
        Plan::new(&scenario, &source, kind, &base_dir).map_err(|e| Failure::scenario(e, &file))?;
    }
    warn::settings(&scenario, &kinds, &base_dir);
    scenario.resolve(&stem, &base_dir);
    let text = if args.json {
        serde_json::to_string_pretty(&scenario).map_err(|e| Failure::io(e.to_string()))?
    } else {
        let text = toml::to_string(&scenario).map_err(|e| Failure::io(e.to_string()))?;
        let value = serde_json::to_value(&scenario).map_err(|e| Failure::io(e.to_string()))?;
        usm_scenario::describe::annotate_toml(&text, &value)
    };
    emit(&format!("{text}\n"), false)
}
