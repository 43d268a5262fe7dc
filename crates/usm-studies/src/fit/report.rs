//! A fit's outcome as text, JSON and a chart (Fig. 4).

use super::format::{num, sig};
use super::lsq::Network;
use super::outcome::FitOutcome;

/// The figure of a fit (Fig. 4): the friction model against the least-squares network, the
/// paper's network and, for a traced run, the network it learned (mm/s^2). Against the time
/// t (s) of the signal v = sin(2 pi t) (as Fig. 4), or against the velocity v (mm/s), in
/// increasing order, for a velocity range or the velocities of a run.
pub fn chart(o: &FitOutcome) -> crate::figures::Chart {
    use crate::figures::{Chart, Series};
    let r = &o.report;
    let by_time = r.times.as_ref().filter(|_| o.learned.is_none());
    // The points' order along the x axis: as computed for a signal, by velocity otherwise.
    let mut order: Vec<usize> = (0..r.velocities.len()).collect();
    if by_time.is_none() {
        order.sort_by(|&a, &b| r.velocities[a].total_cmp(&r.velocities[b]));
    }
    let x = |k: usize| by_time.map_or(r.velocities[k], |t| t[k]);
    let series = |label: String, y: &[f64]| Series {
        label,
        points: order.iter().map(|&k| (x(k), y[k])).collect(),
    };
    let mut lines = vec![
        series("F (friction model)".to_owned(), &r.friction),
        series(
            format!(
                "least squares, {} nodes, v_s = {} mm/s",
                o.fit.weights.len(),
                sig(o.fit.vs)
            ),
            &r.network,
        ),
    ];
    if let Some(paper) = &r.paper_network {
        lines.push(series("paper's W = [2, -2.68, 2.05]".to_owned(), paper));
    }
    if let (Some(learned), Some((controller, _))) = (&r.learned_network, &o.learned) {
        // the time at which the run had learned this W: --at's sample, else the trace's last
        let at =
            o.at.map(|(_, t)| t)
                .or_else(|| r.times.as_ref().and_then(|t| t.last().copied()))
                .map_or_else(
                    || "final W".to_owned(),
                    |t| format!("W at t = {} s", sig(t)),
                );
        lines.push(series(format!("learned by {controller} ({at})"), learned));
    }
    Chart {
        title: format!("{}: friction and the network", o.friction_source),
        x_label: if by_time.is_some() {
            "t (s)"
        } else {
            "v (mm/s)"
        }
        .to_owned(),
        y_label: "friction (mm/s^2)".to_owned(),
        series: lines,
    }
}

