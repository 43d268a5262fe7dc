//! The warnings a command prints on stderr: settings that are legal but almost surely a
//! mistake, and runs that were not normal runs.

use std::path::Path;

use usm_scenario::{ControllerKind, Scenario};
use usm_sim::runner::RunOutcome;

use crate::output::note;

/// A `[metrics] band` scores only a move: set for a reference that is none, it is unused, and
/// said so once.
pub fn unused_band(band: Option<f64>, outcomes: &[&RunOutcome]) {
    if let Some(band) = band
        && outcomes.iter().any(|o| o.metrics.motion.is_none())
    {
        note(&format!(
            "warning: `metrics.band` = {} mm is not used: the reference is not a move (it does \
             not end at rest away from its start), so there is no settling time to score",
            ismc_nn::Number(band)
        ));
    }
}

/// Settings that are legal but almost surely a mistake (`usm_scenario::warnings`), on stderr.
pub fn settings(scenario: &Scenario, kinds: &[ControllerKind], base: &Path) {
    for warning in usm_scenario::warnings::warnings(scenario, kinds, base) {
        note(&format!("warning: {warning}"));
    }
}

/// A run in which the controller output its safe value is not a normal run: say so.
pub fn faults(outcome: &RunOutcome) {
    let m = &outcome.metrics;
    if m.faults > 0 {
        note(&format!(
            "warning: {}: the controller output its safe value at {} of {} samples \
             (a non-finite or missing measurement, or a numeric fault)",
            outcome.kind, m.faults, m.samples
        ));
    }
}
