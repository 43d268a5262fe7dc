//! The scenario's JSON Schema (`usm-cli schema`, `configs/scenario.schema.json`) and the
//! reference printed from it (`usm-cli describe`, `usm-cli check`).
//!
//! The tagged sections are read by hand-written readers (`usm_plant::serde_tagged`), and their
//! schema is written beside them: these tests hold the two to the same answers, on every
//! shipped config and on a set of valid and invalid sections.

use std::path::PathBuf;

use serde_json::Value;

use crate::support::{MINIMAL_SCENARIO, all_docs, root, text, usm};

fn schema() -> Value {
    let out = usm(&["schema"], &root());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("`usm-cli schema` prints JSON")
}

fn validator() -> jsonschema::Validator {
    jsonschema::validator_for(&schema()).expect("the schema compiles")
}

/// The shipped configs, `configs/*.toml`.
fn configs() -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("configs"))
        .expect("configs/ is readable")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 6, "configs/ holds the shipped scenarios");
    paths
}

fn toml_value(contents: &str) -> Value {
    toml::from_str(contents).expect("valid TOML")
}

/// A minimal valid scenario (0.01 s, ISMC-NN with three nodes).
const BASE: &str = MINIMAL_SCENARIO;

/// `check` on `contents` in a fresh folder: (exit status, stdout, stderr).
fn check(contents: &str, json: bool) -> (Option<i32>, String, String) {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("s.toml"), contents).expect("write");
    let mut args = vec!["check", "s.toml"];
    if json {
        args.push("--json");
    }
    let out = usm(&args, dir.path());
    (out.status.code(), text(&out.stdout), text(&out.stderr))
}

// ---- the schema and its committed copy ----

/// `configs/scenario.schema.json` is what `usm-cli schema` prints; it is a valid draft-07
/// schema.
#[test]
fn the_committed_schema_is_current() {
    let committed = std::fs::read_to_string(root().join("configs/scenario.schema.json"))
        .expect("configs/scenario.schema.json is committed");
    let out = usm(&["schema"], &root());
    assert_eq!(out.status.code(), Some(0));
    assert!(
        committed == text(&out.stdout),
        "configs/scenario.schema.json is out of date: regenerate it with\n  \
         cargo run -p usm-cli -- schema > configs/scenario.schema.json"
    );
    let schema: Value = serde_json::from_str(&committed).expect("JSON");
    assert_eq!(schema["$schema"], "http://json-schema.org/draft-07/schema#");
    assert!(
        jsonschema::meta::is_valid(&schema),
        "a valid draft-07 schema"
    );
}

/// Every shipped config names the schema on its first line, in Taplo's directive, and
/// validates against it.
#[test]
fn every_shipped_config_names_and_meets_the_schema() {
    let validator = validator();
    for path in configs() {
        let contents = std::fs::read_to_string(&path).expect("readable");
        assert_eq!(
            contents.lines().next(),
            Some("#:schema ./scenario.schema.json"),
            "{}: the first line names the schema",
            path.display()
        );
        let value = toml_value(&contents);
        let errors: Vec<String> = validator
            .iter_errors(&value)
            .map(|e| format!("{}: {e}", e.instance_path()))
            .collect();
        assert!(errors.is_empty(), "{}: {errors:?}", path.display());
    }
}

/// Every field of every settings table has a description, and so does every variant of a
/// tagged section: the doc comments reached the schema.
#[test]
fn every_field_is_described() {
    fn walk(schema: &Value, at: &str, missing: &mut Vec<String>) {
        match schema {
            Value::Object(map) => {
                let has_text = |v: &Value| {
                    v.get("description")
                        .and_then(Value::as_str)
                        .is_some_and(|d| !d.trim().is_empty())
                };
                if let Some(Value::Object(properties)) = map.get("properties") {
                    // a name with settings (`{ estimated = { ... } }`): the variant's own
                    // description is its key's
                    let variant = properties.len() == 1 && has_text(schema);
                    for (key, field) in properties {
                        let described = variant || has_text(field);
                        if !described {
                            missing.push(format!("{at}.{key}"));
                        }
                    }
                }
                for (key, value) in map {
                    walk(value, &format!("{at}/{key}"), missing);
                }
            }
            Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    walk(item, &format!("{at}[{i}]"), missing);
                }
            }
            _ => {}
        }
    }
    let mut missing = Vec::new();
    walk(&schema(), "", &mut missing);
    assert!(
        missing.is_empty(),
        "fields without a description: {missing:?}"
    );
}

