//! Metrics as a table people can read.

use std::fmt::Write;

use crate::metrics::{FaultCounts, Metrics, MoveMetrics};

/// One row of the table: name, unit, and how to read it from the metrics.
struct Row {
    name: &'static str,
    unit: &'static str,
    value: fn(&Metrics) -> Option<f64>,
}

const ROWS: [Row; 10] = [
    Row {
        name: "e_ss",
        unit: "mm",
        value: |m| m.e_ss,
    },
    Row {
        name: "e_rms",
        unit: "mm",
        value: |m| Some(m.e_rms),
    },
    Row {
        name: "e_max",
        unit: "mm",
        value: |m| Some(m.e_max),
    },
    Row {
        name: "iae",
        unit: "mm s",
        value: |m| Some(m.iae),
    },
    Row {
        name: "u_rms",
        unit: "V",
        value: |m| Some(m.u_rms),
    },
    Row {
        name: "u_max",
        unit: "V",
        value: |m| Some(m.u_max),
    },
    Row {
        name: "u_tv",
        unit: "V/s",
        value: |m| Some(m.u_tv),
    },
    Row {
        name: "sat_frac",
        unit: "",
        value: |m| Some(m.sat_frac),
    },
    Row {
        name: "faults",
        unit: "samples",
        value: |m| Some(m.faults as f64),
    },
    Row {
        name: "km",
        unit: "mm/s^2",
        value: |m| m.km,
    },
];

/// The rows of a move's scores: name, unit, value.
type MoveRow = (&'static str, &'static str, fn(&MoveMetrics) -> Option<f64>);

/// The rows of [`MoveMetrics`], shown when the reference is a move.
const MOVE_ROWS: [MoveRow; 6] = [
    ("move_time", "s", |m| Some(m.move_time)),
    ("settling_time", "s", |m| m.settling_time),
    ("band", "mm", |m| Some(m.band)),
    ("overshoot", "mm", |m| Some(m.overshoot)),
    ("overshoot_pct", "%", |m| Some(m.overshoot_pct)),
    ("final_error", "mm", |m| Some(m.final_error)),
];

/// A value as the table prints it: `0`, an integer, four decimals between 1e-3 and 1e4, else
/// four significant digits in exponent form (`1.277e-6`); `-` for a value the run does not have.
pub fn number(x: Option<f64>) -> String {
    match x {
        Some(0.0) => "0".to_owned(),
        Some(x) if x.fract() == 0.0 && x.abs() < 1e7 => format!("{x:.0}"),
        Some(x) if (1e-3..1e4).contains(&x.abs()) => format!("{x:.4}"),
        Some(x) => format!("{x:.3e}"),
        None => "-".to_owned(),
    }
}

