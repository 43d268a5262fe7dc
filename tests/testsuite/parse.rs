//! `usm-cli` reading its inputs: size limits on scenario and CSV files, unknown keys under
//! every tagged section, error messages that name the key and speak of numbers and lists,
//! `--set` on JSON scenarios, and CSV references relative to the scenario's folder.

use std::path::Path;

use crate::support::{MINIMAL_SCENARIO, text, usm};

/// A minimal valid scenario (0.01 s, ISMC-NN with three nodes).
const BASE: &str = r#"duration = 0.01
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

/// `check` on `contents` written as `name` in a fresh folder: (exit status, stderr).
fn check(name: &str, contents: &str) -> (Option<i32>, String) {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join(name), contents).expect("write");
    let out = usm(&["check", name], dir.path());
    (out.status.code(), text(&out.stderr))
}

// ---- size limits ----

/// A scenario file over 1 MiB is refused with exit 2 and the limit, before anything runs; so is
/// an endless one (a device, read through its path).
#[test]
fn scenario_files_over_the_limit_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let big = dir.path().join("big.toml");
    // valid TOML all the way: a comment line after the scenario, to 1 MiB + 1 byte
    let mut contents = BASE.to_owned();
    let limit = usm_scenario::parse::MAX_SCENARIO_BYTES as usize;
    assert_eq!(limit, 1 << 20);
    contents.push('#');
    contents.push_str(&"x".repeat(limit + 1 - contents.len()));
    assert_eq!(contents.len(), limit + 1);
    std::fs::write(&big, &contents).expect("write");
    let out = usm(&["check", "big.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("big.toml") && err.contains("1 MiB"), "{err}");

    // one byte less is read
    contents.pop();
    std::fs::write(&big, &contents).expect("write");
    let out = usm(&["check", "big.toml"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));

    let out = usm(&["check", "/dev/zero"], dir.path());
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("1 MiB"), "{}", text(&out.stderr));
}

/// A CSV reference over 256 MiB is an error at `reference.path` with exit 2 that gives the
/// limit, and nothing is simulated; one that is not a regular file (a device that never ends,
/// `/dev/zero`, or a directory) is refused before it is read.
#[test]
fn csv_references_over_the_limit_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let big = dir.path().join("big.csv");
    let file = std::fs::File::create(&big).expect("create");
    // a sparse file one byte over the limit
    file.set_len(usm_plant::MAX_CSV_BYTES + 1).expect("set_len");
    drop(file);
    std::fs::create_dir(dir.path().join("folder.csv")).expect("mkdir");
    for (path, says) in [
        ("big.csv", "256 MiB"),
        ("/dev/zero", "it is a device, not a regular file"),
        ("folder.csv", "it is a directory, not a regular file"),
    ] {
        let scenario = format!("{BASE}[reference]\nkind = \"csv\"\npath = \"{path}\"\n");
        std::fs::write(dir.path().join("s.toml"), scenario).expect("write");
        let out = usm(&["run", "s.toml", "--no-trace"], dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{path}: {err}");
        assert!(
            err.contains("reference.path") && err.contains(says),
            "{path}: {err}"
        );
        assert!(out.stdout.is_empty(), "{path}: nothing ran");
    }
}

// ---- unknown keys under every tagged section ----

/// The names a tagged key takes, as the error for an unknown one lists them (after
/// "expected": "one of: a, b, c", or names in backquotes).
fn names_listed(err: &str) -> Vec<String> {
    let (_, list) = err
        .rsplit_once("expected ")
        .unwrap_or_else(|| panic!("no list of names in: {err}"));
    let list = list
        .trim()
        .trim_start_matches("one of")
        .trim_start_matches(':');
    list.split([',', '`', ' '])
        .map(str::trim)
        .filter(|n| !n.is_empty() && *n != "or")
        .map(str::to_owned)
        .collect()
}

/// A minimal scenario without friction, disturbance or reference, to which a test adds one.
const CORE: &str = MINIMAL_SCENARIO;