// ---- the schema and the readers agree ----

/// Sections the readers accept, each added to a valid scenario: the schema accepts them too.
const VALID: &[(&str, &str)] = &[
    ("no friction", "[plant.friction]\nmodel = \"none\"\n"),
    (
        "karnopp with its band",
        "[plant.friction]\nmodel = \"karnopp\"\nalpha0 = 2.0\nalpha1 = 2.2\nalpha2 = 1.0\nv_stick = 0.002\n",
    ),
    (
        "lugre, defaults, with the adaptive integrator its stiffness needs",
        "[plant.friction]\nmodel = \"lugre\"\n[sim]\nintegrator = \"dopri\"\n",
    ),
    (
        "a sum of disturbances",
        "[disturbance]\nkind = \"sum\"\n[[disturbance.terms]]\nkind = \"noise\"\nstd = 1.0\nbandwidth = 50.0\n[[disturbance.terms]]\nkind = \"none\"\n",
    ),
    (
        "a point-to-point move",
        "[reference]\nkind = \"point-to-point\"\ntarget = 2.0\nv_max = 4.0\n",
    ),
    (
        "an estimated velocity",
        "[controller.ismc-nn.velocity.estimated]\ncutoff_hz = 300.0\n",
    ),
    (
        "a measured velocity",
        "[controller.pid]\nkp = 1.0\nki = 1.0\nkd = 0.0\nderivative_setpoint_weight = 1.0\nvelocity = \"measured\"\n",
    ),
    (
        "a PID preset with a gain of its own",
        "[controller.pid]\npreset = \"paper\"\nkp = 100.0\n",
    ),
    (
        "an ISMC-NN preset beside the gains it would fill",
        "[controller.ismc-nn]\npreset = \"paper\"\n",
    ),
];

/// Sections the readers refuse (unknown key, wrong type, unknown tag, ...): the schema
/// refuses them too.
const INVALID: &[(&str, &str)] = &[
    (
        "unknown key under a variant",
        "[plant.friction]\nmodel = \"karnopp\"\nv_stik = 0.002\n",
    ),
    (
        "wrong type under a variant",
        "[plant.friction]\nmodel = \"stribeck\"\nalpha0 = \"large\"\n",
    ),
    ("unknown tag", "[plant.friction]\nmodel = \"coulomb\"\n"),
    ("missing tag", "[plant.friction]\nalpha0 = 1.0\n"),
    (
        "a key under a variant without settings",
        "[plant.friction]\nmodel = \"none\"\nalpha0 = 1.0\n",
    ),
    (
        "a key of another variant",
        "[reference]\nkind = \"sine\"\ntarget = 1.0\n",
    ),
    ("unknown reference kind", "[reference]\nkind = \"square\"\n"),
    (
        "unknown kind inside a sum",
        "[disturbance]\nkind = \"sum\"\n[[disturbance.terms]]\nkind = \"ramp\"\n",
    ),
    (
        "a required key missing under a variant",
        "[disturbance]\nkind = \"noise\"\nstd = 1.0\n",
    ),
    (
        "unknown key in the velocity estimator",
        "[controller.ismc-nn.velocity.estimated]\ncutoff = 300.0\n",
    ),
    (
        "unknown velocity source",
        "[controller.pid]\nkp = 1.0\nki = 1.0\nkd = 0.0\nderivative_setpoint_weight = 1.0\nvelocity = \"guessed\"\n",
    ),
    (
        "a PID without its required gains",
        "[controller.pid]\nkp = 1.0\n",
    ),
    ("an unknown preset", "[controller.pid]\npreset = \"fast\"\n"),
    (
        "Karnopp without its friction levels",
        "[plant.friction]\nmodel = \"karnopp\"\nv_stick = 0.002\n",
    ),
    ("unknown top-level key", "durations = 2.0\n"),
    ("unknown compression", "[trace]\ncompression = \"gzip\"\n"),
    ("a whole number below 0", "seed = -1\n"),
    ("unknown integrator", "[sim]\nintegrator = \"euler\"\n"),
    (
        "per-node rates not a list",
        "[controller.ismc-nn]\nl = 5.0\n",
    ),
    ("unknown controller kind", "[controller]\nkind = \"lqr\"\n"),
];

