//! Drawing with plotters into memory: an SVG document or an RGB buffer encoded as PNG.

use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use usm_studies::figures::Chart;

use super::format::{ImageFormat, PlotError};
use super::thin::{decimate, quartiles};

/// The bundled font (DejaVu Sans, cut down; licence beside it), for laying out text in both
/// formats and rasterising it in a PNG.
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-subset.ttf");

/// The family name figures ask for; the bundled font is registered under it.
const FAMILY: &str = "sans-serif";

/// Line colours, in the order series take them (colour-blind-safe: Okabe and Ito).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // A font that does not parse leaves the family unregistered: drawing then fails with
        // an error that says the font is unavailable, it does not panic.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// A run of points without a missing value, drawn as one line.
type Segment = Vec<(f64, f64)>;

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Draws with `paint_svg` or `paint_png` (the same drawing, for either backend) in `format` at
/// `size` (pixels) and returns the file's bytes.
fn render(
    title: &str,
    format: ImageFormat,
    size: (u32, u32),
    paint_svg: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult<SVGBackend<'static>>,
    paint_png: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult<BitMapBackend<'static>>,
) -> Result<Vec<u8>, PlotError> {
    register_font();
    let draw_error = |message: String| PlotError::Draw {
        title: title.to_owned(),
        message,
    };
    match format {
        ImageFormat::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
                paint_svg(&root).map_err(|e| draw_error(e.to_string()))?;
                root.present().map_err(|e| draw_error(e.to_string()))?;
            }
            Ok(text.into_bytes())
        }
        ImageFormat::Png => {
            let (w, h) = size;
            let mut rgb = vec![0u8; 3 * w as usize * h as usize];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                paint_png(&root).map_err(|e| draw_error(e.to_string()))?;
                root.present().map_err(|e| draw_error(e.to_string()))?;
            }
            let mut bytes = Vec::new();
            let mut encoder = png::Encoder::new(&mut bytes, w, h);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder
                .write_header()
                .map_err(|e| draw_error(format!("PNG encoding: {e}")))?;
            writer
                .write_image_data(&rgb)
                .map_err(|e| draw_error(format!("PNG encoding: {e}")))?;
            writer
                .finish()
                .map_err(|e| draw_error(format!("PNG encoding: {e}")))?;
            Ok(bytes)
        }
    }
}

/// The range of `values` (finite ones), widened by 5 % each side; a single value `v` gets
/// `v +/- max(|v|/10, 1e-12)`, none gets `None`.
fn padded_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()) {
        let d = (lo.abs() / 10.0).max(1e-12);
        return Some((lo - d, hi + d));
    }
    let pad = 0.05 * (hi - lo);
    Some((lo - pad, hi + pad))
}

/// Tick labels for an axis from `lo` to `hi`: fixed-point with as many decimals as a tenth of
/// the span needs, or scientific notation where the values are below 1e-3 or from 1e5 (where
/// fixed-point would print 0.0 for every tick of a micrometre error, or too many digits).
fn tick_format(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let step = (hi - lo) / 10.0;
    let mag = lo.abs().max(hi.abs());
    let sci = !(1e-3..1e5).contains(&mag);
    let step_exp = step.log10().floor();
    move |v: &f64| {
        if v.abs() < step * 1e-6 {
            return "0".to_owned();
        }
        if sci {
            let digits = (mag.log10().floor() - step_exp).clamp(0.0, 10.0) as usize;
            format!("{v:.digits$e}")
        } else {
            let digits = (-step_exp).clamp(0.0, 10.0) as usize;
            format!("{v:.digits$}")
        }
    }
}

