//! `usm-cli run` on bad input: malformed scenarios and overrides named by key, and outputs that
//! cannot be written or would overwrite an input.

use super::*;

#[test]
fn unwritable_output_is_exit_1_and_says_why() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = configs().join("paper.toml");
    let out = usm(
        &[
            "run",
            paper.to_str().expect("utf-8"),
            "-o",
            "/nonexistent-dir/trace.mcap",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.contains("/nonexistent-dir/trace.mcap") && err.contains("does not exist"),
        "{err}"
    );
}

/// A minimal valid scenario: each malformed case below changes one thing in it.
const BASE: &str = r#"
duration = 0.01
[plant.friction]
model = "stribeck"
[controller]
kind = "ismc-nn"
[controller.ismc-nn]
k1 = 10.0
k2 = 2000.0
xi1 = 800.0
xi2 = 700.0
l = [100.0, 200.0, 200.0]
gamma = 0.1
"#;

fn replace(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

/// Each malformed scenario stops before any simulation with exit status 2, and a message that
/// names the offending key (and, for TOML, the file and line).
#[test]
fn malformed_scenarios_exit_2_and_name_the_key() {
    // (what, file contents, extension, texts the message must contain: the key path, and what
    // was found and expected where the message can say it)
    type Case = (&'static str, String, &'static str, &'static [&'static str]);
    let cases: Vec<Case> = vec![
        (
            "TOML syntax",
            replace("duration = 0.01", "duration = "),
            "toml",
            &["bad.toml:2:12", "expected"],
        ),
        (
            "wrong type",
            replace("duration = 0.01", "duration = \"five\""),
            "toml",
            &[
                "bad.toml:2:12",
                "`duration`",
                "the text \"five\"",
                "expected a number",
            ],
        ),
        (
            "unknown top-level key",
            format!("durations = 1.0\n{BASE}"),
            "toml",
            &["bad.toml:1:1", "`durations`", "expected one of"],
        ),
        (
            "unknown controller key",
            replace("gamma = 0.1", "gamma = 0.1\nk3 = 1.0"),
            "toml",
            &["`controller.ismc-nn.k3`", "unknown key", "expected one of"],
        ),
        (
            "missing duration",
            replace("duration = 0.01", ""),
            "toml",
            &["`duration`", "missing"],
        ),
        (
            "missing k2",
            replace("k2 = 2000.0", ""),
            "toml",
            &["`controller.ismc-nn`", "missing key `k2`"],
        ),
        (
            "k1 negative",
            replace("k1 = 10.0", "k1 = -1.0"),
            "toml",
            &[
                "bad.toml:8:6",
                "`controller.ismc-nn.k1`",
                "found -1",
                "must be > 0",
            ],
        ),
        (
            "xi2 zero",
            replace("xi2 = 700.0", "xi2 = 0.0"),
            "toml",
            &["`controller.ismc-nn.xi2`", "found 0", "> 0"],
        ),
        (
            "gamma zero",
            replace("gamma = 0.1", "gamma = 0.0"),
            "toml",
            &["`controller.ismc-nn.gamma`", "found 0", "> 0"],
        ),
        (
            "ts zero",
            replace("k1 = 10.0", "k1 = 10.0\nts = 0.0"),
            "toml",
            &["`controller.ismc-nn.ts`", "found 0", "> 0"],
        ),
        (
            "negative rate",
            replace("l = [100.0, 200.0, 200.0]", "l = [100.0, -1.0, 200.0]"),
            "toml",
            &["`controller.ismc-nn.l[1]`", "found -1", ">= 0"],
        ),
        (
            "too many nodes",
            replace(
                "l = [100.0, 200.0, 200.0]",
                "l = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
            ),
            "toml",
            &["`controller.ismc-nn.l`", "found 9 nodes", "expected 1 to 8"],
        ),
        (
            "wrong vector length",
            replace("gamma = 0.1", "gamma = 0.1\nw0 = [1.0, 2.0]"),
            "toml",
            &[
                "`controller.ismc-nn.w0`",
                "found a list of 2 values",
                "expected a list of 3 numbers",
            ],
        ),
        (
            "duration negative",
            replace("duration = 0.01", "duration = -1.0"),
            "toml",
            &["`duration`", "found -1", "expected a finite time > 0 s"],
        ),
        (
            "duration NaN",
            replace("duration = 0.01", "duration = nan"),
            "toml",
            &["`duration`", "found NaN", "expected a finite time"],
        ),
        (
            "zero substeps",
            format!("{BASE}[sim]\nsubsteps = 0\n"),
            "toml",
            &["`sim.substeps`", "found 0", "expected an integer >= 1"],
        ),
        (
            "b0 zero",
            format!("{BASE}[plant]\nb0 = 0.0\n"),
            "toml",
            &["`plant.b0`", "found 0", "expected"],
        ),
        (
            "unknown friction model",
            replace("model = \"stribeck\"", "model = \"coulomb\""),
            "toml",
            &[
                "`plant.friction.model`",
                "found \"coulomb\"",
                "expected one of: none, stribeck, karnopp, lugre",
            ],
        ),
        (
            "friction negative",
            replace(
                "model = \"stribeck\"",
                "model = \"stribeck\"\nbeta1 = -20.0",
            ),
            "toml",
            &[
                "`plant.friction.beta1`",
                "found -20",
                "expected a finite number >= 0",
            ],
        ),
        (
            "reference frequency",
            format!("{BASE}[reference]\nkind = \"sine\"\nfrequency = -1.0\n"),
            "toml",
            &["`reference.frequency`", "found -1", "expected"],
        ),
        (
            "sensor noise",
            format!("{BASE}[sensor]\nnoise_std = -1.0\n"),
            "toml",
            &["`sensor.noise_std`", "found -1", "expected"],
        ),
        (
            "sensor delay",
            format!("{BASE}[sensor]\ndelay = 100000000000\n"),
            "toml",
            &[
                "`sensor.delay`",
                "found 100000000000",
                "at most 1000000 samples",
            ],
        ),
        (
            "actuator limits",
            format!("{BASE}[actuator]\nu_min = 1.0\nu_max = -1.0\n"),
            "toml",
            &["`actuator.u_max`", "found -1", "above u_min"],
        ),
        (
            "controller limits",
            replace("gamma = 0.1", "gamma = 0.1\nu_min = 1.0\nu_max = -1.0"),
            "toml",
            &[
                "`controller.ismc-nn.u_max`",
                "found -1",
                "greater than `u_min` = 1",
            ],
        ),
        (
            "cutoff above Nyquist",
            replace(
                "gamma = 0.1",
                "gamma = 0.1\nvelocity = { estimated = { cutoff_hz = 9000.0 } }",
            ),
            "toml",
            &[
                "`controller.ismc-nn.velocity.estimated.cutoff_hz`",
                "found 9000",
                "below the Nyquist frequency",
            ],
        ),
        (
            "measured velocity without a velocity sensor",
            format!("{BASE}[sensor]\nmeasure_velocity = false\n"),
            "toml",
            &[
                "`controller.ismc-nn.velocity`",
                "found \"measured\"",
                "expected an estimate from position",
            ],
        ),
        (
            "unknown kind",
            replace("kind = \"ismc-nn\"", "kind = \"lqr\""),
            "toml",
            &[
                "`controller.kind`",
                "found \"lqr\"",
                "expected one of: ismc-nn, ismc, pid",
            ],
        ),
        (
            "pid without settings",
            replace("kind = \"ismc-nn\"", "kind = \"pid\""),
            "toml",
            &["`controller.pid`", "is missing"],
        ),
        (
            "trace every zero",
            format!("{BASE}[trace]\nevery = 0\n"),
            "toml",
            &["`trace.every`", "found 0", "expected an integer >= 1"],
        ),
        (
            "too stiff for RK4",
            replace("model = \"stribeck\"", "model = \"lugre\"\nsigma0 = 1e9")
                + "[sim]\nsubsteps = 1\n",
            "toml",
            &[
                "`sim.substeps`",
                "found 1",
                "or more, or integrator = \"dopri\"",
            ],
        ),
        (
            "too much work",
            format!("{BASE}[sim]\nsubsteps = 4000000000\n"),
            "toml",
            &["`sim.substeps`", "found 4000000000", "at most 1e10"],
        ),
        (
            "JSON syntax",
            "{\"duration\": }".to_owned(),
            "json",
            &["bad.json:1:14", "expected value"],
        ),
        (
            "JSON unknown key",
            r#"{"duration": 1.0, "seeds": 3, "controller": {"kind": "pid"}}"#.to_owned(),
            "json",
            &["bad.json:1:", "`seeds`", "unknown key"],
        ),
        (
            "JSON wrong type",
            r#"{"duration": 1.0, "seed": "x", "controller": {"kind": "pid"}}"#.to_owned(),
            "json",
            &[
                "bad.json:1:",
                "`seed`",
                "the text \"x\"",
                "expected a whole number >= 0",
            ],
        ),
    ];
    assert!(cases.len() >= 20);
    let dir = tempfile::tempdir().expect("temp dir");
    for (what, contents, ext, needles) in &cases {
        let name = format!("bad.{ext}");
        std::fs::write(dir.path().join(&name), contents).expect("write");
        for command in ["run", "check"] {
            // `run` without --no-trace: a bad scenario must not leave a trace either.
            let out = usm(&[command, &name], dir.path());
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{what} ({command}): {err}");
            for needle in needles.iter() {
                assert!(
                    err.contains(needle),
                    "{what} ({command}): message lacks `{needle}`: {err}"
                );
            }
            assert!(err.starts_with("error: "), "{what}: {err}");
            assert!(!err.contains("panicked"), "{what}: {err}");
        }
        std::fs::remove_file(dir.path().join(&name)).expect("remove");
        let left = files_in(dir.path());
        assert!(
            left.is_empty(),
            "{what}: no trace from a bad scenario: {left:?}"
        );
    }
}

