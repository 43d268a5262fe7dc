//! `usm-cli` reading its inputs: size limits on scenario and CSV files, unknown keys under
//! every tagged section, error messages that name the key and speak of numbers and lists,
//! `--set` on JSON scenarios, and CSV references relative to the scenario's folder.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_usm-cli");

fn usm(args: &[&str], dir: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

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
    let limit = usm_cli::parse::MAX_SCENARIO_BYTES as usize;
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

/// A CSV reference that never ends (`/dev/zero`) or is over 256 MiB is an error at
/// `reference.path` with exit 2 that gives the limit, and nothing is simulated.
#[test]
fn csv_references_over_the_limit_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let big = dir.path().join("big.csv");
    let file = std::fs::File::create(&big).expect("create");
    // a sparse file one byte over the limit
    file.set_len(usm_plant::MAX_CSV_BYTES + 1).expect("set_len");
    drop(file);
    for path in ["/dev/zero", "big.csv"] {
        let scenario = format!("{BASE}[reference]\nkind = \"csv\"\npath = \"{path}\"\n");
        std::fs::write(dir.path().join("s.toml"), scenario).expect("write");
        let out = usm(&["run", "s.toml", "--no-trace"], dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{path}: {err}");
        assert!(
            err.contains("reference.path") && err.contains("256 MiB"),
            "{path}: {err}"
        );
        assert!(out.stdout.is_empty(), "{path}: nothing ran");
    }
}