/// The fit's report as text: the networks side by side.
pub fn text(o: &FitOutcome) -> String {
    let mut s = format!(
        "fit: {}\nover {} ({} rows)\n",
        o.friction_source, o.domain, o.rows
    );
    if let Some(search) = &o.vs_search {
        s.push_str(&format!(
            "v_s searched in [{}, {}] mm/s: best {} mm/s{}\n",
            sig(search.from),
            sig(search.to),
            sig(search.vs),
            if search.at_edge {
                " (at an end of the range: a better one may lie beyond)"
            } else {
                ""
            }
        ));
    }
    let nodes = o.fit.weights.len();
    if o.rank < nodes {
        s.push_str(&format!(
            "rank {} of {nodes} at v_s = {} mm/s: the nodes' columns are numerically dependent\n  \
             over these speeds (every node is 1 where |v| >> v_s, every node but the first 0\n  \
             where |v| << v_s): nodes beyond {} add nothing, the weights are the least-norm\n  \
             ones; a v_s within the speeds fitted (--vs auto) uses every node\n",
            o.rank,
            sig(o.fit.vs),
            o.rank
        ));
    }
    s.push('\n');
    let paper_label = if o.paper_negated {
        "paper's -W".to_owned()
    } else {
        "paper's W".to_owned()
    };
    let mut columns: Vec<(String, &Network)> = vec![("least squares".to_owned(), &o.fit)];
    columns.push((paper_label, &o.paper));
    if let Some((controller, n)) = &o.learned {
        columns.push((format!("learned ({controller})"), n));
    }
    let rows = columns
        .iter()
        .map(|(_, n)| n.weights.len())
        .max()
        .unwrap_or(0);
    let mut cells: Vec<Vec<String>> = Vec::new();
    let mut header = vec![String::new()];
    header.extend(columns.iter().map(|(l, _)| l.clone()));
    header.push("unit".to_owned());
    cells.push(header);
    for i in 0..rows {
        let mut line = vec![format!("W{}", i + 1)];
        line.extend(
            columns
                .iter()
                .map(|(_, n)| n.weights.get(i).map_or(String::new(), |w| num(*w))),
        );
        line.push("mm/s^2".to_owned());
        cells.push(line);
    }
    for (name, unit, value) in [
        ("v_s", "mm/s", (|n: &Network| n.vs) as fn(&Network) -> f64),
        ("max error", "mm/s^2", |n: &Network| n.errors.max_error),
        ("rms error", "mm/s^2", |n: &Network| n.errors.rms_error),
    ] {
        let mut line = vec![name.to_owned()];
        line.extend(columns.iter().map(|(_, n)| num(value(n))));
        line.push(unit.to_owned());
        cells.push(line);
    }
    let widths: Vec<usize> = (0..cells[0].len())
        .map(|c| cells.iter().map(|l| l[c].len()).max().unwrap_or(0))
        .collect();
    for line in &cells {
        let mut out = String::new();
        for (c, cell) in line.iter().enumerate() {
            if c == 0 {
                out.push_str(&format!("{cell:<w$}", w = widths[c]));
            } else if c == line.len() - 1 {
                out.push_str(&format!("  {cell}"));
            } else {
                out.push_str(&format!("  {cell:>w$}", w = widths[c]));
            }
        }
        s.push_str(out.trim_end());
        s.push('\n');
    }
    // the least-squares network, ready for a scenario (shortest text that reads back exact)
    let w0: Vec<String> = o.fit.weights.iter().map(|w| format!("{w:?}")).collect();
    let w0 = format!("[{}]", w0.join(", "));
    s.push_str(&format!(
        "\nto paste under [controller.ismc-nn]:\n  v_s = {:?}\n  w0 = {w0}\nor: --set \
         controller.ismc-nn.v_s={:?} --set 'controller.ismc-nn.w0={w0}'\n",
        o.fit.vs, o.fit.vs
    ));
    if let Some((_, n)) = &o.learned {
        s.push_str(&format!(
            "\nover the run's velocities, the least-squares floor is {} mm/s^2 RMS and the\n\
             weights the run learned are {} mm/s^2 RMS from the friction\n",
            num(o.fit.errors.rms_error),
            num(n.errors.rms_error)
        ));
    }
    if let Some((asked, t)) = o.at {
        s.push_str(&format!(
            "(the weights W of the sample at t = {} s, --at {asked}, over the samples up to it)\n",
            sig(t),
        ));
    }
    if let Some(r) = &o.range {
        s.push_str(&format!(
            "\nover |v| uniform in [0, {}] mm/s (the largest speed visited), the floor is {} \
             mm/s^2 RMS\nand the learned curve {} mm/s^2 RMS: {} (the range measure)\n",
            sig(r.vmax),
            num(r.floor.errors.rms_error),
            num(r.learned.rms_error),
            if r.ratio.is_finite() {
                format!("{:.4} x the floor", r.ratio)
            } else {
                NO_RATIO.to_owned()
            }
        ));
    }
    if let Some(w) = &o.worst {
        s.push_str(&format!(
            "from t = {} s to {} s ({} samples), {}\n\
             (range measure), at t = {} s: {} mm/s^2 RMS against {} over [0, {}] mm/s\n",
            sig(w.after),
            sig(w.until),
            w.samples,
            if w.ratio.is_finite() {
                format!("the learned curve is at worst {:.4} x the floor", w.ratio)
            } else {
                format!("the learned curve has {NO_RATIO} at some sample")
            },
            sig(w.t),
            num(w.learned_rms_error),
            num(w.floor_rms_error),
            sig(w.vmax)
        ));
    }
    s
}

/// What the text says for a ratio to a floor of 0: a network of these nodes fits the friction
/// exactly (as with no friction at all), so there is no ratio, rather than `inf`.
const NO_RATIO: &str = "no ratio to a floor of 0 (these nodes fit the friction exactly)";

/// The fit's report as JSON: `weights`, `vs`, `max_error`, `rms_error` of the least-squares
/// network, then `nodes`, `friction`, `domain`, `rows`, `vs_search`, `paper` and `learned`;
/// with `--from`, `at` (`--at`'s time and the sample's, s), `range` (the range measure:
/// `vmax`, the `floor` network, the `learned` errors, their `ratio`) and `after` (`--after`'s
/// worst sample, [`WorstRatio`](crate::fit::measure::WorstRatio)).
pub fn json(o: &FitOutcome) -> serde_json::Value {
    serde_json::json!({
        "weights": o.fit.weights,
        "vs": o.fit.vs,
        "max_error": o.fit.errors.max_error,
        "rms_error": o.fit.errors.rms_error,
        "nodes": o.fit.weights.len(),
        "friction": o.friction,
        "friction_source": o.friction_source,
        "domain": o.domain,
        "rows": o.rows,
        "rank": o.rank,
        "vs_search": o.vs_search,
        "paper": {
            "weights": o.paper.weights,
            "vs": o.paper.vs,
            "max_error": o.paper.errors.max_error,
            "rms_error": o.paper.errors.rms_error,
            "negated": o.paper_negated,
        },
        "learned": o.learned.as_ref().map(|(controller, n)| serde_json::json!({
            "controller": controller,
            "weights": n.weights,
            "vs": n.vs,
            "max_error": n.errors.max_error,
            "rms_error": n.errors.rms_error,
        })),
        "at": o.at.map(|(asked, t)| serde_json::json!({ "asked": asked, "t": t })),
        "range": o.range.as_ref().map(|r| serde_json::json!({
            "vmax": r.vmax,
            "floor": {
                "weights": r.floor.weights,
                "vs": r.floor.vs,
                "max_error": r.floor.errors.max_error,
                "rms_error": r.floor.errors.rms_error,
            },
            "learned": {
                "max_error": r.learned.max_error,
                "rms_error": r.learned.rms_error,
            },
            "ratio": r.ratio,
        })),
        "after": o.worst,
    })
}