/// For each tagged section, every variant (as the file's own error lists them, so that a new
/// variant is walked too) given one key it does not have is refused with exit 2, and the
/// message names that key by its full path, at its line. A variant without settings
/// (`model = "none"`, `kind = "none"`) takes no other key at all.
#[test]
fn every_variant_of_every_tagged_section_refuses_unknown_keys() {
    // (section's TOML with {} for the variant's name, the tag's key path, the unknown key's path)
    let sections: [(&str, &str, &str); 4] = [
        (
            "[plant.friction]\nmodel = \"{}\"\nbogus_key = 1.0\n",
            "plant.friction.model",
            "plant.friction.bogus_key",
        ),
        (
            "[disturbance]\nkind = \"{}\"\nbogus_key = 1.0\n",
            "disturbance.kind",
            "disturbance.bogus_key",
        ),
        (
            "[disturbance]\nkind = \"sum\"\n[[disturbance.terms]]\nkind = \"{}\"\nbogus_key = 1.0\n",
            "disturbance.terms[0].kind",
            "disturbance.terms[0].bogus_key",
        ),
        (
            "[reference]\nkind = \"{}\"\nbogus_key = 1.0\n",
            "reference.kind",
            "reference.bogus_key",
        ),
    ];
    for (section, tag, key) in sections {
        let (code, err) = check(
            "s.toml",
            &format!("{CORE}{}", section.replace("{}", "no-such")),
        );
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains(&format!("`{tag}`")), "{err}");
        let names = names_listed(&err);
        assert!(
            names.len() >= 2 && names.iter().any(|n| n == "none" || n == "sine"),
            "{err}"
        );
        for name in &names {
            let contents = format!("{CORE}{}", section.replace("{}", name));
            // the unknown key is on the last line of the file
            let line = contents.lines().count();
            let (code, err) = check("s.toml", &contents);
            assert_eq!(code, Some(2), "{tag} = {name}: {err}");
            assert!(
                err.contains(&format!("s.toml:{line}:"))
                    && err.contains(&format!("`{key}`: unknown key")),
                "{tag} = {name}: {err}"
            );
        }
    }
}

/// The velocity source (`{ estimated = { cutoff_hz = .. } }`, or `"measured"`) refuses keys it
/// does not have, for each of its variants.
#[test]
fn velocity_sources_refuse_unknown_keys() {
    let with = |velocity: &str| {
        CORE.replace(
            "gamma = 0.1\n",
            &format!("gamma = 0.1\nvelocity = {velocity}\n"),
        )
    };
    let (code, err) = check("s.toml", &with("\"no-such\""));
    assert_eq!(code, Some(2), "{err}");
    let names = names_listed(&err);
    assert!(names.contains(&"estimated".to_owned()), "{err}");
    for name in names {
        let (code, err) = check(
            "s.toml",
            &with(&format!("{{ {name} = {{ bogus_key = 1.0 }} }}")),
        );
        assert_eq!(code, Some(2), "{name}: {err}");
        assert!(
            err.contains(&format!("`controller.ismc-nn.velocity.{name}")),
            "{name}: {err}"
        );
        assert!(
            err.contains("bogus_key") || err.contains("takes none"),
            "{name}: {err}"
        );
    }
}

/// The same in a JSON scenario: `kind = "none"` with another key is refused, by its path.
#[test]
fn json_unit_variants_refuse_unknown_keys() {
    let json = r#"{"duration": 0.01, "disturbance": {"kind": "none", "value": 3.0},
        "controller": {"kind": "pid", "pid": {"kp": 1.0}}}"#;
    let (code, err) = check("s.json", json);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("`disturbance.value`: unknown key"), "{err}");
}

/// `--set plant.friction.model=none` on a file with Stribeck parameters does not keep them
/// quietly: the first of them is named.
#[test]
fn set_to_a_variant_without_settings_refuses_the_files_settings() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = CORE.replace(
        "[controller]",
        "[plant.friction]\nmodel = \"stribeck\"\nalpha0 = 1.0\n[controller]",
    );
    std::fs::write(dir.path().join("s.toml"), &scenario).expect("write");
    let json = r#"{"duration": 0.01, "plant": {"friction": {"model": "stribeck", "beta1": 20.0}},
        "controller": {"kind": "pid", "pid": {"kp": 1.0, "ki": 0.0, "kd": 0.0,
        "derivative_setpoint_weight": 0.0}}}"#;
    std::fs::write(dir.path().join("s.json"), json).expect("write");
    for (file, key) in [("s.toml", "alpha0"), ("s.json", "beta1")] {
        let out = usm(
            &["check", file, "--set", "plant.friction.model=none"],
            dir.path(),
        );
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(
            err.contains(&format!("`plant.friction.{key}`: unknown key"))
                && err.contains("model = \"none\" takes no other keys"),
            "{file}: {err}"
        );
    }
}

