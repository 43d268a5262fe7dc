//! `--set` on elements of lists (`disturbance.terms[1].std`, `controller.ismc-nn.l[0]`), in
//! TOML and JSON scenarios: `check` shows the change, and an index past the end, an index on
//! something that is not a list or a malformed index is refused with exit status 2.

use std::path::Path;

use crate::support::{configs, json_stdout, text, usm};

/// `check --json` of `file` (in `dir`) with `sets`: the resolved scenario.
fn resolved(dir: &Path, file: &str, sets: &[&str]) -> serde_json::Value {
    let mut args = vec!["check", file, "--json"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let out = usm(&args, dir);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{file} {sets:?}: {}",
        text(&out.stderr)
    );
    json_stdout(&out)
}

/// The shipped scenario `name` written into `dir` as TOML and, converted here, as JSON.
fn both_formats(dir: &Path, name: &str) -> [String; 2] {
    let text = std::fs::read_to_string(configs().join(format!("{name}.toml"))).expect("read");
    let doc: serde_json::Value = toml::from_str(&text).expect("TOML");
    std::fs::write(dir.join(format!("{name}.toml")), &text).expect("write");
    std::fs::write(
        dir.join(format!("{name}.json")),
        serde_json::to_string_pretty(&doc).expect("JSON"),
    )
    .expect("write");
    [format!("{name}.toml"), format!("{name}.json")]
}

#[test]
fn an_element_of_a_list_is_set_and_the_rest_kept() {
    let dir = tempfile::tempdir().expect("temp dir");
    for file in both_formats(dir.path(), "realistic") {
        let before = resolved(dir.path(), &file, &[]);
        let after = resolved(dir.path(), &file, &["disturbance.terms[1].std=0.5"]);
        assert_eq!(before["disturbance"]["terms"][1]["std"], 20.0, "{file}");
        assert_eq!(after["disturbance"]["terms"][1]["std"], 0.5, "{file}");
        // only that value changed
        let mut expected = before.clone();
        expected["disturbance"]["terms"][1]["std"] = serde_json::json!(0.5);
        assert_eq!(after, expected, "{file}");
    }
    for file in both_formats(dir.path(), "paper") {
        let after = resolved(
            dir.path(),
            &file,
            &[
                "controller.ismc-nn.l[0]=50",
                "controller.ismc-nn.w0[2]=0.25",
            ],
        );
        let c = &after["controller"]["ismc-nn"];
        assert_eq!(c["l"], serde_json::json!([50.0, 200.0, 200.0]), "{file}");
        assert_eq!(c["w0"], serde_json::json!([0.0, 0.0, 0.25]), "{file}");
        // after a whole list is set, its elements are there to set
        let after = resolved(
            dir.path(),
            &file,
            &[
                "controller.ismc-nn.l=[1.0, 2.0, 3.0, 4.0]",
                "controller.ismc-nn.l[3]=40",
                "controller.ismc-nn.w0=[0, 0, 0, 0]",
                "controller.ismc-nn.lambda=[0, 0, 0, 0]",
            ],
        );
        assert_eq!(
            after["controller"]["ismc-nn"]["l"],
            serde_json::json!([1.0, 2.0, 3.0, 40.0]),
            "{file}"
        );
    }
    // check in TOML shows the change
    let out = usm(
        &[
            "check",
            "realistic.toml",
            "--set",
            "disturbance.terms[1].std=0.5",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let shown: toml::Table = toml::from_str(&text(&out.stdout)).expect("TOML");
    assert_eq!(
        shown["disturbance"]["terms"][1]["std"].as_float(),
        Some(0.5)
    );
}

fn refused(dir: &Path, file: &str, set: &str, words: &[&str]) {
    let out = usm(&["check", file, "--set", set], dir);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{file} {set}: {err}");
    assert!(out.stdout.is_empty(), "{file} {set}");
    for w in words {
        assert!(err.contains(w), "{file} {set}: {w:?} not in {err}");
    }
}

#[test]
fn bad_indexes_are_refused_with_the_key_and_the_length() {
    let dir = tempfile::tempdir().expect("temp dir");
    for file in both_formats(dir.path(), "realistic") {
        refused(
            dir.path(),
            &file,
            "disturbance.terms[2].std=1",
            &[
                "`disturbance.terms`",
                "2 elements, [0] to [1]",
                "no element [2]",
            ],
        );
        refused(
            dir.path(),
            &file,
            "disturbance.terms[0].amplitude[1]=1",
            &["`disturbance.terms[0].amplitude`", "a number, not a list"],
        );
        refused(
            dir.path(),
            &file,
            "disturbance.kind[0]=1",
            &["`disturbance.kind`", "a text, not a list"],
        );
        refused(
            dir.path(),
            &file,
            "reference.terms[0].std=1",
            &[
                "`reference.terms`",
                "no list here",
                "--set reference.terms=[...]",
            ],
        );
        refused(
            dir.path(),
            &file,
            "disturbance.terms[x].std=1",
            &["--set", "terms[x]", "index from 0 in brackets"],
        );
        refused(
            dir.path(),
            &file,
            "disturbance.terms[1.std=1",
            &["terms[1", "index from 0 in brackets"],
        );
    }
}
