//! Figures: line charts of time series and distributions of a metric, written as SVG (the
//! default) or PNG, and the figures of a trace (Figs. 5-7 of the paper: tracking, error,
//! control, friction against the network's estimate, weights W and gain km; and the composite
//! law's excitation lambda_min(Q) and prediction error |zeta|).
//!
//! Every figure has a title, labelled axes with their units, and a legend where it has several
//! series. Text is laid out with a font bundled into the program (DejaVu Sans, cut down; see
//! `assets/fonts/LICENSE-DejaVu.txt`), so that nothing depends on the fonts of the machine: an
//! SVG names the family `sans-serif` for its viewer, a PNG is rasterised with the bundled font.
//!
//! Long series are thinned for drawing ([`decimate`]): per pixel column the first, the
//! smallest, the largest and the last point are kept, so the drawn envelope is that of every
//! sample, and the SVG of a 50 000-sample trace stays some tens of kB.
//!
//! The output is deterministic (the same input gives the same bytes) and written whole or not
//! at all: each file is written under a temporary name beside its final one and renamed into
//! place once complete; a set of figures is renamed together once all are drawn (see
//! [`files`]).

mod draw;
pub mod figures;
pub mod files;

use std::path::{Path, PathBuf};

pub use figures::{
    Figure, TracePlots, comparison_paths, trace_figure_paths, write_comparison, write_trace_figures,
};

/// The size of a figure unless another is asked for: width and height (pixels; for an SVG, its
/// user units).
pub const DEFAULT_SIZE: (u32, u32) = (900, 500);

/// The smallest and largest width or height of a figure (pixels; a PNG of the largest is drawn
/// in 48 MB of memory).
pub const SIZE_LIMITS: (u32, u32) = (200, 4000);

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

/// The image format of a figure file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ImageFormat {
    /// Scalable vector graphics (text stays text).
    #[default]
    Svg,
    /// A PNG bitmap, 8-bit RGB.
    Png,
}

impl ImageFormat {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Svg => "svg",
            Self::Png => "png",
        }
    }

    /// The format a file name asks for by its extension (`.svg` or `.png`, in any case).
    pub fn from_path(path: &Path) -> Result<Self, PlotError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("svg") => Ok(Self::Svg),
            Some("png") => Ok(Self::Png),
            _ => Err(PlotError::Format {
                path: path.to_owned(),
            }),
        }
    }
}

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file name does not end in .svg or .png.
    #[error(
        "cannot tell the image format of {}: expected a file name ending in .svg or .png",
        path.display()
    )]
    Format {
        /// The file asked for.
        path: PathBuf,
    },
    /// A width or height outside [`SIZE_LIMITS`].
    #[error(
        "a figure of {width} x {height} pixels: expected a width and a height from {} to {} \
         pixels, such as 900x500",
        SIZE_LIMITS.0,
        SIZE_LIMITS.1
    )]
    Size {
        /// The width asked for (pixels).
        width: u32,
        /// The height asked for (pixels).
        height: u32,
    },
    /// Nothing finite to draw.
    #[error("the figure \"{title}\" has nothing to draw: {reason}")]
    Empty {
        /// The figure's title.
        title: String,
        /// What is missing.
        reason: String,
    },
    /// A figure asked for that the trace's controller does not have (W of a PID run).
    #[error("the figure `{figure}` cannot be drawn from this trace: {reason}")]
    Unavailable {
        /// The figure's name.
        figure: String,
        /// Why, e.g. "pid has no network weights W".
        reason: String,
    },
    /// A figure would overwrite one of the command's inputs.
    #[error("the figure {} would overwrite {what} {}: give another folder", path.display(), input.display())]
    Overwrite {
        /// The figure file.
        path: PathBuf,
        /// What the input is, e.g. "the trace".
        what: String,
        /// The input file.
        input: PathBuf,
    },
    /// The file cannot be created there (its folder is missing, it is a folder...).
    #[error("cannot write the figure {}: {reason}", path.display())]
    Target {
        /// The figure file.
        path: PathBuf,
        /// Why, in words.
        reason: String,
    },
    /// Writing or renaming the file failed.
    #[error("cannot write the figure {}: {source}", path.display())]
    Io {
        /// The figure file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The drawing library failed.
    #[error("cannot draw the figure \"{title}\": {message}")]
    Draw {
        /// The figure's title.
        title: String,
        /// What the drawing library said.
        message: String,
    },
}