// ---- messages in a reader's words ----

/// 1-based (line, column) of the first occurrence of `needle` in `text`, found by hand.
fn position(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).unwrap_or_else(|| panic!("{needle}"));
    let line = text[..at].matches('\n').count() + 1;
    let column = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// Each message shape the tagged sections and serde produced names the key by its full path,
/// at the value's line and column, says what was found and what was expected in words, and
/// speaks no Rust (no `f64`, `usize`, `variant`, `invalid type`).
#[test]
fn messages_name_the_key_and_speak_plainly() {
    // (what, scenario, value whose position the message must give, texts it must contain)
    type Case = (&'static str, String, &'static str, &'static [&'static str]);
    let cases: Vec<Case> = vec![
        (
            "unknown key under model = none",
            CORE.replace(
                "[controller]",
                "[plant.friction]\nmodel = \"none\"\nsign = \"paper\"\n[controller]",
            ),
            "\"paper\"",
            &[
                "`plant.friction.sign`: unknown key",
                "model = \"none\" takes no other keys",
            ],
        ),
        (
            "unknown key under stribeck",
            CORE.replace(
                "[controller]",
                "[plant.friction]\nmodel = \"stribeck\"\nsigns = \"paper\"\n[controller]",
            ),
            "\"paper\"",
            &[
                "`plant.friction.signs`: unknown key",
                "expected one of: sign, alpha0",
            ],
        ),
        (
            "text for a number in a tagged section",
            format!("{CORE}[reference]\nkind = \"sine\"\namplitude = \"20 mm/s\"\n"),
            "\"20 mm/s\"",
            &["`reference.amplitude`: found the text \"20 mm/s\", expected a number"],
        ),
        (
            "a nested term",
            format!(
                "{CORE}[disturbance]\nkind = \"sum\"\n[[disturbance.terms]]\nkind = \"noise\"\nstd = 1.0\nbandwidth = true\n"
            ),
            "true",
            &["`disturbance.terms[0].bandwidth`: found true, expected a number"],
        ),
        (
            "a fraction for a count",
            format!("{CORE}[sensor]\ndelay = 1.5\n"),
            "1.5",
            &["`sensor.delay`: found 1.5, expected a whole number >= 0"],
        ),
        (
            "a negative count",
            format!("{CORE}[trace]\nevery = -1\n"),
            "-1",
            &["`trace.every`: found -1, expected a whole number >= 0"],
        ),
        (
            "a velocity estimator without its settings",
            CORE.replace("gamma = 0.1\n", "gamma = 0.1\nvelocity = \"estimated\"\n"),
            "\"estimated\"",
            &["`controller.ismc-nn.velocity`: found \"estimated\" without its settings"],
        ),
        (
            "w0 longer than l",
            CORE.replace(
                "l = [100.0, 200.0, 200.0]",
                "l = [100.0, 200.0]\nw0 = [0.0, 0.0, 0.0]",
            ),
            "[0.0, 0.0, 0.0]",
            &[
                "`controller.ismc-nn.w0`: found a list of 3 values, expected a list of 2 numbers, one per node",
                "`controller.ismc-nn.l` has 2",
            ],
        ),
        (
            "w0 shorter than l",
            CORE.replace(
                "l = [100.0, 200.0, 200.0]",
                "l = [100.0, 200.0, 200.0]\nw0 = [0.0]",
            ),
            "[0.0]",
            &["`controller.ismc-nn.w0`: found a list of 1 value, expected a list of 3 numbers"],
        ),
        (
            "l, which fixes the node count, not a list",
            CORE.replace("l = [100.0, 200.0, 200.0]", "l = \"x\""),
            "\"x\"",
            &["`controller.ismc-nn.l`: found the text \"x\", expected a list of 1 to 8 numbers"],
        ),
        (
            "a count too large for its type",
            format!("{CORE}[sim]\nsubsteps = 99999999999\n"),
            "99999999999",
            &["`sim.substeps`: found 99999999999, expected a whole number from 1 to 4294967295"],
        ),
        (
            "an unknown friction model",
            CORE.replace(
                "[controller]",
                "[plant.friction]\nmodel = \"coulomb\"\n[controller]",
            ),
            "\"coulomb\"",
            &[
                "`plant.friction.model`: found \"coulomb\", expected one of: none, stribeck, karnopp, lugre",
            ],
        ),
        (
            "a reference without its kind",
            format!("{CORE}[reference]\namplitude = 1.0\n"),
            "[reference]",
            &[
                "`reference.kind`: missing",
                "one of: sine, multi-sine, triangle, point-to-point, staircase, csv",
            ],
        ),
    ];
    for (what, contents, value, needles) in &cases {
        let (code, err) = check("s.toml", contents);
        assert_eq!(code, Some(2), "{what}: {err}");
        let (line, column) = position(contents, value);
        assert!(
            err.contains(&format!("s.toml:{line}:{column}: ")),
            "{what}: not at {line}:{column}: {err}"
        );
        for needle in needles.iter() {
            assert!(err.contains(needle), "{what}: lacks `{needle}`: {err}");
        }
        for rust in [
            "f64",
            "usize",
            "u64",
            "variant",
            "invalid type",
            "invalid length",
            "at `",
        ] {
            assert!(!err.contains(rust), "{what}: says `{rust}`: {err}");
        }
    }
}

