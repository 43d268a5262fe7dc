//! A chart or a distribution drawn to bytes, and a chart written to its file.

use std::path::{Path, PathBuf};

use usm_studies::figures::Chart;

use super::draw;
use super::files;
use super::format::{DEFAULT_SIZE, ImageFormat, PlotError, check_size};

/// Draws `chart` and writes it to `path` (format from its extension, `.svg` or `.png`) at
/// [`DEFAULT_SIZE`], whole or not at all. Returns the path written.
pub fn write_chart(path: &Path, chart: &Chart) -> Result<PathBuf, PlotError> {
    let format = ImageFormat::from_path(path)?;
    let bytes = render_chart(chart, format, DEFAULT_SIZE)?;
    let mut written = files::write_all(vec![(path.to_owned(), bytes)])?;
    Ok(written.remove(0))
}

/// The bytes of `chart` drawn in `format` at `size` (pixels).
pub fn render_chart(
    chart: &Chart,
    format: ImageFormat,
    size: (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    check_size(size)?;
    draw::chart(chart, format, size)
}

/// Draws the distribution of a value in each of several groups as box-and-whisker plots side
/// by side (for the steady-state error e_ss of a sweep, one group per controller), in `format`
/// at `size` (pixels): the bytes of the figure. Each box spans the quartiles (p25 to p75, linear interpolation between order statistics), the line across it
/// is the median, the whiskers reach the smallest and the largest value, and each group's name
/// carries its count `n`. The value axis is logarithmic (base 10) when the positive values span
/// more than two decades and none is zero or negative. Non-finite values are left out (and
/// counted in the group's label); a group with no finite value is drawn empty.
/// `value_label` names the value with its unit, e.g. `"e_ss (mm)"`.
pub fn render_distribution(
    title: &str,
    value_label: &str,
    groups: &[(String, Vec<f64>)],
    format: ImageFormat,
    size: (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    check_size(size)?;
    draw::distribution(title, value_label, groups, format, size)
}