impl PlotError {
    /// Whether the error is in what was asked (a usage error, exit status 2) rather than in
    /// writing the file (exit status 1).
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Self::Format { .. }
                | Self::Size { .. }
                | Self::Empty { .. }
                | Self::Unavailable { .. }
                | Self::Overwrite { .. }
        )
    }
}

/// Checks a figure size against [`SIZE_LIMITS`].
pub fn check_size((width, height): (u32, u32)) -> Result<(), PlotError> {
    let ok = |n: u32| (SIZE_LIMITS.0..=SIZE_LIMITS.1).contains(&n);
    if ok(width) && ok(height) {
        Ok(())
    } else {
        Err(PlotError::Size { width, height })
    }
}

/// Draws `chart` and writes it to `path` (format from its extension, `.svg` or `.png`) at
/// [`DEFAULT_SIZE`], whole or not at all. Returns the path written.
pub fn write_chart(path: &Path, chart: &Chart) -> Result<PathBuf, PlotError> {
    write_chart_sized(path, chart, DEFAULT_SIZE)
}

/// [`write_chart`] at `size` (width, height in pixels, within [`SIZE_LIMITS`]).
pub fn write_chart_sized(
    path: &Path,
    chart: &Chart,
    size: (u32, u32),
) -> Result<PathBuf, PlotError> {
    let format = ImageFormat::from_path(path)?;
    let bytes = render_chart(chart, format, size)?;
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
/// by side (for the steady-state error e_ss of a sweep, one group per controller) and writes it
/// to `path` (`.svg` or `.png`) at [`DEFAULT_SIZE`], whole or not at all. Each box spans the
/// quartiles (p25 to p75, linear interpolation between order statistics), the line across it
/// is the median, the whiskers reach the smallest and the largest value, and each group's name
/// carries its count `n`. The value axis is logarithmic (base 10) when the positive values span
/// more than two decades and none is zero or negative. Non-finite values are left out (and
/// counted in the group's label); a group with no finite value is drawn empty.
/// `value_label` names the value with its unit, e.g. `"e_ss (mm)"`.
pub fn write_distribution(
    path: &Path,
    title: &str,
    value_label: &str,
    groups: &[(String, Vec<f64>)],
) -> Result<PathBuf, PlotError> {
    let format = ImageFormat::from_path(path)?;
    let bytes = render_distribution(title, value_label, groups, format, DEFAULT_SIZE)?;
    let mut written = files::write_all(vec![(path.to_owned(), bytes)])?;
    Ok(written.remove(0))
}

/// The bytes of [`write_distribution`]'s figure, in `format` at `size` (pixels).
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

/// The quartiles of `sorted` (ascending, finite): p25, median, p75, with linear interpolation
/// between order statistics (position `p (n - 1)`); `None` for an empty slice.
pub fn quartiles(sorted: &[f64]) -> Option<(f64, f64, f64)> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let at = |p: f64| {
        let pos = p * (n - 1) as f64;
        let lo = pos.floor() as usize;
        let hi = pos.ceil() as usize;
        let frac = pos - lo as f64;
        sorted[lo] + (sorted[hi] - sorted[lo]) * frac
    };
    Some((at(0.25), at(0.5), at(0.75)))
}