/// `extra` merged into [`BASE`]: its tables replace or extend BASE's.
fn scenario_with(extra: &str) -> String {
    let mut base: toml::Table = toml::from_str(BASE).expect("BASE");
    let extra: toml::Table = toml::from_str(extra).expect("valid TOML");
    fn merge(into: &mut toml::Table, from: toml::Table) {
        for (key, value) in from {
            match (into.get_mut(&key), value) {
                (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
                (_, value) => {
                    into.insert(key, value);
                }
            }
        }
    }
    merge(&mut base, extra);
    toml::to_string(&base).expect("TOML")
}

#[test]
fn the_schema_accepts_what_the_readers_accept() {
    let validator = validator();
    for (what, extra) in VALID {
        let contents = scenario_with(extra);
        let (code, _, stderr) = check(&contents, false);
        assert_eq!(
            code,
            Some(0),
            "{what}: the reader accepts it: {stderr}\n{contents}"
        );
        let errors: Vec<String> = validator
            .iter_errors(&toml_value(&contents))
            .map(|e| format!("{}: {e}", e.instance_path()))
            .collect();
        assert!(
            errors.is_empty(),
            "{what}: the schema accepts it: {errors:?}"
        );
    }
}

#[test]
fn the_schema_refuses_what_the_readers_refuse() {
    let validator = validator();
    for (what, extra) in INVALID {
        let contents = scenario_with(extra);
        let (code, _, stderr) = check(&contents, false);
        assert_eq!(code, Some(2), "{what}: the reader refuses it\n{contents}");
        assert!(stderr.contains("error:"), "{what}: {stderr}");
        assert!(
            !validator.is_valid(&toml_value(&contents)),
            "{what}: the schema refuses it\n{contents}"
        );
    }
}

// ---- describe ----

/// `describe` with its path: (exit status, stdout, stderr).
fn describe(path: &[&str]) -> (Option<i32>, String, String) {
    let mut args = vec!["describe"];
    args.extend_from_slice(path);
    let out = usm(&args, &root());
    (out.status.code(), text(&out.stdout), text(&out.stderr))
}

/// The row of `key` in a `describe` table, split into its columns.
fn row<'a>(table: &'a str, key: &str) -> Vec<&'a str> {
    let line = table
        .lines()
        .find(|l| l.split_whitespace().next() == Some(key))
        .unwrap_or_else(|| panic!("a row for `{key}` in\n{table}"));
    line.split("  ")
        .map(str::trim)
        .filter(|c| !c.is_empty())
        .collect()
}

/// With no path: the top-level sections and keys, each with its meaning.
#[test]
fn describe_lists_the_sections() {
    let (code, out, _) = describe(&[]);
    assert_eq!(code, Some(0));
    for key in [
        "name",
        "duration",
        "seed",
        "plant",
        "disturbance",
        "reference",
        "sensor",
        "actuator",
        "controller",
        "sim",
        "trace",
        "metrics",
    ] {
        row(&out, key);
    }
    assert_eq!(
        row(&out, "duration")[..4],
        ["duration", "number", "s", "required"]
    );
}

