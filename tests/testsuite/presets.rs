//! `usm-cli` presets, required gains and warnings: `preset = "paper"` in `[controller.ismc-nn]`
//! and `[controller.pid]` (resolved by `check`, overridable key by key), every missing gain
//! named at once, Karnopp's levels required, the warnings on settings that are legal but almost
//! surely a mistake, and every shipped config running cleanly within a stated error bound.

use std::process::Output;

use crate::support::{configs, text, usm};

/// `command` on `contents` written as `name` in a fresh folder, with `extra` arguments.
fn on_file(command: &str, name: &str, contents: &str, extra: &[&str]) -> Output {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join(name), contents).expect("write");
    let mut args = vec![command, name];
    args.extend_from_slice(extra);
    if command == "run" {
        args.push("--no-trace");
    }
    usm(&args, dir.path())
}

/// The settings warnings in `stderr` (those that name a key), one per line.
fn warnings(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.starts_with("warning: `"))
        .collect()
}

/// A short scenario with both controllers set by preset, scored from its start.
const PRESETS: &str = r#"duration = 0.05
[controller]
kind = "ismc-nn"
[controller.ismc-nn]
preset = "paper"
[controller.pid]
preset = "paper"
[metrics]
t_settle = 0.0
"#;

fn toml_table(text: &str) -> toml::Table {
    toml::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

fn number(table: &toml::Table, section: &str, key: &str) -> f64 {
    let v = &table["controller"][section][key];
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .unwrap_or_else(|| panic!("{section}.{key}: {v}"))
}

// ---- presets ----

/// `check` prints the preset's values resolved, and no `preset` key: the paper's ISMC-NN gains
/// of section IV-B, and the PID of pole placement (s + 500)^3 on the plant (26), whose gains are
/// computed here from the characteristic polynomial.
#[test]
fn check_prints_the_presets_values() {
    let out = on_file("check", "p.toml", PRESETS, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let printed = text(&out.stdout);
    assert!(!printed.contains("preset"), "{printed}");
    let t = toml_table(&printed);
    for (key, paper) in [
        ("ts", 1e-4),
        ("k1", 10.0),
        ("k2", 2000.0),
        ("xi1", 800.0),
        ("xi2", 700.0),
        ("gamma", 0.1),
    ] {
        assert_eq!(number(&t, "ismc-nn", key), paper, "ismc-nn.{key}");
    }
    let l: Vec<f64> = t["controller"]["ismc-nn"]["l"]
        .as_array()
        .expect("l")
        .iter()
        .map(|x| x.as_float().expect("a number"))
        .collect();
    assert_eq!(l, [100.0, 200.0, 200.0]);
    // s^3 + (a1 + b0 kd) s^2 + (a0 + b0 kp) s + b0 ki = (s + 500)^3
    let (a1, a0, b0, p) = (202.0, 248.4, 4940.0, 500.0_f64);
    let expected = [
        ("kp", (3.0 * p * p - a0) / b0),
        ("ki", p.powi(3) / b0),
        ("kd", (3.0 * p - a1) / b0),
        ("derivative_setpoint_weight", 1.0),
        ("ts", 1e-4),
    ];
    for (key, value) in expected {
        let got = number(&t, "pid", key);
        assert!(
            (got - value).abs() <= 1e-12 * value.abs(),
            "pid.{key}: {got} vs {value}"
        );
    }
    // the rounded gains configs/paper-pid.toml states
    assert!((number(&t, "pid", "kp") - 151.77).abs() < 5e-3);
    assert!((number(&t, "pid", "ki") - 25304.0).abs() < 0.5);
    assert!((number(&t, "pid", "kd") - 0.26275).abs() < 5e-6);
}

/// A key the section gives wins over the preset's, the others still come from it.
#[test]
fn an_explicit_key_wins_over_the_preset() {
    let scenario = PRESETS
        .replacen(
            "preset = \"paper\"\n",
            "preset = \"paper\"\nxi1 = 1000.0\nl = [1.0, 2.0]\n",
            1,
        )
        .replace(
            "[controller.pid]\npreset = \"paper\"\n",
            "[controller.pid]\nkd = 0.5\npreset = \"paper\"\n",
        );
    let out = on_file("check", "p.toml", &scenario, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let t = toml_table(&text(&out.stdout));
    assert_eq!(number(&t, "ismc-nn", "xi1"), 1000.0);
    assert_eq!(number(&t, "ismc-nn", "k2"), 2000.0);
    // two nodes, as `l` says: the preset's three rates are not taken
    let w0 = t["controller"]["ismc-nn"]["w0"].as_array().expect("w0");
    assert_eq!(w0.len(), 2);
    assert_eq!(number(&t, "pid", "kd"), 0.5);
    assert_eq!(number(&t, "pid", "ki"), 500.0_f64.powi(3) / 4940.0);
}

/// configs/paper.toml's explicit gains and the preset give the same resolved scenario: its
/// `[controller.ismc-nn]` replaced by `preset = "paper"` (and the model line, a comment)
/// prints the same.
#[test]
fn the_preset_is_configs_paper_toml() {
    let paper = crate::support::shipped("paper.toml");
    let start = paper.find("[controller.ismc-nn]").expect("section");
    let end = start + paper[start..].find("\n[sim]").expect("next section");
    let preset = format!(
        "{}[controller.ismc-nn]\npreset = \"paper\"\n{}",
        &paper[..start],
        &paper[end..]
    );
    assert_ne!(preset, paper);
    let a = on_file("check", "paper.toml", &paper, &[]);
    let b = on_file("check", "paper.toml", &preset, &[]);
    assert_eq!(a.status.code(), Some(0), "{}", text(&a.stderr));
    assert_eq!(b.status.code(), Some(0), "{}", text(&b.stderr));
    assert_eq!(text(&a.stdout), text(&b.stdout));
}

/// The scenario `check` prints re-runs identically without the preset: the same resolved
/// scenario again, and the same metrics, for both controllers.
#[test]
fn the_resolved_scenario_reruns_identically() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("p.toml"), PRESETS).expect("write");
    let first = usm(&["check", "p.toml"], dir.path());
    assert_eq!(first.status.code(), Some(0), "{}", text(&first.stderr));
    std::fs::write(dir.path().join("r.toml"), &first.stdout).expect("write");
    let second = usm(&["check", "r.toml"], dir.path());
    assert_eq!(text(&first.stdout), text(&second.stdout));
    for kind in ["ismc-nn", "pid"] {
        let metrics = |file: &str| {
            let out = usm(
                &["run", file, "--no-trace", "--json", "--controller", kind],
                dir.path(),
            );
            assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
            let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
            v["metrics"].clone()
        };
        assert_eq!(metrics("p.toml"), metrics("r.toml"), "{kind}");
    }
}

/// A preset that does not exist, or is not text, is refused with exit 2 at its key.
#[test]
fn an_unknown_preset_is_refused_by_its_key() {
    for (value, needle) in [
        ("\"paper2\"", "found \"paper2\", expected one of: paper"),
        ("3", "found 3, expected text in quotes"),
    ] {
        let scenario = PRESETS.replacen("preset = \"paper\"", &format!("preset = {value}"), 1);
        let out = on_file("check", "p.toml", &scenario, &[]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("p.toml:5:10: `controller.ismc-nn.preset`: ") && err.contains(needle),
            "{err}"
        );
    }
}

/// An unknown key in a section read with presets is named at its own line, and the keys
/// expected include `composite` and `preset`.
#[test]
fn an_unknown_key_beside_a_preset_is_located_at_its_line() {
    let scenario = PRESETS.replacen("preset = \"paper\"\n", "preset = \"paper\"\nk3 = 1.0\n", 1);
    let out = on_file("check", "p.toml", &scenario, &[]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("p.toml:6:6: `controller.ismc-nn.k3`: unknown key, expected one of: ts, k1")
            && err.trim_end().ends_with(", fault, composite, preset"),
        "{err}"
    );
}

// ---- required gains ----

/// Without a preset, every missing gain of a section is named in one error, with the preset
/// that would fill them.
#[test]
fn every_missing_gain_is_named_at_once() {
    let ismc =
        "duration = 0.05\n[controller]\nkind = \"ismc-nn\"\n[controller.ismc-nn]\nk1 = 10.0\n";
    let out = on_file("check", "s.toml", ismc, &[]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            "`controller.ismc-nn`: missing keys `k2`, `xi1`, `xi2`, `l`, `gamma`: each is \
             required here"
        ) && err.contains("preset = \"paper\""),
        "{err}"
    );
    let bare = ismc.replace("k1 = 10.0\n", "");
    let err = text(&on_file("check", "s.toml", &bare, &[]).stderr);
    assert!(
        err.contains("missing keys `k1`, `k2`, `xi1`, `xi2`, `l`, `gamma`"),
        "{err}"
    );
    let pid = "duration = 0.05\n[controller]\nkind = \"pid\"\n[controller.pid]\nkp = 100.0\n";
    let out = on_file("check", "s.toml", pid, &[]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            "`controller.pid`: missing keys `ki`, `kd`, `derivative_setpoint_weight`: each \
             is required here"
        ),
        "{err}"
    );
}