/// The metrics of one or more runs side by side: a column per run, headed by its label.
pub fn table(columns: &[(&str, &Metrics)]) -> String {
    let mut cells: Vec<Vec<String>> = Vec::new();
    let mut header = vec!["metric".to_owned()];
    header.extend(columns.iter().map(|(label, _)| (*label).to_owned()));
    header.push("unit".to_owned());
    cells.push(header);
    for row in &ROWS {
        let mut line = vec![row.name.to_owned()];
        line.extend(columns.iter().map(|(_, m)| number((row.value)(m))));
        line.push(row.unit.to_owned());
        cells.push(line);
    }
    // The move's scores, when the reference is a move.
    if columns.iter().any(|(_, m)| m.motion.is_some()) {
        for (name, unit, value) in MOVE_ROWS {
            let mut line = vec![name.to_owned()];
            line.extend(columns.iter().map(|(_, m)| match m.motion.as_ref() {
                // Outside the band at the end: not settled within the run.
                Some(motion) if name == "settling_time" && motion.settling_time.is_none() => {
                    "unsettled".to_owned()
                }
                motion => number(motion.and_then(value)),
            }));
            line.push(unit.to_owned());
            cells.push(line);
        }
    }
    // The injected faults' counts, only those some run has.
    for (i, (name, _)) in FaultCounts::default().named().iter().enumerate() {
        let counts: Vec<u64> = columns
            .iter()
            .map(|(_, m)| m.fault_samples.named()[i].1)
            .collect();
        if counts.iter().any(|&n| n > 0) {
            let mut line = vec![(*name).to_owned()];
            line.extend(counts.iter().map(|&n| number(Some(n as f64))));
            line.push("samples".to_owned());
            cells.push(line);
        }
    }
    let nodes = columns
        .iter()
        .filter_map(|(_, m)| m.w.as_ref().map(Vec::len))
        .max()
        .unwrap_or(0);
    for i in 0..nodes {
        let mut line = vec![format!("w{i}")];
        line.extend(
            columns
                .iter()
                .map(|(_, m)| number(m.w.as_ref().and_then(|w| w.get(i).copied()))),
        );
        line.push("mm/s^2".to_owned());
        cells.push(line);
    }
    let widths: Vec<usize> = (0..cells[0].len())
        .map(|c| cells.iter().map(|r| r[c].len()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for (i, row) in cells.iter().enumerate() {
        for (c, cell) in row.iter().enumerate() {
            let sep = if c == 0 { "" } else { "  " };
            if c == 0 || c + 1 == row.len() {
                let _ = write!(out, "{sep}{cell:<w$}", w = widths[c]);
            } else {
                let _ = write!(out, "{sep}{cell:>w$}", w = widths[c]);
            }
        }
        let trimmed = out.trim_end().len();
        out.truncate(trimmed);
        out.push('\n');
        if i == 0 {
            let total: usize = widths.iter().sum::<usize>() + 2 * (widths.len() - 1);
            out.push_str(&"-".repeat(total));
            out.push('\n');
        }
    }
    let saturated: Vec<String> = columns
        .iter()
        .filter(|(_, m)| is_saturated(m))
        .map(|(label, m)| format!("{label} {} %", number(Some(100.0 * m.sat_frac))))
        .collect();
    if !saturated.is_empty() {
        let _ = writeln!(
            out,
            "\nsaturated: u sat at a limit for more than {} % of the run ({}): the errors are \
             those of the drive's limit as much as the controller's",
            100.0 * SATURATED_ABOVE,
            saturated.join(", ")
        );
    }
    out
}

/// The fraction of a run's samples (`sat_frac`) above which its `u` is said to have sat at
/// a limit: 1 %.
pub const SATURATED_ABOVE: f64 = 0.01;

/// Whether `m`'s run sat at a limit for more than [`SATURATED_ABOVE`] of its samples.
pub fn is_saturated(m: &Metrics) -> bool {
    m.sat_frac > SATURATED_ABOVE
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MetricsAccumulator;

    #[test]
    fn table_has_a_column_per_run_and_a_row_per_metric() {
        let mut acc = MetricsAccumulator::new(0.5, 0.0);
        acc.push(0.0, 2e-6, 1.0, false, false);
        acc.push(0.5, -1e-6, 3.0, true, false);
        let a = acc.finish(Some(vec![1.5, -0.25]), Some(0.02));
        let b = acc.finish(None, None);
        let text = table(&[("ismc-nn", &a), ("pid", &b)]);
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines[0].starts_with("metric")
                && lines[0].contains("ismc-nn")
                && lines[0].contains("pid")
        );
        let e_ss = lines
            .iter()
            .find(|l| l.starts_with("e_ss"))
            .expect("e_ss row");
        assert!(e_ss.contains("2.000e-6") && e_ss.ends_with("mm"), "{e_ss}");
        let km = lines.iter().find(|l| l.starts_with("km")).expect("km row");
        assert!(km.contains("0.0200") && km.contains(" - "), "{km}");
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with("w1") && l.contains("-0.2500"))
        );
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with("sat_frac") && l.contains("0.5000"))
        );
    }
}