/// The line chart's bytes.
pub(super) fn chart(
    chart: &Chart,
    format: ImageFormat,
    size: (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    let empty = |reason: &str| PlotError::Empty {
        title: chart.title.clone(),
        reason: reason.to_owned(),
    };
    let finite = || {
        chart
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let x_range =
        padded_range(finite().map(|p| p.0)).ok_or_else(|| empty("no series has a finite point"))?;
    let mut y_range =
        padded_range(finite().map(|p| p.1)).ok_or_else(|| empty("no series has a finite point"))?;
    let legend = chart.series.len() > 1;
    let x_format = tick_format(x_range.0, x_range.1);
    if legend {
        // Headroom above the data for the legend (some 20 px a line), so that it hides none.
        let legend_px = 20.0 * chart.series.len() as f64 + 20.0;
        let plot_px = (f64::from(size.1) - 120.0).max(1.0);
        let frac = (legend_px / plot_px).min(0.5);
        y_range.1 += (y_range.1 - y_range.0) * frac / (1.0 - frac);
    }
    let y_format = tick_format(y_range.0, y_range.1);
    // The data's own x range (not padded) sets the columns of the decimation.
    let data_x = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    let columns = size.0 as usize;
    let lines: Vec<(String, Vec<Segment>)> = chart
        .series
        .iter()
        .map(|s| {
            let thin = decimate(&s.points, data_x, columns);
            // Split where a value is missing.
            let segments = thin
                .split(|p| !(p.0.is_finite() && p.1.is_finite()))
                .filter(|seg| !seg.is_empty())
                .map(<[(f64, f64)]>::to_vec)
                .collect();
            (s.label.clone(), segments)
        })
        .collect();
    // `joined`: each segment drawn as one path (SVG, whose renderer joins its lines), or as
    // its separate two-point lines (PNG): plotters' bitmap backend fills a wide path as one
    // polygon with mitred joins, whose miters at the reversals of a decimated series reach far
    // past the data, over the frame and the title.
    macro_rules! paint {
        ($joined:expr) => {
            |root| {
                root.fill(&WHITE)?;
                let mut cc = ChartBuilder::on(root)
                    .caption(&chart.title, (FAMILY, 22))
                    .margin(14)
                    .x_label_area_size(50)
                    .y_label_area_size(80)
                    .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
                cc.configure_mesh()
                    .x_desc(chart.x_label.as_str())
                    .y_desc(chart.y_label.as_str())
                    .x_label_formatter(&x_format)
                    .y_label_formatter(&y_format)
                    .label_style((FAMILY, 14))
                    .axis_desc_style((FAMILY, 16))
                    .light_line_style(RGBColor(238, 238, 238))
                    .bold_line_style(RGBColor(215, 215, 215))
                    .draw()?;
                for (i, (label, segments)) in lines.iter().enumerate() {
                    let style = PALETTE[i % PALETTE.len()].stroke_width(2);
                    for (j, segment) in segments.iter().enumerate() {
                        let drawn = if $joined {
                            cc.draw_series(LineSeries::new(segment.iter().copied(), style))?
                        } else {
                            cc.draw_series(
                                segment
                                    .windows(2)
                                    .map(|w| PathElement::new(vec![w[0], w[1]], style)),
                            )?
                        };
                        if legend && j == 0 {
                            drawn.label(label.as_str()).legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 24, y)], style)
                            });
                        }
                    }
                }
                if legend {
                    cc.configure_series_labels()
                        .position(SeriesLabelPosition::UpperRight)
                        .background_style(WHITE.mix(0.85))
                        .border_style(RGBColor(160, 160, 160))
                        .label_font((FAMILY, 14))
                        .draw()?;
                }
                Ok(())
            }
        };
    }
    render(&chart.title, format, size, paint!(true), paint!(false))
}

/// One group of a distribution, summarised.
struct Summary {
    label: String,
    /// min, p25, median, p75, max of the finite values (in the axis' units: log10 on a log
    /// axis); `None` when there are none.
    stats: Option<[f64; 5]>,
}

