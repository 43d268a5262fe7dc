//! The figures of a trace (Figs. 5-7 of the paper) and of a comparison of controllers, as
//! charts.
//!
//! `usm-cli` writes a trace's figures as `DIR/<stem>-<figure>.<ext>`, `<figure>` one of
//! [`Figure::name`]: `tracking`, `error`, `control`, `friction`, `weights`, `km`, and with the
//! composite law `excitation` and `prediction-error`; a comparison's as
//! `DIR/<stem>-<name>.<ext>`, `<name>` one of [`COMPARISON`].

use usm_sim::trace::read::{TraceFile, TraceStep};

use super::chart::{Chart, Series};

/// A figure of a trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Figure {
    /// Position x and reference x_d (mm) against t (s) (Fig. 5 of the paper).
    Tracking,
    /// Tracking error e = x - x_d of eq. (7) (mm) against t (s).
    Error,
    /// Control u (V) against t (s), and the command before the actuator where it differs.
    Control,
    /// True friction F and the network's estimate of it, W.Phi sign(v) as it enters the
    /// control law (22) (mm/s^2), against t (s) (Fig. 6); ISMC-NN only.
    Friction,
    /// Network weights W (mm/s^2), one line per weight, against t (s) (Fig. 7); ISMC-NN only.
    Weights,
    /// Robust gain km (mm/s^2) against t (s); ISMC-NN and ISMC.
    Km,
    /// The composite law's lambda_min(Q) (s), how well the data excite every direction of W,
    /// with its gate_threshold (the gate is fully open above it), against t (s); composite
    /// law only.
    Excitation,
    /// The composite law's prediction error |zeta| = |Q W - r| (mm/s) against t (s);
    /// composite law only.
    PredictionError,
}

impl Figure {
    /// Every figure, in the order they are written.
    pub const ALL: [Self; 8] = [
        Self::Tracking,
        Self::Error,
        Self::Control,
        Self::Friction,
        Self::Weights,
        Self::Km,
        Self::Excitation,
        Self::PredictionError,
    ];

    /// The figure's name, the last part of its file name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Tracking => "tracking",
            Self::Error => "error",
            Self::Control => "control",
            Self::Friction => "friction",
            Self::Weights => "weights",
            Self::Km => "km",
            Self::Excitation => "excitation",
            Self::PredictionError => "prediction-error",
        }
    }

    /// Whether the figure is the composite law's: drawn, of every figure, only when the trace
    /// has the law, and not listed as left out when it has not (most traces have not).
    pub fn composite_only(self) -> bool {
        matches!(self, Self::Excitation | Self::PredictionError)
    }
}

/// The axis label of time.
const TIME: &str = "t (s)";

/// sign(v) as the controller takes it: 1, -1, or 0 at rest.
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

fn series(label: &str, steps: &[TraceStep], y: impl Fn(&TraceStep) -> Option<f64>) -> Series {
    Series {
        label: label.to_owned(),
        points: steps
            .iter()
            .map(|s| (s.t, y(s).unwrap_or(f64::NAN)))
            .collect(),
    }
}

/// The scenario's name and the controller, for titles.
fn names(trace: &TraceFile) -> (String, String) {
    let name = trace
        .scenario
        .get("name")
        .and_then(|n| n.as_str())
        .filter(|n| !n.is_empty())
        .unwrap_or("trace")
        .to_owned();
    let controller = trace
        .controller()
        .unwrap_or("unknown controller")
        .to_owned();
    (name, controller)
}