/// In a JSON scenario the key inside a tagged section is named too.
#[test]
fn json_messages_name_the_key_inside_tagged_sections() {
    let json = r#"{"duration": 0.01, "plant": {"friction": {"model": "stribeck", "alpha0": "x"}},
        "controller": {"kind": "pid", "pid": {"kp": 1.0}}}"#;
    let (code, err) = check("s.json", json);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("`plant.friction.alpha0`: found the text \"x\", expected a number"),
        "{err}"
    );
}

// ---- --set on JSON, CSV references ----

/// `check --json` on `file` in `dir` with `--set` overrides: the resolved scenario.
fn resolved(dir: &Path, file: &str, sets: &[&str]) -> serde_json::Value {
    let mut args = vec!["check", file, "--json"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let out = usm(&args, dir);
    assert!(out.status.success(), "{file}: {}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON")
}

/// A JSON scenario with `--set` overrides resolves to the same scenario as the TOML file it
/// was converted from with the same overrides, and the overrides are applied.
#[test]
fn set_on_a_json_scenario_matches_the_toml_one() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let dir = tempfile::tempdir().expect("temp dir");
    for name in ["paper", "realistic"] {
        let toml_text =
            std::fs::read_to_string(configs.join(format!("{name}.toml"))).expect("read");
        // the same document as JSON, converted here by the toml and serde_json crates
        let doc: serde_json::Value = toml::from_str(&toml_text).expect("TOML");
        std::fs::write(dir.path().join(format!("{name}.toml")), &toml_text).expect("write");
        std::fs::write(
            dir.path().join(format!("{name}.json")),
            serde_json::to_string_pretty(&doc).expect("JSON"),
        )
        .expect("write");
        let sets = [
            "controller.ismc-nn.k1=12.5",
            "controller.ismc-nn.l=[50.0, 60.0]",
            "controller.ismc-nn.w0=[0.5, -0.5]",
            "controller.ismc-nn.lambda=[0.0, 1.0]",
            "sensor.delay=2",
            "plant.friction.alpha0=1.5",
            "seed=7",
        ];
        let from_toml = resolved(dir.path(), &format!("{name}.toml"), &sets);
        let from_json = resolved(dir.path(), &format!("{name}.json"), &sets);
        assert_eq!(from_toml, from_json, "{name}");
        let c = &from_json["controller"]["ismc-nn"];
        assert_eq!(c["k1"], 12.5, "{name}");
        assert_eq!(c["l"], serde_json::json!([50.0, 60.0]), "{name}");
        assert_eq!(c["w0"], serde_json::json!([0.5, -0.5]), "{name}");
        assert_eq!(from_json["sensor"]["delay"], 2, "{name}");
        assert_eq!(c["lambda"], serde_json::json!([0.0, 1.0]), "{name}");
        assert_eq!(from_json["plant"]["friction"]["alpha0"], 1.5, "{name}");
        assert_eq!(from_json["seed"], 7, "{name}");
        // and without overrides the two files are the same scenario too
        assert_eq!(
            resolved(dir.path(), &format!("{name}.toml"), &[]),
            resolved(dir.path(), &format!("{name}.json"), &[]),
            "{name}"
        );
    }
}

