//! Figures drawn: the charts of `usm_studies::figures` (line charts of time series) and
//! distributions of a metric, written as SVG (the default) or PNG, and the figures of a trace
//! (Figs. 5-7 of the paper: tracking, error, control, friction against the network's estimate,
//! weights W and gain km; and the composite law's excitation lambda_min(Q) and prediction
//! error |zeta|) ([`trace_figures`]).
//!
//! Every figure has a title, labelled axes with their units, and a legend where it has several
//! series. Text is laid out with a font bundled into the program (DejaVu Sans, cut down; see
//! `assets/fonts/LICENSE-DejaVu.txt`), so that nothing depends on the fonts of the machine: an
//! SVG names the family `sans-serif` for its viewer, a PNG is rasterised with the bundled font.
//!
//! Long series are thinned for drawing ([`decimate`](thin::decimate)): per pixel column the first, the
//! smallest, the largest and the last point are kept, so the drawn envelope is that of every
//! sample, and the SVG of a 50 000-sample trace stays some tens of kB.
//!
//! The output is deterministic (the same input gives the same bytes) and written whole or not
//! at all: each file is written under a temporary name beside its final one and renamed into
//! place once complete; a set of figures is renamed together once all are drawn (see
//! [`files`]).

mod chart;
mod draw;
pub mod files;
mod format;
mod thin;
pub mod trace_figures;

pub use chart::{render_distribution, write_chart};
pub use format::{DEFAULT_SIZE, ImageFormat, PlotError, parse_size};
pub use trace_figures::{
    comparison_paths, trace_figure_paths, write_comparison, write_trace_figures,
};
pub use usm_studies::figures::Chart;

#[cfg(test)]
mod tests;