/// The chart of `figure` for `trace`, or why the trace's controller has none.
pub fn trace_chart(trace: &TraceFile, figure: Figure) -> Result<Chart, String> {
    let (name, controller) = names(trace);
    let steps = &trace.steps;
    let chart = |what: &str, y_label: &str, series: Vec<Series>| Chart {
        title: format!("{name}, {controller}: {what}"),
        x_label: TIME.to_owned(),
        y_label: y_label.to_owned(),
        series,
    };
    Ok(match figure {
        Figure::Tracking => chart(
            "tracking",
            "position (mm)",
            vec![
                series("x_d (reference)", steps, |s| Some(s.x_ref)),
                series("x (position)", steps, |s| Some(s.x)),
            ],
        ),
        Figure::Error => chart(
            "tracking error",
            "e = x - x_d (mm)",
            vec![series("e", steps, |s| Some(s.e))],
        ),
        Figure::Control => {
            let mut lines = vec![series("u (applied)", steps, |s| Some(s.u))];
            if steps.iter().any(|s| s.u_cmd.to_bits() != s.u.to_bits()) {
                lines.push(series("u_cmd (commanded)", steps, |s| Some(s.u_cmd)));
            }
            chart("control", "u (V)", lines)
        }
        Figure::Friction => {
            if steps.iter().all(|s| s.f_nn.is_none()) {
                return Err(format!("{controller} has no network estimate F_NN"));
            }
            // The network's estimate of F is its output times the sign of the velocity it was
            // evaluated on, as it enters the control law (22): the reference velocity, or the
            // feedback velocity (the estimate where the controller estimates one).
            let on_reference = trace
                .scenario
                .pointer("/controller/ismc-nn/friction_velocity")
                .and_then(serde_json::Value::as_str)
                == Some("reference");
            let velocity = |s: &TraceStep| {
                if on_reference {
                    s.v_ref
                } else {
                    s.v_est.unwrap_or(s.v)
                }
            };
            chart(
                "friction and its estimate",
                "friction (mm/s^2)",
                vec![
                    series("F (true friction)", steps, |s| Some(s.friction)),
                    series("W.Phi sign(v) (network)", steps, |s| {
                        s.f_nn.map(|f| f * sign(velocity(s)))
                    }),
                ],
            )
        }
        Figure::Weights => {
            let n = steps
                .iter()
                .filter_map(|s| s.w.as_ref().map(Vec::len))
                .max()
                .unwrap_or(0);
            if n == 0 {
                return Err(format!("{controller} has no network weights W"));
            }
            let lines = (0..n)
                .map(|i| {
                    series(&format!("W_{}", i + 1), steps, |s| {
                        s.w.as_ref().and_then(|w| w.get(i).copied())
                    })
                })
                .collect();
            chart("network weights", "W (mm/s^2)", lines)
        }
        Figure::Km => {
            if steps.iter().all(|s| s.km.is_none()) {
                return Err(format!("{controller} has no robust gain km"));
            }
            chart(
                "robust gain",
                "km (mm/s^2)",
                vec![series("km", steps, |s| s.km)],
            )
        }
        Figure::Excitation => {
            if steps.iter().all(|s| s.lambda_min.is_none()) {
                return Err(without_the_law(&controller, "lambda_min(Q)"));
            }
            let mut lines = vec![series("lambda_min(Q)", steps, |s| s.lambda_min)];
            if let Some(threshold) = trace
                .scenario
                .pointer("/controller/ismc-nn/composite/gate_threshold")
                .and_then(serde_json::Value::as_f64)
            {
                lines.push(series(
                    "gate_threshold (the gate fully open above)",
                    steps,
                    |_| Some(threshold),
                ));
            }
            chart(
                "excitation of the composite law",
                "lambda_min(Q) (s)",
                lines,
            )
        }
        Figure::PredictionError => {
            if steps.iter().all(|s| s.zeta.is_none()) {
                return Err(without_the_law(&controller, "prediction error zeta"));
            }
            chart(
                "prediction error of the composite law",
                "|zeta| = |Q W - r| (mm/s)",
                vec![series("|zeta|", steps, |s| s.zeta)],
            )
        }
    })
}

/// Why a trace of `controller` has no composite figure of `what`.
fn without_the_law(controller: &str, what: &str) -> String {
    format!(
        "{controller} without the composite law has no {what} (set [controller.ismc-nn.composite])"
    )
}

/// The names of the figures `trace` has.
pub fn available(trace: &TraceFile) -> Vec<&'static str> {
    Figure::ALL
        .into_iter()
        .filter(|&f| trace_chart(trace, f).is_ok())
        .map(Figure::name)
        .collect()
}