#[test]
fn set_overrides_apply_and_bad_overrides_are_errors() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), BASE).expect("write");
    let out = usm(
        &[
            "check",
            "s.toml",
            "--set",
            "controller.ismc-nn.k1=12.5",
            "--json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let resolved: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(resolved["controller"]["ismc-nn"]["k1"], 12.5);
    assert_eq!(resolved["name"], "s");

    let out = usm(&["check", "s.toml", "--set", "duration.x=1"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("duration"),
        "{}",
        text(&out.stderr)
    );

    let out = usm(
        &["check", "s.toml", "--set", "controller.ismc-nn.k1=-3"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("controller.ismc-nn.k1") && err.contains("-3"),
        "{err}"
    );

    let out = usm(&["check", "s.toml", "--set", "nokey"], dir.path());
    assert_eq!(out.status.code(), Some(2));
}

/// Two traces on one path, or a trace on the scenario itself, are refused before anything runs.
#[test]
fn colliding_output_paths_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), BASE).expect("write");
    let out = usm(
        &["run", "s.toml", "-o", "same", "--csv", "same"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("different names"));
    let out = usm(&["run", "s.toml", "-o", "./s.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("would overwrite s.toml, the scenario file"));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("s.toml")).expect("read"),
        BASE
    );
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 1);
}