/// A variant: every field of Karnopp's settings with type, unit and default: the levels of
/// eq. (2) are required (a stage's own, no silent default), the rates are the paper's, the
/// stick band's as KarnoppParams documents them.
#[test]
fn describe_a_friction_model() {
    let (code, out, stderr) = describe(&["plant.friction.karnopp"]);
    assert_eq!(code, Some(0), "{stderr}");
    let expected = [
        ("alpha0", "mm/s^2", "required"),
        ("alpha1", "mm/s^2", "required"),
        ("alpha2", "mm/s^2", "required"),
        ("beta1", "s/mm", "20.0"),
        ("beta2", "s/mm", "1.5"),
        ("v_stick", "mm/s", "0.001"),
        ("stick_rate", "1/s", "10000.0"),
    ];
    for (key, unit, default) in expected {
        let columns = row(&out, key);
        assert_eq!(columns[..4], [key, "number", unit, default], "{out}");
        assert!(
            columns.len() == 5 && !columns[4].is_empty(),
            "a meaning: {out}"
        );
    }
    assert_eq!(
        row(&out, "model")[..4],
        ["model", "\"karnopp\"", "-", "required"]
    );
    // the section itself lists its variants
    let (code, out, _) = describe(&["plant.friction"]);
    assert_eq!(code, Some(0));
    assert!(out.contains("chosen by `model`"), "{out}");
    for name in ["none", "stribeck", "karnopp", "lugre"] {
        row(&out, name);
    }
}

#[test]
fn describe_a_reference_and_a_controller() {
    let (code, out, _) = describe(&["reference.point-to-point"]);
    assert_eq!(code, Some(0));
    for (key, unit, default) in [
        ("start", "mm", "0.0"),
        ("target", "mm", "1.0"),
        ("t_start", "s", "0.0"),
        ("v_max", "mm/s", "5.0"),
        ("a_max", "mm/s^2", "100.0"),
        ("j_max", "mm/s^3", "10000.0"),
        ("ramp_in", "s", "0.0"),
    ] {
        assert_eq!(row(&out, key)[..4], [key, "number", unit, default], "{out}");
    }
    let (code, out, _) = describe(&["controller.ismc-nn"]);
    assert_eq!(code, Some(0));
    for (key, unit) in [
        ("k1", "dimensionless"),
        ("k2", "1/s"),
        ("xi1", "1/s"),
        ("xi2", "1/s"),
    ] {
        assert_eq!(
            row(&out, key)[..4],
            [key, "number", unit, "required unless preset"],
            "{out}"
        );
    }
    assert_eq!(
        row(&out, "preset")[..4],
        ["preset", "\"paper\"", "-", "unset"]
    );
    assert_eq!(row(&out, "ts")[2..4], ["s", "0.0001"]);
    assert_eq!(row(&out, "km_max")[3], "unset");
    assert_eq!(row(&out, "lambda")[1], "list of 1 to 8 numbers");
    let (code, out, _) = describe(&["controller.pid"]);
    assert_eq!(code, Some(0));
    for (key, unit) in [
        ("kp", "V/mm"),
        ("ki", "V/(mm s)"),
        ("kd", "V s/mm"),
        ("derivative_setpoint_weight", "dimensionless"),
    ] {
        assert_eq!(
            row(&out, key)[..4],
            [key, "number", unit, "required unless preset"],
            "{out}"
        );
    }
    assert_eq!(
        row(&out, "preset")[..4],
        ["preset", "\"paper\"", "-", "unset"]
    );
    // a single key says whether the table it is in requires it
    let (code, out, _) = describe(&["controller.pid.kd"]);
    assert_eq!(code, Some(0));
    assert!(
        out.contains("unit: V s/mm") && out.contains("default: required unless preset"),
        "{out}"
    );
    let (code, out, _) = describe(&["duration"]);
    assert_eq!(code, Some(0));
    assert!(out.contains("default: required"), "{out}");
}

/// An unknown path: exit 2, naming the part that is unknown and what exists at that level.
#[test]
fn describe_an_unknown_path() {
    let (code, out, stderr) = describe(&["plant.friction.coulomb"]);
    assert_eq!(code, Some(2));
    assert!(out.is_empty());
    assert!(stderr.contains("`coulomb`"), "{stderr}");
    assert!(
        stderr.contains("expected one of: none, stribeck, karnopp, lugre"),
        "{stderr}"
    );
    let (code, _, stderr) = describe(&["sensors"]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("sensor") && stderr.contains("the top level"),
        "{stderr}"
    );
    let (code, _, stderr) = describe(&["duration.x"]);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("has nothing under it"), "{stderr}");
}

// ---- check ----

