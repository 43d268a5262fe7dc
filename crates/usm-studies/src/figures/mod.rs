//! Figures as data: a [`Chart`] is the lines of a figure with its title and axis labels in
//! their units, for anything that draws (`usm-cli` draws them as SVG or PNG). [`trace`] gives
//! the figures of a trace and of a comparison, the fit and sweep modules their own.

mod chart;
pub mod trace;

pub use chart::{Chart, Series};
pub use trace::{COMPARISON, Figure, available, comparison_charts, trace_chart};