/// A PID that leaves out `ki`, `kd` or the set-point weight is refused, not run with that
/// term at 0; with all four it runs.
#[test]
fn a_pid_without_a_gain_is_refused_not_zeroed() {
    let full = "duration = 0.05\n[controller]\nkind = \"pid\"\n[controller.pid]\nkp = 150.0\n\
                ki = 25000.0\nkd = 0.26\nderivative_setpoint_weight = 1.0\n[metrics]\n\
                t_settle = 0.0\n";
    let out = on_file("run", "s.toml", full, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    for line in [
        "ki = 25000.0\n",
        "kd = 0.26\n",
        "derivative_setpoint_weight = 1.0\n",
    ] {
        let key = line.split(' ').next().expect("key");
        let out = on_file("run", "s.toml", &full.replace(line, ""), &[]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{key}: {err}");
        assert!(
            err.contains(&format!("missing key `{key}`: it is required here")),
            "{key}: {err}"
        );
    }
}

/// A bare `model = "karnopp"` is refused, naming its three levels at once; with them it runs.
#[test]
fn karnopp_levels_are_required() {
    let scenario = format!("{PRESETS}[plant.friction]\nmodel = \"karnopp\"\n");
    let out = on_file("check", "s.toml", &scenario, &[]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`plant.friction`: missing keys `alpha0`, `alpha1`, `alpha2`")
            && err.contains("mm/s^2"),
        "{err}"
    );
    let given = format!("{scenario}alpha0 = 50.0\nalpha1 = 50.0\nalpha2 = 10.0\n");
    let out = on_file("check", "s.toml", &given, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    // an unknown key is still named first, as before
    let out = on_file("check", "s.toml", &format!("{scenario}alpha3 = 1.0\n"), &[]);
    assert!(
        text(&out.stderr).contains("`plant.friction.alpha3`: unknown key"),
        "{}",
        text(&out.stderr)
    );
}

// ---- warnings ----

/// Each warning: on stderr, prefixed `warning:`, naming its key; the run still succeeds (exit
/// 0), and with `--json` stdout is the JSON report alone.
#[test]
fn each_suspicious_setting_is_warned_about_by_its_key() {
    let move_ = "[reference]\nkind = \"point-to-point\"\ntarget = 1.0\nv_max = 5.0\n\
                 a_max = 100.0\nj_max = 1e4\n";
    let cases: Vec<(&str, String, &[&str], &str)> = vec![
        (
            // 1 mm at 5 mm/s: 0.2 s of cruise, 0.26 s in all, longer than the run's 0.05 s
            "a move that ends after the run",
            format!("{PRESETS}{move_}"),
            &[],
            "`reference`: the move to target = 1 mm ends at t = 0.26 s, after the run's \
             duration = 0.05 s",
        ),
        (
            "t_settle at the end of the run",
            PRESETS.to_owned(),
            &["--set", "metrics.t_settle=0.05"],
            "`metrics.t_settle`: t_settle = 0.05 s is not before the end of the run",
        ),
        (
            "t_settle after the end of the run",
            PRESETS.to_owned(),
            &["--set", "metrics.t_settle=1.0"],
            "scored over no sample and is omitted",
        ),
        (
            "a controller limit above the actuator's",
            format!("{PRESETS}[actuator]\nu_min = -10.0\nu_max = 10.0\n"),
            &[
                "--set",
                "controller.ismc-nn.u_min=-10.0",
                "--set",
                "controller.ismc-nn.u_max=15.0",
            ],
            "`controller.ismc-nn.u_max`: u_max = 15 V, above the actuator's while the \
             actuator limits at actuator.u_max = 10 V",
        ),
        (
            "a controller without a lower limit where the actuator has one",
            format!("{PRESETS}[actuator]\nu_min = -10.0\nu_max = 10.0\n"),
            &["--set", "controller.ismc-nn.u_max=10.0"],
            "`controller.ismc-nn.u_min`: no u_min (unlimited) while the actuator limits at \
             actuator.u_min = -10 V",
        ),
        (
            // static level 1 + 1.1 = 2.1 mm/s^2 over b0 = 4940: 0.425 mV
            "the paper's friction levels with the physical sign",
            format!("{PRESETS}[plant.friction]\nmodel = \"stribeck\"\n"),
            &[],
            "`plant.friction`: model = \"stribeck\" with levels of at most 2.1 mm/s^2",
        ),
        (
            // 4 mm/s^2 over b0 = 4940: 0.81 mV
            "levels below 1 mV",
            format!(
                "{PRESETS}[plant.friction]\nmodel = \"stribeck\"\nalpha0 = 2.0\nalpha1 = 2.0\n\
                 alpha2 = 1.0\n"
            ),
            &[],
            "is 0.8097166 mV of drive at b0 = 4940",
        ),
        (
            // one period of the sine: amplitude 1 mm, so at most 0.01 mm per count
            "an encoder coarser than the amplitude / 100",
            format!("{PRESETS}[sensor]\nresolution = 0.02\n"),
            &["--set", "duration=1.0"],
            "`sensor.resolution`: resolution = 0.02 mm is coarser than 1/100 of the \
             reference's amplitude (1 mm",
        ),
    ];
    for (what, scenario, extra, needle) in &cases {
        for json in [false, true] {
            let mut args = extra.to_vec();
            if json {
                args.push("--json");
            }
            let out = on_file("run", "s.toml", scenario, &args);
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(0), "{what}: {err}");
            let found = warnings(&err);
            assert_eq!(found.len(), 1, "{what}: {err}");
            assert!(found[0].contains(needle), "{what}: lacks `{needle}`: {err}");
            let stdout = text(&out.stdout);
            assert!(!stdout.contains("warning"), "{what}: {stdout}");
            if json {
                serde_json::from_str::<serde_json::Value>(&stdout)
                    .unwrap_or_else(|e| panic!("{what}: {e}: {stdout}"));
            }
        }
    }
}

/// Near misses give no warning: a move that ends just inside the run, t_settle just before
/// the end, controller limits equal to the actuator's or inside them, just over 1 mV of
/// friction, an encoder just finer than the amplitude / 100, and the paper's own friction model.
#[test]
fn settings_just_inside_the_bounds_give_no_warning() {
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "a move ending at 0.26 s of a 0.3 s run",
            format!(
                "{}[reference]\nkind = \"point-to-point\"\ntarget = 1.0\n",
                PRESETS.replace("duration = 0.05", "duration = 0.3")
            ),
            &[],
        ),
        (
            "t_settle before the end",
            PRESETS.to_owned(),
            &["--set", "metrics.t_settle=0.049"],
        ),
        (
            "limits inside the actuator's",
            format!("{PRESETS}[actuator]\nu_min = -10.0\nu_max = 10.0\n"),
            &[
                "--set",
                "controller.ismc-nn.u_min=-10.0",
                "--set",
                "controller.ismc-nn.u_max=8.0",
            ],
        ),
        (
            // static level 5 mm/s^2 over b0 = 4940: 1.01 mV
            "just over 1 mV of friction",
            format!(
                "{PRESETS}[plant.friction]\nmodel = \"karnopp\"\nalpha0 = 3.0\nalpha1 = 2.0\n\
                 alpha2 = 0.0\n"
            ),
            &[],
        ),
        (
            "the paper's friction model",
            format!("{PRESETS}[plant.friction]\nmodel = \"stribeck\"\nsign = \"paper\"\n"),
            &[],
        ),
        (
            "an encoder just finer than the amplitude / 100",
            format!("{PRESETS}[sensor]\nresolution = 0.0099\n"),
            &["--set", "duration=1.0"],
        ),
    ];
    for (what, scenario, extra) in &cases {
        let out = on_file("run", "s.toml", scenario, extra);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{what}: {err}");
        assert!(warnings(&err).is_empty(), "{what}: {err}");
    }
}