/// `x = 3 t^2 - 2 t^3` at t = 0, 0.1, .., 1: it starts and ends at rest, so the clamped
/// spline through these samples is this cubic itself.
fn cubic_csv(newline: &str) -> String {
    let mut csv = format!("time, position{newline}# s, mm{newline}");
    for k in 0..=10 {
        let t = k as f64 / 10.0;
        csv.push_str(&format!("{t}, {}{newline}", 3.0 * t * t - 2.0 * t * t * t));
    }
    csv
}

/// Runs `sub/s.toml` (a CSV reference at `path` relative to `sub/`) from the folder above it:
/// the rows of its CSV trace as (t, x_ref).
fn run_csv_reference(csv: &str) -> Vec<(f64, f64)> {
    let dir = tempfile::tempdir().expect("temp dir");
    let sub = dir.path().join("sub");
    std::fs::create_dir_all(sub.join("refs")).expect("mkdir");
    std::fs::write(sub.join("refs/cubic.csv"), csv).expect("write");
    let scenario = CORE.replace("duration = 0.01", "duration = 0.02")
        + "[reference]\nkind = \"csv\"\npath = \"refs/cubic.csv\"\n";
    std::fs::write(sub.join("s.toml"), scenario).expect("write");
    let out = usm(
        &["run", "sub/s.toml", "--no-trace", "--csv", "out.csv"],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let trace = std::fs::read_to_string(dir.path().join("out.csv")).expect("trace");
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (t, x_ref) = (col("t"), col("x_ref"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[t].parse().expect("t"), f[x_ref].parse().expect("x_ref"))
        })
        .collect()
}

/// A CSV reference's relative path is taken from the scenario's folder, not the working
/// directory, and the trace follows the file: x_ref = 3 t^2 - 2 t^3 at every row.
#[test]
fn csv_reference_paths_are_relative_to_the_scenario() {
    let rows = run_csv_reference(&cubic_csv("\n"));
    assert_eq!(rows.len(), 201, "0.02 s at 1e-4 s, both ends");
    for (t, x_ref) in rows {
        let x = 3.0 * t * t - 2.0 * t * t * t;
        assert!(
            (x_ref - x).abs() <= 1e-12,
            "t = {t}: x_ref = {x_ref}, expected {x}"
        );
    }
}

/// CRLF line endings give the same reference as LF ones.
#[test]
fn csv_references_with_crlf_read_as_with_lf() {
    let crlf = cubic_csv("\r\n");
    assert!(crlf.contains("\r\n"));
    assert_eq!(
        run_csv_reference(&crlf),
        run_csv_reference(&cubic_csv("\n"))
    );
}

/// A JSON section that gives its tag twice is refused, not read by its last value.
#[test]
fn json_tags_given_twice_are_refused() {
    let json = r#"{"duration": 0.01, "disturbance": {"kind": "constant", "value": 1.0, "kind": "none"},
        "controller": {"kind": "pid", "pid": {"kp": 1.0}}}"#;
    let (code, err) = check("s.json", json);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("`disturbance.kind`: the key is given twice"),
        "{err}"
    );
}

/// Feeds `fifo` (a named pipe made here) with `head` and then `fill` without end, until the
/// reader closes it.
fn endless_fifo(
    fifo: &Path,
    head: &'static str,
    fill: &'static [u8],
) -> std::thread::JoinHandle<()> {
    crate::support::mkfifo(fifo);
    let fifo = fifo.to_owned();
    std::thread::spawn(move || {
        use std::io::Write;
        // blocks until the reader opens the pipe
        let Ok(mut pipe) = std::fs::OpenOptions::new().write(true).open(&fifo) else {
            return;
        };
        if pipe.write_all(head.as_bytes()).is_err() {
            return;
        }
        let chunk = fill.repeat(65536 / fill.len());
        // ends when the reader closes its end (a broken pipe)
        while pipe.write_all(&chunk).is_ok() {}
    })
}

