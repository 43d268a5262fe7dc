//! The figures of a trace (Figs. 5-7 of the paper) and of a comparison of controllers, drawn
//! and written: `DIR/<stem>-<figure>.<ext>`, `<figure>` one of [`Figure::name`], and
//! `DIR/<stem>-<name>.<ext>`, `<name>` one of [`COMPARISON`], all together or none.

use crate::inputs::Inputs;
use std::path::{Path, PathBuf};

use usm_sim::trace::read::TraceFile;
use usm_studies::figures::{COMPARISON, Chart, Figure, available, comparison_charts, trace_chart};

use super::chart::render_chart;
use super::files;
use super::format::{ImageFormat, PlotError};

/// What [`write_trace_figures`] did.
#[derive(Clone, Debug, Default)]
pub struct TracePlots {
    /// The files written, in the order of [`Figure::ALL`].
    pub written: Vec<PathBuf>,
    /// The figures left out and why (the controller does not have them).
    pub left_out: Vec<(Figure, String)>,
}

impl TracePlots {
    /// One line per file written, then one for the figures left out, if any.
    pub fn report(&self) -> String {
        let mut text = String::new();
        for path in &self.written {
            text.push_str(&format!("plot: {}\n", path.display()));
        }
        if !self.left_out.is_empty() {
            let why: Vec<String> = self
                .left_out
                .iter()
                .map(|(f, reason)| format!("{} ({reason})", f.name()))
                .collect();
            text.push_str(&format!("left out: {}\n", why.join(", ")));
        }
        text
    }
}

/// The files [`write_trace_figures`] may write for `stem` in `dir` (every figure).
pub fn trace_figure_paths(dir: &Path, stem: &str, format: ImageFormat) -> Vec<PathBuf> {
    Figure::ALL
        .into_iter()
        .map(|f| figure_path(dir, stem, f.name(), format))
        .collect()
}

/// The files [`write_comparison`] may write for `stem` in `dir`.
pub fn comparison_paths(dir: &Path, stem: &str, format: ImageFormat) -> Vec<PathBuf> {
    COMPARISON
        .into_iter()
        .map(|name| figure_path(dir, stem, name, format))
        .collect()
}

/// Where the figure `name` of `stem` goes in `dir`.
fn figure_path(dir: &Path, stem: &str, name: &str, format: ImageFormat) -> PathBuf {
    dir.join(format!("{stem}-{name}.{}", format.extension()))
}

/// Draws `figures` of `trace` (none given: every one its controller has) in `format` at `size`
/// (pixels) and writes them into `dir` as `<stem>-<figure>.<ext>`, all together or none. A
/// figure asked for by name that the controller does not have is an error
/// ([`PlotError::Unavailable`]); one left out of "every one" is listed in
/// [`TracePlots::left_out`]. No figure may be one of `inputs` (what each is and its path).
pub fn write_trace_figures(
    trace: &TraceFile,
    dir: &Path,
    stem: &str,
    format: ImageFormat,
    size: (u32, u32),
    figures: &[Figure],
    inputs: &Inputs,
) -> Result<TracePlots, PlotError> {
    let explicit = !figures.is_empty();
    let wanted: Vec<Figure> = Figure::ALL
        .into_iter()
        .filter(|f| !explicit || figures.contains(f))
        .collect();
    let mut plots = TracePlots::default();
    let mut charts = Vec::new();
    for figure in wanted {
        match trace_chart(trace, figure) {
            Ok(chart) => charts.push((figure_path(dir, stem, figure.name(), format), chart)),
            Err(reason) if explicit => {
                return Err(PlotError::Unavailable {
                    figure: figure.name().to_owned(),
                    reason: format!(
                        "{reason} (the trace's figures are {})",
                        available(trace).join(", ")
                    ),
                });
            }
            // the composite law's figures are drawn where the law ran and left out silently
            // elsewhere: most traces are of the paper's law
            Err(_) if figure.composite_only() => {}
            Err(reason) => plots.left_out.push((figure, reason)),
        }
    }
    plots.written = write_charts(charts, format, size, inputs)?;
    Ok(plots)
}

/// Renders every chart, then writes them all together.
fn write_charts(
    charts: Vec<(PathBuf, Chart)>,
    format: ImageFormat,
    size: (u32, u32),
    inputs: &Inputs,
) -> Result<Vec<PathBuf>, PlotError> {
    let paths: Vec<PathBuf> = charts.iter().map(|(p, _)| p.clone()).collect();
    files::check_inputs(&paths, inputs)?;
    let mut rendered = Vec::with_capacity(charts.len());
    for (path, chart) in charts {
        rendered.push((path, render_chart(&chart, format, size)?));
    }
    files::write_all(rendered)
}

/// The figures of a comparison of controllers, one trace each (in the order given)
/// ([`comparison_charts`]), drawn in `format` at `size` and written into `dir` as
/// `<stem>-<name>.<ext>`, all together or none.
pub fn write_comparison(
    traces: &[TraceFile],
    dir: &Path,
    stem: &str,
    format: ImageFormat,
    size: (u32, u32),
    inputs: &Inputs,
) -> Result<Vec<PathBuf>, PlotError> {
    let charts = comparison_charts(traces).ok_or_else(|| PlotError::Empty {
        title: format!("{stem}: comparison"),
        reason: "no controller's run to compare".to_owned(),
    })?;
    let charts = charts
        .into_iter()
        .map(|(name, chart)| (figure_path(dir, stem, name, format), chart))
        .collect();
    write_charts(charts, format, size, inputs)
}