// ---- the shipped configs ----

/// The bound on each shipped config's e_ss (mm) under its own controller, and why. A new file
/// in configs/ needs a row here.
const BOUNDS: &[(&str, f64, &str)] = &[
    (
        "paper.toml",
        1e-4,
        "exact sensors and 0.4 mV of friction: a ten-thousandth of the 1 mm amplitude",
    ),
    ("paper-ismc.toml", 1e-4, "as paper.toml"),
    (
        "composite.toml",
        1e-4,
        "as paper.toml, with the composite law learning the friction curve (1.7e-7 mm)",
    ),
    (
        "composite-staircase.toml",
        1e-4,
        "as paper.toml, on the staircase of constant-speed moves (9.0e-7 mm)",
    ),
    (
        "paper-pid.toml",
        1e-4,
        "as paper.toml; the PID has no friction model, and keeps 6.5e-5 mm",
    ),
    (
        "point-to-point.toml",
        1e-4,
        "as paper.toml, holding the target",
    ),
    (
        "csv-reference.toml",
        1e-4,
        "as paper.toml, on the recorded profile",
    ),
    (
        "mismatch.toml",
        1e-3,
        "20 % model error: a thousandth of the amplitude",
    ),
    (
        "karnopp.toml",
        1e-3,
        "51 mV of sticking friction at every reversal: a thousandth of the amplitude",
    ),
    (
        "realistic.toml",
        2e-4,
        "its header measures 1.22e-4 mm over seeds 0 to 3; the encoder alone costs 0.6e-4",
    ),
    (
        "estimated-velocity.toml",
        1e-3,
        "the one-sample delay costs x_d' Ts = 6.3e-4 mm, plus a few counts of 1e-4 mm",
    ),
    (
        "sweep.toml",
        2e-4,
        "realistic.toml's loop on its nominal plant (the [sweep] section is not run)",
    ),
    (
        "faults.toml",
        2.0,
        "a dead actuator and a stuck encoder: the loop stays on the 2 mm stroke",
    ),
];

