//! `usm-cli plot TRACE.mcap`: the figures of a trace.

use usm_sim::trace::read::read_trace;

use super::figures::{PlotDir, read_failure};
use crate::cli::PlotArgs;
use crate::inputs::Inputs;
use crate::output::{Failure, emit};
use crate::render;
use crate::signals::Signals;

/// `usm-cli plot`: the figures of the trace `args.trace`, written into `args.output`.
pub fn plot(args: &PlotArgs, signals: &Signals) -> Result<(), Failure> {
    let (trace, dir, format, figures, size) = (
        args.trace.as_path(),
        args.output.as_path(),
        args.format,
        &args.figures,
        args.size,
    );
    let target = PlotDir::new(dir, "plot -o", format)?;
    let file = read_trace(trace).map_err(read_failure)?;
    let stem = trace
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "trace".to_owned());
    target.check(
        &target.trace_paths(&stem),
        &Inputs::new().with("the trace", trace),
    )?;
    let plots = target.write(signals, || {
        render::write_trace_figures(&file, dir, &stem, format, size, figures, &Inputs::new())
    })?;
    emit(&plots.report(), false)
}