/// `check` prints every setting with its unit, and every optional one left unset as a
/// comment; what it prints reads back as the same scenario.
#[test]
fn check_prints_units_and_unset_settings() {
    let contents = scenario_with(
        "[controller.pid]\nkp = 2.0\nki = 1.0\nkd = 0.0\nderivative_setpoint_weight = 1.0\n",
    );
    let (code, out, stderr) = check(&contents, false);
    assert_eq!(code, Some(0), "{stderr}");
    for line in [
        "duration = 0.01  # s",
        "ts = 0.0001  # s",
        "kp = 2.0  # V/mm",
        "b0 = 4940.0  # mm/s^2 per V",
        "# derivative_cutoff_hz = (unset: the measured velocity as it is)",
        "# integral_limit = (unset: no bound)",
        "# km_max = (unset: eq. (21) only ever grows, so a real loop wants a bound)",
    ] {
        assert!(out.lines().any(|l| l == line), "`{line}` in\n{out}");
    }
    // a preset is resolved while the file is read: the printed scenario never holds the key
    assert!(!out.contains("preset"), "{out}");
    // the comments are TOML comments: the output reads back, and prints the same again
    let (code, again, stderr) = check(&out, false);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(again, out);
    // --json stays plain JSON, without comments
    let (code, json, _) = check(&contents, true);
    assert_eq!(code, Some(0));
    let value: Value = serde_json::from_str(&json).expect("plain JSON");
    assert_eq!(value["controller"]["pid"]["kp"], 2.0);
}

/// Every `usm-cli describe ...` the documentation points at (the README and docs/, whose
/// scenarios page has a table of the sections) describes something.
#[test]
fn the_documented_describes_exist() {
    let docs = all_docs();
    let mut paths: Vec<&str> = docs
        .split("`usm-cli describe")
        .skip(1)
        .filter_map(|rest| rest.split('`').next())
        .map(str::trim)
        .filter(|p| !p.chars().any(|c| c.is_uppercase()))
        .collect();
    paths.sort();
    paths.dedup();
    assert!(
        paths.len() >= 10,
        "docs/scenarios.md's section table points at describe: {paths:?}"
    );
    for path in paths {
        let args: Vec<&str> = path.split_whitespace().collect();
        let (code, out, stderr) = describe(&args);
        assert_eq!(code, Some(0), "usm-cli describe {path}: {stderr}");
        assert!(!out.is_empty());
    }
}

/// A list of tables is described by its entries' fields; a name with settings by its
/// settings.
#[test]
fn describe_lists_and_named_settings() {
    let (code, out, _) = describe(&["reference.multi-sine.components"]);
    assert_eq!(code, Some(0));
    assert_eq!(
        row(&out, "amplitude")[..4],
        ["amplitude", "number", "mm", "required"]
    );
    assert_eq!(row(&out, "phase")[..4], ["phase", "number", "rad", "0.0"]);
    let (code, out, _) = describe(&["disturbance.sum.terms.noise"]);
    assert_eq!(code, Some(0));
    assert_eq!(
        row(&out, "std")[..4],
        ["std", "number", "mm/s^2", "required"]
    );
    let (code, out, _) = describe(&["controller.pid.velocity.estimated"]);
    assert_eq!(code, Some(0));
    assert_eq!(
        row(&out, "cutoff_hz")[..4],
        ["cutoff_hz", "number", "Hz", "required"]
    );
    let (code, _, stderr) = describe(&["controller.pid.velocity.guessed"]);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("expected one of: estimated"), "{stderr}");
}