/// Thins a series for drawing `columns` pixel columns wide over `x_range` (its `x` in
/// non-decreasing order): in each column, the first, the smallest, the largest and the last of
/// its points are kept, in their order, so the line drawn through them has the envelope of the
/// whole series. A point with a non-finite `y` (a break in the line) is kept as it is. A series
/// of at most `4 columns` points, or whose `x` decreases somewhere, is returned as it is.
pub fn decimate(points: &[(f64, f64)], x_range: (f64, f64), columns: usize) -> Vec<(f64, f64)> {
    let (x0, x1) = x_range;
    let sorted = points.windows(2).all(|w| w[0].0 <= w[1].0);
    if columns == 0 || points.len() <= 4 * columns || !sorted || x1 <= x0 {
        return points.to_vec();
    }
    let column = |x: f64| {
        let c = ((x - x0) / (x1 - x0) * columns as f64).floor();
        c.clamp(0.0, (columns - 1) as f64) as usize
    };
    let mut out = Vec::with_capacity(4 * columns + 16);
    // The points of the current column: indices of the first, smallest, largest, last.
    let mut bin: Option<(usize, [usize; 4])> = None;
    let flush = |bin: Option<(usize, [usize; 4])>, out: &mut Vec<(f64, f64)>| {
        if let Some((_, mut idx)) = bin {
            idx.sort_unstable();
            let mut last = None;
            for i in idx {
                if last != Some(i) {
                    out.push(points[i]);
                    last = Some(i);
                }
            }
        }
    };
    for (i, &(x, y)) in points.iter().enumerate() {
        if !y.is_finite() {
            flush(bin.take(), &mut out);
            out.push((x, y));
            continue;
        }
        let c = column(x);
        match &mut bin {
            Some((bc, idx)) if *bc == c => {
                if y < points[idx[1]].1 {
                    idx[1] = i;
                }
                if y > points[idx[2]].1 {
                    idx[2] = i;
                }
                idx[3] = i;
            }
            _ => {
                flush(bin.take(), &mut out);
                bin = Some((c, [i; 4]));
            }
        }
    }
    flush(bin, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every column's smallest and largest value survives, and the thinned series is far
    /// shorter; the columns' extremes are found here by a separate pass.
    #[test]
    fn decimation_keeps_each_columns_extremes() {
        let n = 50_000;
        // A chirp plus a deterministic pseudo-random term: extremes anywhere in a column.
        let mut state = 12345u64;
        let points: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let noise = ((state >> 33) as f64 / (1u64 << 31) as f64) - 0.5;
                let t = k as f64 * 1e-4;
                (t, (40.0 * t * t).sin() + 0.1 * noise)
            })
            .collect();
        let range = (0.0, points[n - 1].0);
        let columns = 700;
        let thin = decimate(&points, range, columns);
        assert!(thin.len() <= 4 * columns, "{} points", thin.len());
        let mut lo = vec![f64::INFINITY; columns];
        let mut hi = vec![f64::NEG_INFINITY; columns];
        for &(x, y) in &points {
            let c =
                (((x - range.0) / (range.1 - range.0) * columns as f64) as usize).min(columns - 1);
            lo[c] = lo[c].min(y);
            hi[c] = hi[c].max(y);
        }
        for c in 0..columns {
            assert!(thin.iter().any(|p| p.1 == lo[c]), "column {c}'s minimum");
            assert!(thin.iter().any(|p| p.1 == hi[c]), "column {c}'s maximum");
        }
        // Kept in order: x never decreases.
        assert!(thin.windows(2).all(|w| w[0].0 <= w[1].0));
        assert_eq!(thin[0], points[0]);
        assert_eq!(thin[thin.len() - 1], points[n - 1]);
    }

    #[test]
    fn a_short_or_unsorted_series_is_kept_whole() {
        let short: Vec<(f64, f64)> = (0..10).map(|k| (k as f64, 1.0)).collect();
        assert_eq!(decimate(&short, (0.0, 9.0), 3), short);
        let mut unsorted: Vec<(f64, f64)> = (0..100).map(|k| (k as f64, 0.0)).collect();
        unsorted.swap(3, 4);
        assert_eq!(decimate(&unsorted, (0.0, 99.0), 2), unsorted);
    }

    #[test]
    fn a_missing_value_stays_a_break() {
        let mut points: Vec<(f64, f64)> = (0..1000).map(|k| (k as f64, k as f64)).collect();
        points[500].1 = f64::NAN;
        let thin = decimate(&points, (0.0, 999.0), 10);
        assert_eq!(thin.iter().filter(|p| p.1.is_nan()).count(), 1);
    }

    /// Quartiles of 1..=5 by hand: positions 1, 2, 3 of 0..4; of [1, 2, 3, 4]: 1.75, 2.5, 3.25.
    #[test]
    fn quartiles_by_hand() {
        assert_eq!(quartiles(&[1.0, 2.0, 3.0, 4.0, 5.0]), Some((2.0, 3.0, 4.0)));
        assert_eq!(quartiles(&[1.0, 2.0, 3.0, 4.0]), Some((1.75, 2.5, 3.25)));
        assert_eq!(quartiles(&[7.0]), Some((7.0, 7.0, 7.0)));
        assert_eq!(quartiles(&[]), None);
    }

    #[test]
    fn the_format_comes_from_the_extension() {
        assert_eq!(
            ImageFormat::from_path(Path::new("a/b.SVG")).ok(),
            Some(ImageFormat::Svg)
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("b.png")).ok(),
            Some(ImageFormat::Png)
        );
        for bad in ["b.jpg", "b", "svg"] {
            let err = ImageFormat::from_path(Path::new(bad)).expect_err("refused");
            assert!(err.to_string().contains(".svg or .png"), "{err}");
            assert!(err.is_usage());
        }
    }
}