/// The distribution figure's bytes.
pub(super) fn distribution(
    title: &str,
    value_label: &str,
    groups: &[(String, Vec<f64>)],
    format: ImageFormat,
    size: (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    let empty = |reason: &str| PlotError::Empty {
        title: title.to_owned(),
        reason: reason.to_owned(),
    };
    let all = || {
        groups
            .iter()
            .flat_map(|g| g.1.iter())
            .filter(|v| v.is_finite())
    };
    if all().next().is_none() {
        return Err(empty("no group has a finite value"));
    }
    let (lo, hi) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
        (lo.min(v), hi.max(v))
    });
    let log = lo > 0.0 && hi / lo > 100.0;
    let map = |v: f64| if log { v.log10() } else { v };
    let summaries: Vec<Summary> = groups
        .iter()
        .map(|(name, values)| {
            let mut finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
            finite.sort_by(f64::total_cmp);
            let dropped = values.len() - finite.len();
            let label = if dropped > 0 {
                format!("{name} (n = {}, {dropped} not finite)", finite.len())
            } else {
                format!("{name} (n = {})", finite.len())
            };
            let stats = quartiles(&finite).map(|(q1, q2, q3)| {
                [
                    map(finite[0]),
                    map(q1),
                    map(q2),
                    map(q3),
                    map(finite[finite.len() - 1]),
                ]
            });
            Summary { label, stats }
        })
        .collect();
    // On a log axis, one tick per decade.
    let (y0, y1, y_labels) = if log {
        let (a, b) = (lo.log10().floor(), hi.log10().ceil());
        (a, b, (b - a) as usize + 1)
    } else {
        let (a, b) = padded_range(all().copied()).ok_or_else(|| empty("no finite value"))?;
        (a, b, 8)
    };
    let n = groups.len();
    let name_at = |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-9 && i >= 0.0 && (i as usize) < n {
            summaries[i as usize].label.clone()
        } else {
            String::new()
        }
    };
    let linear = tick_format(y0, y1);
    let y_format = |v: &f64| {
        if log && (v - v.round()).abs() < 1e-9 {
            format!("1e{}", v.round() as i32)
        } else if log {
            format!("{:.1e}", 10f64.powf(*v))
        } else {
            linear(v)
        }
    };
    let y_desc = if log {
        format!("{value_label}, log scale")
    } else {
        value_label.to_owned()
    };
    macro_rules! paint {
        () => {
            |root| {
                root.fill(&WHITE)?;
                let x = -0.5..n as f64 - 0.5;
                let mut builder = ChartBuilder::on(root);
                builder
                    .caption(title, (FAMILY, 22))
                    .margin(14)
                    .x_label_area_size(50)
                    .y_label_area_size(80);
                let mut cc = builder.build_cartesian_2d(x, y0..y1)?;
                cc.configure_mesh()
                    .disable_x_mesh()
                    .x_labels(n)
                    .y_labels(y_labels)
                    // Linear subdivisions of a decade would mislead.
                    .max_light_lines(if log { 0 } else { 4 })
                    .x_label_formatter(&name_at)
                    .y_label_formatter(&y_format)
                    .y_desc(y_desc.as_str())
                    .label_style((FAMILY, 14))
                    .axis_desc_style((FAMILY, 16))
                    .light_line_style(RGBColor(238, 238, 238))
                    .bold_line_style(RGBColor(215, 215, 215))
                    .draw()?;
                for (i, summary) in summaries.iter().enumerate() {
                    let Some([min, q1, q2, q3, max]) = summary.stats else {
                        continue;
                    };
                    let c = PALETTE[i % PALETTE.len()];
                    let xc = i as f64;
                    let (w, cap) = (0.3, 0.15);
                    cc.draw_series([Rectangle::new(
                        [(xc - w, q1), (xc + w, q3)],
                        c.mix(0.25).filled(),
                    )])?;
                    cc.draw_series([Rectangle::new(
                        [(xc - w, q1), (xc + w, q3)],
                        c.stroke_width(2),
                    )])?;
                    let line =
                        |pts: Vec<(f64, f64)>, width| PathElement::new(pts, c.stroke_width(width));
                    cc.draw_series([
                        line(vec![(xc - w, q2), (xc + w, q2)], 3),
                        line(vec![(xc, q3), (xc, max)], 2),
                        line(vec![(xc, q1), (xc, min)], 2),
                        line(vec![(xc - cap, max), (xc + cap, max)], 2),
                        line(vec![(xc - cap, min), (xc + cap, min)], 2),
                    ])?;
                }
                Ok(())
            }
        };
    }
    render(title, format, size, paint!(), paint!())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Labels by hand: a tenth of the span sets the decimals; below 1e-3, scientific.
    #[test]
    fn tick_labels_keep_the_digits_that_tell_ticks_apart() {
        let f = tick_format(0.0, 5.0);
        assert_eq!(
            (f(&2.5), f(&0.0), f(&-1.0)),
            ("2.5".into(), "0".into(), "-1.0".into())
        );
        let f = tick_format(-0.0034, 0.0045);
        assert_eq!(f(&-0.0025), "-0.0025");
        let f = tick_format(-7e-5, 1.1e-4);
        assert_eq!((f(&6e-5), f(&-2e-5)), ("6.0e-5".into(), "-2.0e-5".into()));
        let f = tick_format(0.0, 2e5);
        assert_eq!(f(&150_000.0), "1.5e5");
    }

    #[test]
    fn a_single_value_gets_a_range_around_it() {
        assert_eq!(padded_range([2.0, 2.0].into_iter()), Some((1.8, 2.2)));
        assert_eq!(padded_range([0.0].into_iter()), Some((-1e-12, 1e-12)));
        assert_eq!(padded_range([f64::NAN].into_iter()), None);
        assert_eq!(padded_range([0.0, 10.0].into_iter()), Some((-0.5, 10.5)));
    }
}
