//! Figures: `usm-cli plot TRACE.mcap`, `run --plot DIR`, `compare --plot DIR`, and the
//! committed figures of the documentation (the drawing of single charts and distributions is
//! tested in the binary's `render` module).

use std::path::{Path, PathBuf};

use crate::support::svg::{SERIES_COLOURS, Svg};
use crate::support::{MINIMAL_SCENARIO, doc, files_in, json_stdout, root, text, usm};

/// A PID scenario as small as [`MINIMAL_SCENARIO`].
const PID_SCENARIO: &str = r#"duration = 0.01
[controller]
kind = "pid"
[controller.pid]
preset = "paper"
"#;

/// A folder holding `scenario` as `s.toml`, run there with `args` after `run s.toml`.
fn run_in(scenario: &str, args: &[&str]) -> (tempfile::TempDir, std::process::Output) {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), scenario).expect("write");
    let mut all = vec!["run", "s.toml"];
    all.extend_from_slice(args);
    let out = usm(&all, dir.path());
    (dir, out)
}

fn sorted_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = files_in(dir)
        .into_iter()
        .map(|n| n.to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn plot_draws_every_figure_of_an_ismc_nn_trace_with_its_series_and_labelled_axes() {
    let (dir, out) = run_in(MINIMAL_SCENARIO, &["-o", "s.mcap"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = usm(&["plot", "s.mcap", "-o", "figs"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let figs = dir.path().join("figs");
    let expected = [
        // (figure, y label, legend texts: none for a single series)
        (
            "tracking",
            "position (mm)",
            vec!["x_d (reference)", "x (position)"],
        ),
        ("error", "e = x - x_d (mm)", vec![]),
        ("control", "u (V)", vec![]),
        (
            "friction",
            "friction (mm/s^2)",
            vec!["F (true friction)", "W.Phi sign(v) (network)"],
        ),
        ("weights", "W (mm/s^2)", vec!["W_1", "W_2", "W_3"]),
        ("km", "km (mm/s^2)", vec![]),
    ];
    let names: Vec<String> = expected
        .iter()
        .map(|(f, _, _)| format!("s-{f}.svg"))
        .collect();
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(sorted_names(&figs), sorted);
    let stdout = text(&out.stdout);
    for (name, (figure, y_label, legend)) in names.iter().zip(&expected) {
        assert!(stdout.contains(&format!("figs/{name}")), "{stdout}");
        let svg = Svg::parse(&std::fs::read(figs.join(name)).expect("read"));
        assert_eq!((svg.width, svg.height), (900.0, 500.0));
        assert!(svg.has_text("t (s)"), "{figure}: {:?}", svg.texts);
        assert!(svg.has_text(y_label), "{figure}: {:?}", svg.texts);
        assert!(
            svg.texts.iter().any(|t| t.starts_with("s, ismc-nn: ")),
            "{figure}: a title naming the scenario and controller: {:?}",
            svg.texts
        );
        let series = legend.len().max(1);
        assert_eq!(svg.series(), series, "{figure}");
        for label in legend {
            assert!(svg.has_text(label), "{figure}: legend {label}");
        }
        // A legend mark per series besides its line, where there is a legend.
        let marks = if legend.is_empty() { 0 } else { series };
        assert_eq!(svg.lines.len(), series + marks, "{figure}");
        assert!(
            SERIES_COLOURS[..series]
                .iter()
                .all(|c| svg.lines.iter().any(|l| l.0 == *c))
        );
    }
}

/// A trace of the composite law has two figures more, `excitation` (lambda_min(Q) with the
/// gate threshold) and `prediction-error` (|zeta|); a trace of the paper's law has neither and
/// does not list them as left out, and asking for one by name says what the trace lacks and
/// how to get it.
#[test]
fn a_composite_trace_has_its_excitation_and_prediction_error_figures() {
    let scenario = format!(
        "{MINIMAL_SCENARIO}v_s = 0.19\n[controller.ismc-nn.composite]\ngate_threshold = 2e-6\n"
    );
    let (dir, out) = run_in(
        &scenario.replace("duration = 0.01", "duration = 0.6"),
        &["-o", "c.mcap"],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = usm(&["plot", "c.mcap", "-o", "figs"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(!stdout.contains("left out"), "{stdout}");
    let figs = dir.path().join("figs");
    assert_eq!(sorted_names(&figs).len(), 8, "{:?}", sorted_names(&figs));
    for (figure, y_label, legend) in [
        (
            "excitation",
            "lambda_min(Q) (s)",
            &[
                "lambda_min(Q)",
                "gate_threshold (the gate fully open above)",
            ][..],
        ),
        ("prediction-error", "|zeta| = |Q W - r| (mm/s)", &[][..]),
    ] {
        let svg = Svg::parse(&std::fs::read(figs.join(format!("c-{figure}.svg"))).expect("read"));
        assert!(svg.has_text(y_label), "{figure}: {:?}", svg.texts);
        assert_eq!(svg.series(), legend.len().max(1), "{figure}");
        for label in legend {
            assert!(svg.has_text(label), "{figure}: legend {label}");
        }
    }

    // the paper's law: six figures, none of the law's, and no word of them
    let (dir, out) = run_in(MINIMAL_SCENARIO, &["-o", "s.mcap"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = usm(&["plot", "s.mcap", "-o", "figs"], dir.path());
    let stdout = text(&out.stdout);
    assert!(
        out.status.success() && !stdout.contains("left out"),
        "{stdout}"
    );
    assert_eq!(sorted_names(&dir.path().join("figs")).len(), 6);
    let out = usm(
        &["plot", "s.mcap", "--figures", "prediction-error"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("`prediction-error` cannot be drawn")
            && stderr.contains("without the composite law")
            && stderr.contains("[controller.ismc-nn.composite]"),
        "{stderr}"
    );
}

#[test]
fn a_pid_trace_has_no_network_figures_and_says_which_it_left_out() {
    let (dir, out) = run_in(PID_SCENARIO, &["-o", "p.mcap"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = usm(&["plot", "p.mcap"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("left out: friction (pid has no network estimate F_NN), weights (pid has no network weights W), km (pid has no robust gain km)"),
        "{stdout}"
    );
    let svgs: Vec<String> = sorted_names(dir.path())
        .into_iter()
        .filter(|n| n.ends_with(".svg"))
        .collect();
    assert_eq!(svgs, ["p-control.svg", "p-error.svg", "p-tracking.svg"]);

    // Asked for by name, W is an error, and nothing is written.
    let out = usm(
        &["plot", "p.mcap", "--figures", "error,weights", "-o", "only"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("`weights` cannot be drawn")
            && stderr.contains("pid has no network weights W"),
        "{stderr}"
    );
    assert!(
        !dir.path().join("only").exists(),
        "the new folder is removed again"
    );
    assert!(
        !stderr.contains("created the folder"),
        "a folder removed again is not reported as created: {stderr}"
    );
    // written, the new folder is reported
    let out = usm(&["plot", "p.mcap", "-o", "made"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("note: created the folder made for the figures"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn figures_are_deterministic_and_png_has_its_signature_and_size() {
    let (dir, out) = run_in(MINIMAL_SCENARIO, &["-o", "s.mcap"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    for sub in ["a", "b"] {
        let out = usm(
            &["plot", "s.mcap", "-o", sub, "--figures", "tracking"],
            dir.path(),
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
        let out = usm(
            &[
                "plot",
                "s.mcap",
                "-o",
                sub,
                "--format",
                "png",
                "--size",
                "640x360",
                "--figures",
                "error",
            ],
            dir.path(),
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
    }
    for name in ["s-tracking.svg", "s-error.png"] {
        let a = std::fs::read(dir.path().join("a").join(name)).expect("a");
        let b = std::fs::read(dir.path().join("b").join(name)).expect("b");
        assert!(a == b, "{name}: the same trace gives the same bytes");
    }
    let png = std::fs::read(dir.path().join("a/s-error.png")).expect("png");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // The IHDR chunk comes first: its width and height, big-endian, at bytes 16..24.
    assert_eq!(&png[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    assert_eq!((be(&png[16..20]), be(&png[20..24])), (640, 360));
}

#[test]
fn bad_inputs_are_refused_with_their_reason_and_nothing_is_written() {
    let (dir, out) = run_in(MINIMAL_SCENARIO, &["-o", "s.mcap"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let d = dir.path();
    let before = sorted_names(d);

    // A file that is not a trace: bad input.
    let out = usm(&["plot", "s.toml"], d);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("s.toml is not a readable MCAP file"),
        "{}",
        text(&out.stderr)
    );
    // A trace that is not there: it cannot be read.
    let out = usm(&["plot", "missing.mcap"], d);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("cannot read the trace missing.mcap"));
    // A folder whose parent does not exist.
    let out = usm(&["plot", "s.mcap", "-o", "no/such/dir"], d);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr)
            .contains("neither it nor the folder no/such it would be created in exists"),
        "{}",
        text(&out.stderr)
    );
    // A file given as the folder.
    let out = usm(&["plot", "s.mcap", "-o", "s.toml"], d);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("it is not a folder"));
    // An unknown format, and a size out of bounds.
    let out = usm(&["plot", "s.mcap", "--format", "jpg"], d);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("possible values: svg, png"));
    let out = usm(&["plot", "s.mcap", "--size", "100x5000"], d);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("each from 200 to 4000"),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(sorted_names(d), before, "nothing was written");

    // A figure that would replace the trace itself (through a link) is refused.
    std::os::unix::fs::symlink("s.mcap", d.join("s-error.svg")).expect("symlink");
    let trace = std::fs::read(d.join("s.mcap")).expect("trace");
    let out = usm(&["plot", "s.mcap"], d);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("would overwrite the trace s.mcap"),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(std::fs::read(d.join("s.mcap")).expect("trace"), trace);

    // A folder where a figure goes: the set is refused whole, no figure and no temporary file.
    std::fs::remove_file(d.join("s-error.svg")).expect("rm");
    std::fs::create_dir(d.join("s-km.svg")).expect("mkdir");
    let out = usm(&["plot", "s.mcap"], d);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("s-km.svg"),
        "{}",
        text(&out.stderr)
    );
    let mut expected = before.clone();
    expected.push("s-km.svg".to_owned());
    expected.sort();
    assert_eq!(sorted_names(d), expected);
}

#[test]
fn run_plot_draws_the_run_without_a_trace_and_leaves_no_trace_behind() {
    let (dir, out) = run_in(
        MINIMAL_SCENARIO,
        &["--no-trace", "--plot", "figs", "--json"],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report = json_stdout(&out);
    assert!(report["trace"].is_null(), "{report}");
    assert_eq!(sorted_names(dir.path()), ["figs", "s.toml"]);
    let figs = sorted_names(&dir.path().join("figs"));
    assert_eq!(
        figs,
        [
            "s-control.svg",
            "s-error.svg",
            "s-friction.svg",
            "s-km.svg",
            "s-tracking.svg",
            "s-weights.svg"
        ]
    );
    assert!(text(&out.stderr).contains("plot: figs/s-weights.svg"));

    // With a trace, the figures are those `plot` draws from it, byte for byte.
    let out = usm(
        &["run", "s.toml", "-o", "s.mcap", "--plot", "again"],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = usm(&["plot", "s.mcap", "-o", "fromtrace"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    for name in &figs {
        let a = std::fs::read(dir.path().join("again").join(name)).expect("a");
        let b = std::fs::read(dir.path().join("fromtrace").join(name)).expect("b");
        assert!(a == b, "{name}");
    }

    // A folder that cannot be made is refused before the run.
    let out = usm(
        &["run", "s.toml", "--no-trace", "--plot", "no/such"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("run --plot no/such"),
        "{}",
        text(&out.stderr)
    );
    assert!(out.stdout.is_empty(), "nothing ran");
}

#[test]
fn compare_plot_overlays_the_controllers() {
    let (dir, _) = run_in(MINIMAL_SCENARIO, &["--no-trace"]);
    let out = usm(
        &[
            "compare",
            "s.toml",
            "--controllers",
            "ismc-nn,ismc",
            "--plot",
            ".",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(
        sorted_names(dir.path()),
        [
            "s-compare-control.svg",
            "s-compare-error.svg",
            "s-compare-tracking.svg",
            "s.toml"
        ]
    );
    let svg = Svg::parse(&std::fs::read(dir.path().join("s-compare-error.svg")).expect("read"));
    assert_eq!(svg.series(), 2);
    assert!(
        svg.has_text("ismc-nn") && svg.has_text("ismc"),
        "{:?}",
        svg.texts
    );
    assert!(svg.has_text("e = x - x_d (mm)") && svg.has_text("t (s)"));
    let svg = Svg::parse(&std::fs::read(dir.path().join("s-compare-tracking.svg")).expect("read"));
    assert_eq!(svg.series(), 3, "the reference and each controller's x");

    // With t_settle inside the run, the error from then on too: samples k = 51..=100 of the
    // 101 (t = k 1e-4 s >= 0.00505 s), against all 101 in the whole error.
    let out = usm(
        &[
            "compare",
            "s.toml",
            "--controllers",
            "ismc-nn,ismc",
            "--plot",
            "settled",
            "--set",
            "metrics.t_settle=0.00505",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let settled = dir.path().join("settled");
    assert_eq!(
        sorted_names(&settled).len(),
        4,
        "{:?}",
        sorted_names(&settled)
    );
    let whole = Svg::parse(&std::fs::read(settled.join("s-compare-error.svg")).expect("read"));
    let late =
        Svg::parse(&std::fs::read(settled.join("s-compare-error-settled.svg")).expect("read"));
    assert!(
        late.has_text("s: tracking error from t = 0.00505 s (the e_ss window)"),
        "{:?}",
        late.texts
    );
    let data = |svg: &Svg| -> Vec<usize> {
        svg.lines
            .iter()
            .filter(|l| l.1.len() > 2)
            .map(|l| l.1.len())
            .collect()
    };
    assert_eq!(data(&whole), [101, 101]);
    assert_eq!(data(&late), [50, 50]);
}

/// The figures of the paper scenario (docs/plots.md, and Fig. 4 in docs/fitting.md), redrawn
/// as those pages say, equal the committed ones byte for byte, each within 300 kB though drawn
/// from 50 001 samples.
#[test]
fn the_committed_figures_are_those_the_documented_command_draws() {
    let committed = root().join("docs/figures");
    let (plots, fitting) = (doc("plots.md"), doc("fitting.md"));
    let command = "cargo run -p usm-cli -- run configs/paper.toml --no-trace --plot docs/figures";
    assert!(
        plots.contains(command),
        "docs/plots.md documents the command"
    );
    let dir = tempfile::tempdir().expect("temp dir");
    let out_dir: PathBuf = dir.path().join("figures");
    let out = usm(
        &[
            "run",
            "configs/paper.toml",
            "--no-trace",
            "--plot",
            out_dir.to_str().expect("UTF-8 path"),
        ],
        &root(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    // Fig. 4: the fit, drawn by its own documented command.
    let fit_command = "cargo run -p usm-cli -- fit --plot docs/figures/fit.svg";
    assert!(
        fitting.contains(fit_command),
        "docs/fitting.md documents the fit's command"
    );
    let fit_path = out_dir.join("fit.svg");
    let out = usm(
        &["fit", "--plot", fit_path.to_str().expect("UTF-8 path")],
        &root(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let names = sorted_names(&out_dir);
    assert_eq!(names.len(), 7, "{names:?}");
    // the composite law's figures (composite-*) are kept current by cli_composite_weights.rs
    let mut paper_figures = sorted_names(&committed);
    paper_figures.retain(|n| !n.starts_with("composite-"));
    assert_eq!(paper_figures, names, "docs/figures holds exactly these");
    for name in &names {
        let fresh = std::fs::read(out_dir.join(name)).expect("fresh");
        let old = std::fs::read(committed.join(name)).expect("committed");
        assert!(
            fresh == old,
            "docs/figures/{name} is stale: regenerate it with `{command}` and `{fit_command}`"
        );
        assert!(fresh.len() < 300_000, "{name}: {} bytes", fresh.len());
        let page = if name == "fit.svg" { &fitting } else { &plots };
        assert!(
            page.contains(&format!("](figures/{name})")),
            "docs/plots.md or docs/fitting.md embeds {name}"
        );
    }
}

/// `fit --plot FILE` (Fig. 4): the friction model against the least-squares and the paper's
/// networks, against t on the default signal and against v on a range; the JSON on stdout stays
/// one document, and a bad figure name is refused before anything is computed.
#[test]
fn fit_plot_draws_the_friction_against_the_networks() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = usm(&["fit", "--plot", "fig4.svg"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("figure: fig4.svg"));
    let svg = Svg::parse(&std::fs::read(dir.path().join("fig4.svg")).expect("the figure"));
    for label in [
        "t (s)",
        "friction (mm/s^2)",
        "F (friction model)",
        "least squares, 3 nodes, v_s = 1.000 mm/s",
        "paper's W = [2, -2.68, 2.05]",
    ] {
        assert!(svg.has_text(label), "{label}: {:?}", svg.texts);
    }
    assert_eq!(svg.series(), 3);

    let out = usm(
        &[
            "fit",
            "--range=-2,2",
            "--nodes",
            "4",
            "--json",
            "--plot",
            "r.png",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(json_stdout(&out)["nodes"], 4);
    let png = std::fs::read(dir.path().join("r.png")).expect("the PNG");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let out = usm(&["fit", "--range=-2,2", "--plot", "r.svg"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let svg = Svg::parse(&std::fs::read(dir.path().join("r.svg")).expect("the figure"));
    assert!(svg.has_text("v (mm/s)"), "{:?}", svg.texts);

    for (bad, code) in [("fig.txt", 2), ("missing/fig.svg", 1)] {
        let out = usm(&["fit", "--plot", bad], dir.path());
        assert_eq!(
            out.status.code(),
            Some(code),
            "{bad}: {}",
            text(&out.stderr)
        );
        assert!(out.stdout.is_empty(), "{bad}: nothing computed nor printed");
        assert!(!dir.path().join(bad).exists());
    }
}

/// `sweep --plot DIR`: the distributions of e_ss, e_rms and u_tv under each controller, one
/// box per controller carrying its sample count; a folder whose parent is missing is refused
/// before anything runs.
#[test]
fn sweep_plot_draws_each_metrics_distribution_per_controller() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = root().join("configs/paper.toml");
    let paper = paper.to_str().expect("UTF-8 path");
    let args = [
        "sweep",
        paper,
        "--set",
        "duration=0.05",
        "--set",
        "metrics.t_settle=0.02",
        "--samples",
        "5",
        "--vary",
        "plant.friction.alpha0=uniform(0.5,2)",
        "--controllers",
        "ismc-nn,ismc",
    ];
    let mut with_plot = args.to_vec();
    with_plot.extend(["--plot", "figs"]);
    let out = usm(&with_plot, dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("figures: figs/paper-sweep-e_ss.svg"));
    for (metric, label) in [
        ("e_ss", "e_ss (mm)"),
        ("e_rms", "e_rms (mm)"),
        ("u_tv", "u_tv (V/s)"),
    ] {
        let name = format!("paper-sweep-{metric}.svg");
        let svg = Svg::parse(&std::fs::read(dir.path().join("figs").join(&name)).expect("read"));
        assert!(svg.has_text(label), "{name}: {:?}", svg.texts);
        assert!(
            svg.texts
                .iter()
                .any(|t| t.starts_with("paper: ") && t.ends_with("over 5 samples")),
            "{name}: {:?}",
            svg.texts
        );
        for controller in ["ismc-nn", "ismc"] {
            assert!(
                svg.texts
                    .iter()
                    .any(|t| t.starts_with(controller) && t.contains("n = 5")),
                "{name}: a box for {controller} with its count: {:?}",
                svg.texts
            );
        }
    }
    let mut bad = args.to_vec();
    bad.extend(["--plot", "missing/figs"]);
    let out = usm(&bad, dir.path());
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(out.stdout.is_empty());
    assert!(text(&out.stderr).contains("missing/figs"));
}

/// `run --plot DIR --plot-format png` and the same for `compare`: PNG figures, by their
/// signature; `--plot-format` without `--plot` is a usage error.
#[test]
fn run_and_compare_draw_png_on_request() {
    let (dir, out) = run_in(
        MINIMAL_SCENARIO,
        &["--no-trace", "--plot", "r", "--plot-format", "png"],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let names = sorted_names(&dir.path().join("r"));
    assert_eq!(names.len(), 6, "{names:?}");
    for name in &names {
        assert!(name.ends_with(".png"), "{name}");
        let png = std::fs::read(dir.path().join("r").join(name)).expect("read");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}");
    }
    let out = usm(
        &[
            "compare",
            "s.toml",
            "--controllers",
            "ismc-nn,ismc",
            "--plot",
            "c",
            "--plot-format",
            "png",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let names = sorted_names(&dir.path().join("c"));
    assert!(
        !names.is_empty() && names.iter().all(|n| n.ends_with(".png")),
        "{names:?}"
    );
    let out = usm(
        &["run", "s.toml", "--no-trace", "--plot-format", "png"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("--plot <DIR>"),
        "{}",
        text(&out.stderr)
    );
}

/// Ctrl-C (SIGINT) after a run while its trace is read back for `run --plot` (a 5 s run:
/// 50 000 samples, read in about a second): exit 130 and no figure nor folder for them (the
/// signal was ignored and the figures drawn, exit 0); the trace, complete, stays.
#[test]
fn ctrl_c_while_the_figures_are_prepared_writes_none() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = MINIMAL_SCENARIO.replace("duration = 0.01", "duration = 5.0");
    std::fs::write(dir.path().join("s.toml"), scenario).expect("write");
    let child = std::process::Command::new(crate::support::BIN)
        .args(["run", "s.toml", "-o", "r.mcap", "--plot", "figs"])
        .current_dir(dir.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    // Until the trace has its final name: the run is over and its figures are being prepared.
    let started = std::time::Instant::now();
    while !dir.path().join("r.mcap").exists() {
        assert!(started.elapsed().as_secs() < 60, "the run did not end");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let out = child.wait_with_output().expect("waits");
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted before the figures were drawn"),
        "{err}"
    );
    assert!(!dir.path().join("figs").exists());
    assert_eq!(sorted_names(dir.path()), ["r.mcap", "s.toml"]);
}

/// A trace cut short (a copy interrupted) is refused by `plot` and `fit --from` as cut short
/// or damaged, with exit 2 and nothing written.
#[test]
fn a_trace_cut_short_is_named_so() {
    let (dir, out) = run_in(MINIMAL_SCENARIO, &["-o", "s.mcap"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let d = dir.path();
    let bytes = std::fs::read(d.join("s.mcap")).expect("trace");
    std::fs::write(d.join("cut.mcap"), &bytes[..bytes.len() / 2]).expect("write");
    for args in [
        &["plot", "cut.mcap", "-o", "figs"][..],
        &["fit", "--from", "cut.mcap"][..],
    ] {
        let out = usm(args, d);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("cut.mcap is not a readable MCAP file: it starts as an MCAP file but is cut short or damaged"),
            "{args:?}: {err}"
        );
    }
    assert!(!d.join("figs").exists());
}
