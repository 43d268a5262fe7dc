//! A line chart: its lines, its title and its axes' labels with their units.

/// One line of a [`Chart`]: its legend text and its points `(x, y)` in the chart's units. A
/// point whose `y` is not finite breaks the line there (a value missing at that sample).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// The legend text, e.g. `"x_d (reference)"`.
    pub label: String,
    /// The points, in drawing order (for a time series: in increasing `x`).
    pub points: Vec<(f64, f64)>,
}

/// A line chart: one or more [`Series`] over a common x axis.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Chart {
    /// The title above the plot.
    pub title: String,
    /// The x axis' label with its unit, e.g. `"t (s)"`.
    pub x_label: String,
    /// The y axis' label with its unit, e.g. `"e (mm)"`.
    pub y_label: String,
    /// The lines; a legend names them when there are several.
    pub series: Vec<Series>,
}