/// The names of a comparison's figures, after `<stem>-`, in the order
/// [`comparison_charts`] gives them.
pub const COMPARISON: [&str; 4] = [
    "compare-error",
    "compare-error-settled",
    "compare-tracking",
    "compare-control",
];

/// The charts of a comparison of controllers, one trace each (in the order given), each with
/// its name of [`COMPARISON`]: their errors e (mm) overlaid, the same from the scenario's
/// `metrics.t_settle` on (the window of e_ss, where the transient no longer hides the steady
/// state; left out when the run ends before it), their positions x with the reference x_d
/// (mm), and their controls u (V), against t (s). `None` without a trace.
pub fn comparison_charts(traces: &[TraceFile]) -> Option<Vec<(&'static str, Chart)>> {
    let first = traces.first()?;
    let (name, _) = names(first);
    let per = |y: fn(&TraceStep) -> f64, from: f64| -> Vec<Series> {
        traces
            .iter()
            .map(|t| {
                let steps: Vec<TraceStep> =
                    t.steps.iter().filter(|s| s.t >= from).cloned().collect();
                series(&names(t).1, &steps, |s| Some(y(s)))
            })
            .collect()
    };
    let chart = |what: &str, y_label: &str, series: Vec<Series>| Chart {
        title: format!("{name}: {what}"),
        x_label: TIME.to_owned(),
        y_label: y_label.to_owned(),
        series,
    };
    let start = f64::NEG_INFINITY;
    let mut tracking = vec![series("x_d (reference)", &first.steps, |s| Some(s.x_ref))];
    tracking.extend(per(|s| s.x, start));
    let error_label = "e = x - x_d (mm)";
    let mut charts = vec![(
        COMPARISON[0],
        chart("tracking error", error_label, per(|s| s.e, start)),
    )];
    let settle = first
        .scenario
        .get("metrics")
        .and_then(|m| m.get("t_settle"))
        .and_then(serde_json::Value::as_f64)
        .filter(|&t| t > 0.0 && traces.iter().all(|tr| tr.steps.iter().any(|s| s.t >= t)));
    if let Some(t_settle) = settle {
        charts.push((
            COMPARISON[1],
            chart(
                &format!("tracking error from t = {t_settle} s (the e_ss window)"),
                error_label,
                per(|s| s.e, t_settle),
            ),
        ));
    }
    charts.push((COMPARISON[2], chart("tracking", "position (mm)", tracking)));
    charts.push((
        COMPARISON[3],
        chart("control", "u (V)", per(|s| s.u, start)),
    ));
    Some(charts)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(controller: &str, steps: Vec<TraceStep>) -> TraceFile {
        TraceFile {
            scenario: serde_json::json!({ "name": "t", "controller": { "kind": controller } }),
            steps,
            metrics: None,
        }
    }

    fn step(k: u32) -> TraceStep {
        TraceStep {
            t: f64::from(k) * 0.1,
            u: 1.0,
            u_cmd: 1.0,
            ..TraceStep::default()
        }
    }

    #[test]
    fn a_trace_without_network_values_has_no_network_figures() {
        let t = trace("pid", (0..3).map(step).collect());
        for (figure, missing) in [
            (Figure::Friction, "F_NN"),
            (Figure::Weights, "weights W"),
            (Figure::Km, "km"),
        ] {
            let reason = trace_chart(&t, figure).expect_err("none");
            assert!(
                reason.starts_with("pid has no") && reason.contains(missing),
                "{reason}"
            );
        }
        assert_eq!(available(&t), ["tracking", "error", "control"]);
    }

    /// The network's estimate is F_NN signed by the velocity the controller evaluated it on:
    /// the feedback velocity (the estimate where there is one), or the reference velocity.
    #[test]
    fn the_friction_estimate_takes_the_sign_of_the_velocity_used() {
        let mut steps: Vec<TraceStep> = (0..3).map(step).collect();
        for (s, (v, v_ref)) in steps.iter_mut().zip([(2.0, -1.0), (-2.0, 1.0), (0.0, 1.0)]) {
            s.v = v;
            s.v_ref = v_ref;
            s.f_nn = Some(1.5);
        }
        steps[1].v_est = Some(3.0);
        let y = |t: &TraceFile| -> Vec<f64> {
            let chart = trace_chart(t, Figure::Friction).expect("a network");
            chart.series[1].points.iter().map(|p| p.1).collect()
        };
        assert_eq!(y(&trace("ismc-nn", steps.clone())), [1.5, 1.5, 0.0]);
        let mut on_reference = trace("ismc-nn", steps);
        on_reference.scenario["controller"]["ismc-nn"] =
            serde_json::json!({ "friction_velocity": "reference" });
        assert_eq!(y(&on_reference), [-1.5, 1.5, 1.5]);
    }

    /// One series per weight, as many as the longest W; a sample without W is a gap.
    #[test]
    fn weights_are_one_series_each() {
        let mut steps: Vec<TraceStep> = (0..3).map(step).collect();
        steps[0].w = Some(vec![1.0, 2.0]);
        steps[2].w = Some(vec![3.0, 4.0]);
        let chart = trace_chart(&trace("ismc-nn", steps), Figure::Weights).expect("W");
        let labels: Vec<&str> = chart.series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["W_1", "W_2"]);
        assert_eq!(chart.series[1].points[2], (0.2, 4.0));
        assert!(chart.series[0].points[1].1.is_nan());
        assert_eq!(chart.title, "t, ismc-nn: network weights");
    }

    /// The composite law's figures: lambda_min(Q) and |zeta| as the trace holds them (a
    /// missing sample is a gap), and the scenario's gate_threshold as a constant line; without
    /// the law's values, neither figure, with a reason that says how to get them.
    #[test]
    fn the_composite_figures_draw_the_law_s_values() {
        let mut steps: Vec<TraceStep> = (0..3).map(step).collect();
        for (s, (l, z)) in steps.iter_mut().zip([
            (Some(0.0), Some(3.0)),
            (None, None),
            (Some(2e-4), Some(0.5)),
        ]) {
            s.lambda_min = l;
            s.zeta = z;
        }
        let mut t = trace("ismc-nn", steps.clone());
        t.scenario["controller"]["ismc-nn"] =
            serde_json::json!({ "composite": { "gate_threshold": 1e-4 } });
        let chart = trace_chart(&t, Figure::Excitation).expect("lambda_min");
        assert_eq!(chart.series.len(), 2);
        assert_eq!(chart.series[0].points[2], (0.2, 2e-4));
        assert!(chart.series[0].points[1].1.is_nan());
        assert!(chart.series[1].points.iter().all(|p| p.1 == 1e-4));
        let chart = trace_chart(&t, Figure::PredictionError).expect("zeta");
        let zeta: Vec<f64> = chart.series[0].points.iter().map(|p| p.1).collect();
        assert_eq!((zeta[0], zeta[2]), (3.0, 0.5));
        let plain = trace("ismc-nn", (0..3).map(step).collect());
        for figure in [Figure::Excitation, Figure::PredictionError] {
            let reason = trace_chart(&plain, figure).expect_err("no law");
            assert!(reason.contains("without the composite law"), "{reason}");
            assert!(figure.composite_only());
        }
        assert!(Figure::ALL.iter().filter(|f| f.composite_only()).count() == 2);
    }

    /// The command is drawn beside the applied control only where the actuator changed it.
    #[test]
    fn the_command_is_drawn_where_it_differs_from_the_control() {
        let mut steps: Vec<TraceStep> = (0..3).map(step).collect();
        let plain = trace_chart(&trace("pid", steps.clone()), Figure::Control).expect("u");
        assert_eq!(plain.series.len(), 1);
        steps[1].u_cmd = 5.0;
        let limited = trace_chart(&trace("pid", steps), Figure::Control).expect("u");
        assert_eq!(limited.series.len(), 2);
        assert_eq!(limited.series[1].points[1], (0.1, 5.0));
    }
}