/// Every number a scenario sets states its unit (or that it has none: "dimensionless"), in
/// words `describe` and `check` find; the one exception is Dormand-Prince's absolute tolerance,
/// which applies to every state in its own unit.
#[test]
fn every_number_has_a_unit() {
    fn walk(schema: &Value, at: &str, missing: &mut Vec<String>) {
        let Some(map) = schema.as_object() else {
            if let Some(items) = schema.as_array() {
                for item in items {
                    walk(item, at, missing);
                }
            }
            return;
        };
        if let Some(Value::Object(properties)) = map.get("properties") {
            for (key, field) in properties {
                let types = field.get("type").cloned().unwrap_or(Value::Null);
                let item_types = field.pointer("/items/type").cloned().unwrap_or(Value::Null);
                let is_number = |t: &Value| match t {
                    Value::String(s) => s == "number",
                    Value::Array(a) => a.iter().any(|t| t == "number"),
                    _ => false,
                };
                let description = field
                    .get("description")
                    .and_then(Value::as_str)
                    .unwrap_or("");
                if (is_number(&types) || is_number(&item_types))
                    && key != "atol"
                    && usm_scenario::describe::unit(description).is_none()
                {
                    missing.push(format!("{at}.{key}: {description}"));
                }
            }
        }
        for (key, value) in map {
            walk(value, &format!("{at}/{key}"), missing);
        }
    }
    let mut missing = Vec::new();
    walk(&schema(), "", &mut missing);
    assert!(missing.is_empty(), "numbers without a unit: {missing:#?}");
}

// ---- presets: the schema and the readers agree ----

/// A scenario whose only controller section is `section` (`kind` names its controller).
fn preset_scenario(kind: &str, section: &str) -> String {
    let table = if kind == "pid" { "pid" } else { "ismc-nn" };
    format!("duration = 0.01\n[controller]\nkind = \"{kind}\"\n[controller.{table}]\n{section}")
}

/// A section with only `preset = "paper"` meets the schema and `check` reads it; one with
/// neither a preset nor a gain is refused by both, and the gains the reader names as missing
/// are those the schema requires unless a preset is given.
#[test]
fn the_schema_and_the_readers_agree_on_presets() {
    let validator = validator();
    let schema = schema();
    for (kind, table, gains, paper_key, paper_value) in [
        (
            "ismc-nn",
            "ismc-nn",
            &["k1", "k2", "xi1", "xi2", "l", "gamma"][..],
            "k2",
            2000.0,
        ),
        (
            "pid",
            "pid",
            &["kp", "ki", "kd", "derivative_setpoint_weight"][..],
            // ki = p^3 / b0 of the pole placement at p = 500 rad/s on eq. (26)
            "ki",
            500.0_f64.powi(3) / 4940.0,
        ),
    ] {
        // the preset alone
        let contents = preset_scenario(kind, "preset = \"paper\"\n");
        let (code, json, stderr) = check(&contents, true);
        assert_eq!(
            code,
            Some(0),
            "{kind}: check reads a preset alone: {stderr}"
        );
        let resolved: Value = serde_json::from_str(&json).expect("JSON");
        let value = resolved["controller"][table][paper_key]
            .as_f64()
            .expect("the preset's gain");
        assert!(
            (value - paper_value).abs() <= 1e-9 * paper_value,
            "{kind}: {paper_key} = {value}, expected {paper_value}"
        );
        let errors: Vec<String> = validator
            .iter_errors(&toml_value(&contents))
            .map(|e| format!("{}: {e}", e.instance_path()))
            .collect();
        assert!(
            errors.is_empty(),
            "{kind}: the schema accepts a preset alone: {errors:?}"
        );

        // neither a preset nor a gain: both refuse, and name the same keys
        let contents = preset_scenario(kind, "ts = 0.0001\n");
        let (code, _, stderr) = check(&contents, false);
        assert_eq!(code, Some(2), "{kind}: check refuses it: {stderr}");
        for gain in gains {
            assert!(
                stderr.contains(&format!("`{gain}`")),
                "{kind}: names `{gain}`: {stderr}"
            );
        }
        assert!(stderr.contains("preset = \"paper\""), "{kind}: {stderr}");
        assert!(
            !validator.is_valid(&toml_value(&contents)),
            "{kind}: the schema refuses a section with neither a preset nor a gain"
        );
        let section = &schema["definitions"]["ControllerSection"]["properties"][table];
        let alternatives: Vec<Vec<&str>> = section["anyOf"]
            .as_array()
            .expect("required unless preset")
            .iter()
            .map(|a| {
                a["required"]
                    .as_array()
                    .expect("a list of keys")
                    .iter()
                    .filter_map(Value::as_str)
                    .collect()
            })
            .collect();
        assert_eq!(alternatives, [vec!["preset"], gains.to_vec()], "{kind}");
        assert_eq!(
            section["properties"]["preset"]["enum"],
            serde_json::json!(["paper"]),
            "{kind}"
        );

        // one gain short of the list, without a preset: both refuse
        let all_but_last: String = gains[..gains.len() - 1]
            .iter()
            .map(|g| {
                if *g == "l" {
                    "l = [100.0, 200.0, 200.0]\n".to_owned()
                } else {
                    format!("{g} = 1.0\n")
                }
            })
            .collect();
        let contents = preset_scenario(kind, &all_but_last);
        let (code, _, stderr) = check(&contents, false);
        assert_eq!(code, Some(2), "{kind}: {stderr}");
        assert!(
            stderr.contains(&format!("`{}`", gains[gains.len() - 1])),
            "{stderr}"
        );
        assert!(!validator.is_valid(&toml_value(&contents)), "{kind}");
    }
}

