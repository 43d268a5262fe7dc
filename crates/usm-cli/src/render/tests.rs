//! The drawing of single charts and distributions, and the files they are written to.

use super::chart::{render_chart, render_distribution, write_chart};
use super::format::{DEFAULT_SIZE, ImageFormat};
use super::thin::{decimate, quartiles};

#[path = "../../../../tests/testsuite/support/svg.rs"]
mod svg;
use std::path::Path;
use svg::{SERIES_COLOURS, Svg, horizontal_lines};

use usm_studies::figures::{Chart, Series};

/// The names of the files in `dir`, sorted.
fn sorted_names(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn a_distribution_places_its_quartiles_and_takes_a_log_axis_over_decades() {
    let dir = tempfile::tempdir().expect("temp dir");
    // 1..=5: median 3 halfway between the whiskers' ends 1 and 5.
    let groups = vec![
        ("ismc-nn".to_owned(), vec![1.0, 2.0, 3.0, 4.0, 5.0]),
        ("pid".to_owned(), vec![2.0, 2.0, 4.0, f64::NAN]),
    ];
    let path = dir.path().join("d.svg");
    let bytes = render_distribution(
        "e_ss per controller",
        "e_ss (mm)",
        &groups,
        ImageFormat::Svg,
        DEFAULT_SIZE,
    )
    .expect("drawn");
    std::fs::write(&path, &bytes).expect("written");
    let svg = Svg::parse(&bytes);
    assert!(svg.has_text("e_ss (mm)") && svg.has_text("e_ss per controller"));
    assert!(svg.has_text("ismc-nn (n = 5)"), "{:?}", svg.texts);
    assert!(svg.has_text("pid (n = 3, 1 not finite)"), "{:?}", svg.texts);
    // The median line (drawn 3 px wide) is not among the 2 px lines: the whisker caps are,
    // at 1 and 5; the box's quartiles 2 and 4 are its rectangle.
    let caps = horizontal_lines(&svg, SERIES_COLOURS[0]);
    assert_eq!(caps.len(), 2, "{caps:?}");
    let (y5, y1) = (caps[0].0, caps[1].0);
    assert!(y1 > y5, "a larger value is higher up");
    let source = std::fs::read_to_string(&path).expect("read");
    let doc = roxmltree::Document::parse(&source).expect("xml");
    let median = doc
        .descendants()
        .find(|n| n.has_tag_name("polyline") && n.attribute("stroke-width") == Some("3"))
        .expect("a median line");
    let y3: f64 = median
        .attribute("points")
        .and_then(|p| p.split_whitespace().next())
        .and_then(|p| p.split_once(','))
        .and_then(|(_, y)| y.parse().ok())
        .expect("y");
    assert!(
        (y3 - (y1 + y5) / 2.0).abs() <= 1.0,
        "median {y3} between {y1} and {y5}"
    );

    // Values over five decades: a log axis with a tick per decade.
    let spread = vec![("sweep".to_owned(), vec![1e-6, 1e-5, 1e-3, 0.1])];
    let bytes = render_distribution(
        "spread",
        "e_ss (mm)",
        &spread,
        ImageFormat::Svg,
        DEFAULT_SIZE,
    )
    .expect("drawn");
    let svg = Svg::parse(&bytes);
    assert!(svg.has_text("e_ss (mm), log scale"), "{:?}", svg.texts);
    for tick in ["1e-6", "1e-4", "1e-1"] {
        assert!(svg.has_text(tick), "{tick}: {:?}", svg.texts);
    }
}

#[test]
fn write_chart_takes_its_format_from_the_extension_and_refuses_others() {
    let dir = tempfile::tempdir().expect("temp dir");
    let chart = Chart {
        title: "a line".to_owned(),
        x_label: "v (mm/s)".to_owned(),
        y_label: "F (mm/s^2)".to_owned(),
        series: vec![Series {
            label: "F".to_owned(),
            points: vec![(0.0, 0.0), (1.0, 2.0)],
        }],
    };
    let svg_path = dir.path().join("c.svg");
    assert_eq!(write_chart(&svg_path, &chart).expect("svg"), svg_path);
    let svg = Svg::parse(&std::fs::read(&svg_path).expect("read"));
    // The line rises to the right: x grows, y (downwards in SVG) shrinks.
    let line = &svg.lines[0].1;
    assert!(line[0].0 < line[1].0 && line[0].1 > line[1].1, "{line:?}");
    // A missing value breaks the line: two polylines, the points either side of the gap.
    let gap = Chart {
        series: vec![Series {
            label: "F".to_owned(),
            points: vec![
                (0.0, 0.0),
                (1.0, 1.0),
                (2.0, f64::NAN),
                (3.0, 1.0),
                (4.0, 0.0),
            ],
        }],
        ..chart.clone()
    };
    let svg = Svg::parse(&render_chart(&gap, ImageFormat::Svg, (400, 300)).expect("svg"));
    let counts: Vec<usize> = svg.lines.iter().map(|l| l.1.len()).collect();
    assert_eq!(counts, [2, 2]);
    let png_path = dir.path().join("c.png");
    write_chart(&png_path, &chart).expect("png");
    let png = std::fs::read(&png_path).expect("read");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    let err = write_chart(&dir.path().join("c.jpg"), &chart).expect_err("refused");
    assert!(
        err.to_string()
            .contains("expected a file name ending in .svg or .png"),
        "{err}"
    );
    let err = write_chart(&dir.path().join("no/c.svg"), &chart).expect_err("refused");
    assert!(err.to_string().contains("does not exist"), "{err}");
    let empty = Chart {
        series: vec![Series {
            label: "nothing".to_owned(),
            points: vec![(0.0, f64::NAN)],
        }],
        ..chart
    };
    let err = render_chart(&empty, ImageFormat::Svg, DEFAULT_SIZE).expect_err("empty");
    assert!(err.to_string().contains("nothing to draw"), "{err}");
    assert_eq!(sorted_names(dir.path()), ["c.png", "c.svg"]);
}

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
        let c = (((x - range.0) / (range.1 - range.0) * columns as f64) as usize).min(columns - 1);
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

/// A PNG chart draws its lines inside the plotting area, as the SVG does: the pixels of the
/// series' colour lie within the box of the mesh (the grid lines, drawn only inside the area),
/// for a series shaped like a controller's output (a start-up spike, then a fast oscillation
/// whose decimated columns reverse at every pixel), where wide paths' mitred joins reached over
/// the frame and the title.
#[test]
fn png_lines_stay_inside_the_plotting_area() {
    let mut points = vec![(0.0, 0.2), (1e-4, 2.16), (2e-4, 0.25)];
    points.extend((3..50_000).map(|k| {
        let t = f64::from(k) * 1e-4;
        (
            t,
            0.25 * (std::f64::consts::TAU * t).sin() + 0.01 * f64::from(k % 2),
        )
    }));
    let chart = Chart {
        title: "control".to_owned(),
        x_label: "t (s)".to_owned(),
        y_label: "u (V)".to_owned(),
        series: vec![Series {
            label: "u".to_owned(),
            points,
        }],
    };
    let bytes = render_chart(&chart, ImageFormat::Png, DEFAULT_SIZE).expect("png");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut rgb = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut rgb).expect("a frame");
    let (w, h) = (info.width as usize, info.height as usize);
    let pixel = |x: usize, y: usize| {
        let i = 3 * (y * w + x);
        (rgb[i], rgb[i + 1], rgb[i + 2])
    };
    let bbox = |want: &dyn Fn((u8, u8, u8)) -> bool| {
        let mut b = (usize::MAX, usize::MAX, 0, 0);
        for y in 0..h {
            for x in 0..w {
                if want(pixel(x, y)) {
                    b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
                }
            }
        }
        b
    };
    // the plotting area: the rows and columns that grid lines cross (a quarter of their pixels
    // the grid's greys)
    let grey = |p: (u8, u8, u8)| p == (238, 238, 238) || p == (215, 215, 215);
    let rows: Vec<usize> = (0..h)
        .filter(|&y| (0..w).filter(|&x| grey(pixel(x, y))).count() > w / 4)
        .collect();
    let columns: Vec<usize> = (0..w)
        .filter(|&x| (0..h).filter(|&y| grey(pixel(x, y))).count() > h / 4)
        .collect();
    let mesh = (
        columns[0],
        rows[0],
        columns[columns.len() - 1],
        rows[rows.len() - 1],
    );
    let line = bbox(&|p| p == (0, 114, 178));
    assert!(line.0 <= line.2, "the line is drawn");
    // within the stroke's half width (1 px) and a pixel of rounding
    let slack = 2;
    assert!(
        line.0 + slack >= mesh.0
            && line.1 + slack >= mesh.1
            && line.2 <= mesh.2 + slack
            && line.3 <= mesh.3 + slack,
        "the line's box {line:?} leaves the plotting area {mesh:?}"
    );
}