/// A named pipe that never ends is read up to the limit only as a scenario: exit 2 with the
/// limit, not memory filled. As a CSV reference (read twice) a pipe is refused.
#[test]
fn endless_pipes_are_read_up_to_the_limit() {
    let dir = tempfile::tempdir().expect("temp dir");
    let writer = endless_fifo(&dir.path().join("s.toml"), BASE, b"# endless comment\n");
    let out = usm(&["check", "s.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("1 MiB"), "{}", text(&out.stderr));
    writer.join().expect("writer");

    // a pipe as a CSV reference is refused without opening it (which would wait for a writer)
    crate::support::mkfifo(&dir.path().join("r.csv"));
    let scenario = format!("{BASE}[reference]\nkind = \"csv\"\npath = \"r.csv\"\n");
    std::fs::write(dir.path().join("c.toml"), scenario).expect("write");
    let out = usm(&["check", "c.toml"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("reference.path") && err.contains("it is a named pipe, not a regular file"),
        "{err}"
    );
}

/// Settings go by name: a list where a table of settings is expected (`[sensor]` as `[0.0]`, `spikes = [rate, amplitude]`, an interval as `[t0, duration]`) is
/// refused with exit 2 and the key, in TOML, in JSON and through `--set`, not read by position
/// (which skipped the key names, their checks for unknown keys, and took extra values or
/// defaults silently). The per-node lists `l`, `lambda` and `w0` are lists of numbers still.
#[test]
fn settings_given_as_a_list_are_refused_with_the_key() {
    let faults = "[sensor.faults]\nspikes = [0.5, 1.0, 3.0]\n";
    for (name, contents, key) in [
        ("a.toml", format!("sensor = [0.0]\n{BASE}"), "`sensor`"),
        (
            "b.toml",
            format!("{BASE}{faults}"),
            "`sensor.faults.spikes`",
        ),
        (
            "c.toml",
            format!("{BASE}[actuator.faults]\ndead = [[0.001, 0.001]]\n"),
            "`actuator.faults.dead[0]`",
        ),
        ("d.toml", format!("sim = [\"rk4\", 10]\n{BASE}"), "`sim`"),
        (
            "e.json",
            r#"{"duration": 0.01, "plant": [202.0, 248.4, 4940.0, 0.0, 0.0],
                "controller": {"kind": "ismc-nn", "ismc-nn": {"k1": 10.0, "k2": 2000.0,
                "xi1": 800.0, "xi2": 700.0, "l": [100.0, 200.0, 200.0], "gamma": 0.1}}}"#
                .to_owned(),
            "`plant`",
        ),
    ] {
        let (code, err) = check(name, &contents);
        assert_eq!(code, Some(2), "{name}: {err}");
        assert!(err.contains(key) && err.contains("list"), "{name}: {err}");
        assert!(err.contains("by name"), "{name}: {err}");
    }
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), BASE).expect("write");
    let out = usm(
        &[
            "check",
            "s.toml",
            "--set",
            "controller.ismc-nn.model=[202.0, 248.4, 4940.0]",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("`controller.ismc-nn.model`"), "{err}");
    let out = usm(
        &[
            "check",
            "s.toml",
            "--set",
            "controller.ismc-nn.w0=[1.0, 2.0, 3.0]",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}

/// A message quotes what it found briefly: a 100 000-character text, key or CSV field is cut
/// to its start and its length, so that the error stays a line a person reads (it was the
/// whole text, 100 kB on the terminal).
#[test]
fn long_texts_are_quoted_briefly_in_messages() {
    let long = "x".repeat(100_000);
    let brief = |code: Option<i32>, err: &str, what: &str, key: &str| {
        assert_eq!(code, Some(2), "{what}: {}", &err[..err.len().min(300)]);
        assert!(err.len() < 1000, "{what}: {} bytes", err.len());
        assert!(
            err.contains(key) && err.contains("100000 characters"),
            "{what}: {err}"
        );
    };
    let scenario = BASE.replace("duration = 0.01", &format!("duration = \"{long}\""));
    let (code, err) = check("a.toml", &scenario);
    brief(code, &err, "a text", "`duration`");
    let scenario = BASE.replace("k1 = 10.0", &format!("k1 = 10.0\n{long} = 1"));
    let (code, err) = check("b.toml", &scenario);
    brief(code, &err, "a key", "unknown key");
    let scenario = format!("{BASE}[reference]\nkind = \"{long}\"\n");
    let (code, err) = check("c.toml", &scenario);
    brief(code, &err, "a name", "`reference.kind`");

    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("ref.csv"), format!("0,0\n1,{long}\n")).expect("write");
    let scenario = format!("{BASE}[reference]\nkind = \"csv\"\npath = \"ref.csv\"\n");
    std::fs::write(dir.path().join("s.toml"), scenario).expect("write");
    let out = usm(&["check", "s.toml"], dir.path());
    let err = text(&out.stderr);
    brief(out.status.code(), &err, "a CSV field", "line 2");
}

/// A sample time far below any real one makes the duration too many samples: the message
/// gives that sample time as `1e-300`, not as three hundred zeros.
#[test]
fn a_tiny_sample_time_is_named_in_exponent_form() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), BASE).expect("write");
    let out = usm(
        &["check", "s.toml", "--set", "controller.ismc-nn.ts=1e-300"],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`duration`") && err.contains("ts = 1e-300 s"),
        "{err}"
    );
    assert!(!err.contains("0000000000"), "{err}");
}