/// Every file in configs/ passes `check` and `run` with exit 0, without a settings warning,
/// and with e_ss below its bound. Only faults.toml warns, as its header says, that the
/// controller output its safe value.
#[test]
fn every_shipped_config_runs_cleanly_within_its_bound() {
    let mut files: Vec<String> = std::fs::read_dir(configs())
        .expect("configs/")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    let dir = tempfile::tempdir().expect("temp dir");
    for file in &files {
        let (_, bound, why) = BOUNDS
            .iter()
            .find(|(name, _, _)| name == file)
            .unwrap_or_else(|| panic!("{file}: no e_ss bound in BOUNDS"));
        let path = configs().join(file);
        let path = path.to_str().expect("UTF-8 path");
        let check = usm(&["check", path], dir.path());
        let err = text(&check.stderr);
        assert_eq!(check.status.code(), Some(0), "{file}: {err}");
        assert!(err.is_empty(), "{file}: check: {err}");
        let run = usm(&["run", path, "--no-trace", "--json"], dir.path());
        let err = text(&run.stderr);
        assert_eq!(run.status.code(), Some(0), "{file}: {err}");
        assert!(warnings(&err).is_empty(), "{file}: {err}");
        if *file != "faults.toml" {
            assert!(err.is_empty(), "{file}: {err}");
        }
        let v: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
        let e_ss = v["metrics"]["e_ss"]
            .as_f64()
            .unwrap_or_else(|| panic!("{file}: no e_ss: {v}"));
        assert!(
            e_ss.is_finite() && e_ss < *bound,
            "{file}: e_ss = {e_ss} mm, expected below {bound} ({why})"
        );
    }
}

/// With a preset and no `l`, the network has the preset's 3 nodes: a `w0` of another length is
/// refused by saying where the 3 comes from, not by citing an `l` the file does not have; with
/// `l` of 5 rates the same `w0` is taken.
#[test]
fn a_node_count_set_by_the_preset_is_named_as_such() {
    let file = "duration = 0.05\n[controller]\nkind = \"ismc-nn\"\n\
                [controller.ismc-nn]\npreset = \"paper\"\nw0 = [0.0, 0.0, 0.0, 0.0, 0.0]\n";
    let out = on_file("check", "nodes.toml", file, &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("`controller.ismc-nn.w0`"), "{err}");
    assert!(err.contains("expected a list of 3 numbers"), "{err}");
    assert!(!err.contains("`controller.ismc-nn.l` has 3"), "{err}");
    assert!(
        err.contains("without `controller.ismc-nn.l`") && err.contains("preset"),
        "{err}"
    );
    let out = on_file(
        "check",
        "nodes.toml",
        file,
        &["--set", "controller.ismc-nn.l=[1.0, 1.0, 1.0, 1.0, 1.0]"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}