/// Every key path of every shipped config, as `check --json` resolves it (list elements
/// `l[0]` and `terms[1].std` included), is a key path `--set` takes; `describe` takes each of
/// them too, and refuses what `--set` refuses with `--set`'s words.
#[test]
fn describe_takes_the_paths_set_takes() {
    fn paths(value: &Value, prefix: &str, out: &mut Vec<String>) {
        match value {
            Value::Object(map) => {
                for (k, v) in map {
                    let here = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    out.push(here.clone());
                    paths(v, &here, out);
                }
            }
            Value::Array(items) => {
                for (i, v) in items.iter().enumerate() {
                    let here = format!("{prefix}[{i}]");
                    out.push(here.clone());
                    paths(v, &here, out);
                }
            }
            _ => {}
        }
    }
    let mut all = Vec::new();
    for path in configs() {
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let out = usm(
            &["check", path.to_str().expect("utf-8"), "--json"],
            &root().join("configs"),
        );
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let json: Value = serde_json::from_slice(&out.stdout).expect("json");
        paths(&json, "", &mut all);
    }
    // a `[sweep.vary]` key is itself a key path (`"plant.a0"`), which no `--set` reaches
    all.retain(|p| !p.starts_with("sweep.vary."));
    all.sort();
    all.dedup();
    // the shipped configs reach into tagged sections, lists of tables and lists of numbers
    for probe in [
        "plant.friction.alpha0",
        "reference.path",
        "controller.ismc-nn.l[0]",
    ] {
        assert!(all.iter().any(|p| p == probe), "{probe} in {all:?}");
    }
    for path in &all {
        assert!(
            usm_scenario::describe::describe(path).is_ok(),
            "describe {path}: {:?}",
            usm_scenario::describe::describe(path)
        );
    }
    for bad in ["plant.", ".plant", "plant..b0", "plant.b0]"] {
        let set = format!("{bad}=1")
            .parse::<usm_scenario::parse::Override>()
            .expect_err("--set refuses it");
        let described = usm_scenario::describe::describe(bad).expect_err("describe refuses it");
        assert_eq!(described, format!("describe: {set}"), "{bad}");
    }
}

/// describe's type column says what each form of a key takes: `[sweep] controllers` is a
/// text or a list of texts (not "value"), and a whole number's least value is its setting's
/// (`samples` and `substeps` take 1 and more, `seed` 0 and more).
#[test]
fn describe_types_name_every_form_and_least_value() {
    let row = |section: &str, key: &str| -> String {
        let (code, out, stderr) = describe(&[section]);
        assert_eq!(code, Some(0), "{stderr}");
        out.lines()
            .find(|l| l.trim_start().starts_with(&format!("{key} ")))
            .unwrap_or_else(|| panic!("{key} in {out}"))
            .to_owned()
    };
    assert!(
        row("sweep", "controllers").contains("text | list of texts, optional"),
        "{}",
        row("sweep", "controllers")
    );
    assert!(row("sweep", "samples").contains("whole number >= 1"));
    assert!(row("sweep", "seed").contains("whole number >= 0"));
    assert!(row("sim", "substeps").contains("whole number >= 1"));
}