/// An empty CSV reference is named as such: no "line 0", which no file has.
#[test]
fn an_empty_csv_reference_is_named_empty() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("ref.csv"), "").expect("write");
    let scenario = format!("{BASE}[reference]\nkind = \"csv\"\npath = \"ref.csv\"\n");
    std::fs::write(dir.path().join("s.toml"), scenario).expect("write");
    let out = usm(&["check", "s.toml"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`reference.path`") && err.contains("empty"),
        "{err}"
    );
    assert!(!err.contains("line 0"), "{err}");
}

/// `--set` of a number beyond the largest f64 says so, instead of taking it as the text
/// "1e400" and then expecting a number.
#[test]
fn a_set_number_out_of_range_is_named_so() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), BASE).expect("write");
    let out = usm(
        &["check", "s.toml", "--set", "controller.ismc-nn.k1=1e400"],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("controller.ismc-nn.k1") && err.contains("1e400"),
        "{err}"
    );
    assert!(err.contains("largest"), "{err}");
    assert!(!err.contains("the text"), "{err}");
}

// ---- a list where a table goes ----

/// Every key that takes a table refuses an empty list (serde's derive took `[]` as the table
/// with its defaults: `composite = []` turned the composite law on, `plant = []` replaced the
/// plant's parameters): through `--set`, with exit 2 and the key named, and in a TOML and a
/// JSON file, at the list's line and column. An empty list where a list goes stays accepted.
#[test]
fn an_empty_list_is_not_a_table() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), MINIMAL_SCENARIO).expect("write");
    for key in [
        "plant",
        "sensor",
        "sensor.faults",
        "actuator",
        "actuator.faults",
        "controller.ismc-nn.composite",
        "sim",
        "trace",
        "metrics",
        "sweep",
    ] {
        let out = usm(
            &["check", "s.toml", "--set", &format!("{key}=[]")],
            dir.path(),
        );
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{key}: {err}");
        assert!(
            err.contains(&format!("`{key}`: found a list, expected a table")),
            "{key}: {err}"
        );
    }
    // lists of tables may be empty
    for set in ["sensor.faults.stuck=[]", "actuator.faults.dead=[]"] {
        let out = usm(&["check", "s.toml", "--set", set], dir.path());
        assert_eq!(out.status.code(), Some(0), "{set}: {}", text(&out.stderr));
    }

    let toml = MINIMAL_SCENARIO.replace("gamma = 0.1\n", "gamma = 0.1\ncomposite = []\n");
    let (line, column) = position(&toml, "[]");
    let (code, err) = check("c.toml", &toml);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "c.toml:{line}:{column}: `controller.ismc-nn.composite`: found a list, expected a table"
        )),
        "{err}"
    );

    let json = r#"{
  "duration": 0.01,
  "sensor": [],
  "controller": {
    "kind": "ismc-nn",
    "ismc-nn": { "k1": 10.0, "k2": 2000.0, "xi1": 800.0, "xi2": 700.0,
                 "l": [100.0, 200.0, 200.0], "gamma": 0.1 }
  }
}"#;
    // serde_json's column is that of the last character it read before the error, here the
    // one before the list
    let (line, column) = position(json, "[]");
    let (code, err) = check("s.json", json);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "s.json:{line}:{}: `sensor`: found a list, expected a table",
            column - 1
        )),
        "{err}"
    );
    // JSON's null is no table either, except for the optional `sweep`, where it is none
    let (code, err) = check(
        "n.json",
        &json.replace(r#""sensor": []"#, r#""sweep": null"#),
    );
    assert_eq!(code, Some(0), "{err}");
}
