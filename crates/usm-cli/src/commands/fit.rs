//! `usm-cli fit`: the least-squares weights of the jump-basis network for a friction model.

use usm_studies::fit;

use super::figures::{check_figure_path, write_figure};
use crate::cli::FitArgs;
use crate::inputs::Inputs;
use crate::output::{Failure, emit, note};
use crate::signals::Signals;

/// Fits, prints the fit (text or JSON) and, with `--plot`, draws it: the figure's path and
/// format are checked before the fit is computed. A signal ends the fit (and a read of its
/// inputs that blocks) with the signal's status, nothing written.
pub fn fit(args: FitArgs, signals: &Signals) -> Result<(), Failure> {
    let study = fit::FitArgs {
        scenario: args.scenario,
        set: args.set,
        nodes: args.nodes,
        vs: args.vs,
        range: args.range,
        from: args.from,
        at: args.at,
        after: args.after,
    };
    if let Some(path) = &args.plot {
        // The fit reads the scenario's friction, not its reference: these are all it reads.
        let mut inputs = Inputs::new();
        for (what, input) in [
            ("the scenario", &study.scenario),
            ("the trace", &study.from),
        ] {
            if let Some(input) = input {
                inputs.push(what, input);
            }
        }
        check_figure_path(path, &inputs)?;
    }
    let outcome = signals.wait_for("fitting", move || fit::run(&study))?;
    let outcome = outcome.map_err(|e| Failure {
        code: e.code,
        message: e.message,
    })?;
    let figure = args
        .plot
        .as_deref()
        .map(|path| write_figure(path, &fit::chart(&outcome)))
        .transpose()?;
    if args.json {
        emit(&format!("{:#}\n", fit::json(&outcome)), false)?;
    } else {
        emit(&fit::text(&outcome), false)?;
    }
    // On stderr: stdout holds the fit alone (its JSON parses as one document).
    if let Some(path) = figure {
        note(&format!("figure: {}", path.display()));
    }
    Ok(())
}
