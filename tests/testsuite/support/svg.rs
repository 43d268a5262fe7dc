//! What the figure tests read from an SVG (with roxmltree): its texts and its data lines. Used
//! by the end-to-end tests (`crate::support::svg`) and by the binary's own tests of its
//! drawing (`crates/usm-cli/src/render/tests.rs`, which includes this file by its path).

#![allow(dead_code)]

/// The colours data lines are drawn in (the first ones of the plot module's palette); axes
/// and ticks are black, grid lines grey.
pub const SERIES_COLOURS: [&str; 3] = ["#0072B2", "#D55E00", "#009E73"];

/// What a test reads from an SVG: its texts and, per data colour, its polylines.
pub struct Svg {
    pub width: f64,
    pub height: f64,
    pub texts: Vec<String>,
    /// `(stroke colour, points)` of each polyline drawn 2 px wide (data lines and their
    /// legend marks).
    pub lines: Vec<(String, Vec<(f64, f64)>)>,
}

impl Svg {
    /// Parses `bytes` as XML (a malformed SVG fails the test here).
    pub fn parse(bytes: &[u8]) -> Self {
        let source = std::str::from_utf8(bytes).expect("UTF-8");
        let doc = roxmltree::Document::parse(source).expect("well-formed XML");
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        let number = |n: &roxmltree::Node, a: &str| -> f64 {
            n.attribute(a).expect(a).parse().expect("a number")
        };
        let texts = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| n.text().unwrap_or("").trim().to_owned())
            .collect();
        let lines = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke-width") == Some("2"))
            .map(|n| {
                let points = n
                    .attribute("points")
                    .expect("points")
                    .split_whitespace()
                    .map(|p| {
                        let (x, y) = p.split_once(',').expect("x,y");
                        (x.parse().expect("x"), y.parse().expect("y"))
                    })
                    .collect();
                (n.attribute("stroke").expect("stroke").to_owned(), points)
            })
            .collect();
        Self {
            width: number(&root, "width"),
            height: number(&root, "height"),
            texts,
            lines,
        }
    }

    /// Whether one of its texts is `text`.
    pub fn has_text(&self, text: &str) -> bool {
        self.texts.iter().any(|t| t == text)
    }

    /// The number of series: the distinct colours of the data lines.
    pub fn series(&self) -> usize {
        let mut colours: Vec<&str> = self.lines.iter().map(|l| l.0.as_str()).collect();
        colours.sort_unstable();
        colours.dedup();
        colours.len()
    }
}

/// Pixel y of a horizontal 2 px line of `colour` spanning `x0..x1` (the box plot's median and
/// whisker caps), in the order drawn.
pub fn horizontal_lines(svg: &Svg, colour: &str) -> Vec<(f64, f64, f64)> {
    svg.lines
        .iter()
        .filter(|(c, p)| c == colour && p.len() == 2 && p[0].1 == p[1].1)
        .map(|(_, p)| (p[0].1, p[0].0, p[1].0))
        .collect()
}
