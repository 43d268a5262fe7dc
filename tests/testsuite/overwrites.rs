//! No command overwrites a file it reads: the scenario, its CSV reference, a trace, a shard,
//! named directly or through a symbolic link. Each is refused as bad input (exit status 2)
//! before anything is written, and the input keeps its bytes.

use std::path::Path;

use crate::support::{MINIMAL_SCENARIO, text, usm};

/// A CSV reference: rest, then a small move.
const REFERENCE: &str = "time,position\n0,0\n0.004,0\n0.008,0.001\n0.01,0.001\n";

/// A scenario `s.toml` in `dir` whose reference is the CSV file at `reference` (relative to
/// `dir`, created with its folder), with a PID so that `compare` runs two controllers.
fn scenario_with_reference(dir: &Path, reference: &str) {
    let path = dir.join(reference);
    std::fs::create_dir_all(path.parent().expect("a folder")).expect("mkdir");
    std::fs::write(&path, REFERENCE).expect("write the reference");
    std::fs::write(
        dir.join("s.toml"),
        format!(
            "{MINIMAL_SCENARIO}[controller.pid]\npreset = \"paper\"\n\
             [reference]\nkind = \"csv\"\npath = \"{reference}\"\n"
        ),
    )
    .expect("write the scenario");
}

/// `args` run in `dir` is refused with exit 2 for overwriting `input`, which keeps its bytes.
fn refused(args: &[&str], dir: &Path, input: &str, said: &str) {
    let before = std::fs::read(dir.join(input)).expect("the input");
    let out = usm(args, dir);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains("would overwrite"), "{args:?}: {err}");
    assert!(err.contains(said), "{args:?}: {err}");
    assert_eq!(
        std::fs::read(dir.join(input)).expect("the input"),
        before,
        "{args:?} changed {input}"
    );
}

#[cfg(unix)]
fn link(target: &str, name: &str, dir: &Path) {
    std::os::unix::fs::symlink(target, dir.join(name)).expect("symlink");
}

#[test]
fn sweep_refuses_its_csv_reference_as_its_csv_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    scenario_with_reference(dir.path(), "ref.csv");
    let sweep = [
        "sweep",
        "s.toml",
        "--samples",
        "2",
        "--vary",
        "plant.b0=uniform(-5%, 5%)",
    ];
    let with = |extra: &[&'static str]| [&sweep[..], extra].concat();
    let said = "the scenario's CSV reference (`reference.path`)";
    refused(&with(&["--csv", "ref.csv"]), dir.path(), "ref.csv", said);
    link("ref.csv", "link.csv", dir.path());
    refused(&with(&["--csv", "link.csv"]), dir.path(), "ref.csv", said);
    // and a figure of --plot named as the reference
    scenario_with_reference(dir.path(), "figs/s-sweep-e_ss.svg");
    refused(
        &with(&["--plot", "figs"]),
        dir.path(),
        "figs/s-sweep-e_ss.svg",
        said,
    );
    // the scenario itself, through a link
    link("s.toml", "s-link.csv", dir.path());
    refused(
        &with(&["--csv", "s-link.csv"]),
        dir.path(),
        "s.toml",
        "the scenario file",
    );
}

#[test]
fn run_and_compare_refuse_the_csv_reference_as_a_trace_or_figure() {
    let dir = tempfile::tempdir().expect("temp dir");
    let said = "the scenario's CSV reference (`reference.path`)";
    scenario_with_reference(dir.path(), "ref.csv");
    link("ref.csv", "link.csv", dir.path());
    refused(
        &["run", "s.toml", "--csv", "link.csv"],
        dir.path(),
        "ref.csv",
        said,
    );
    refused(
        &["run", "s.toml", "-o", "link.csv"],
        dir.path(),
        "ref.csv",
        said,
    );
    // compare writes DIR/<name>-<controller>.csv and .mcap
    scenario_with_reference(dir.path(), "out/s-pid.csv");
    refused(
        &["compare", "s.toml", "--csv", "out"],
        dir.path(),
        "out/s-pid.csv",
        said,
    );
    scenario_with_reference(dir.path(), "out/s-ismc-nn.mcap");
    refused(
        &["compare", "s.toml", "-o", "out"],
        dir.path(),
        "out/s-ismc-nn.mcap",
        said,
    );
    // figures: run --plot writes DIR/<stem>-error.svg among others
    scenario_with_reference(dir.path(), "figs/s-error.svg");
    refused(
        &["run", "s.toml", "--no-trace", "--plot", "figs"],
        dir.path(),
        "figs/s-error.svg",
        said,
    );
}

#[test]
fn merge_refuses_a_shard_as_its_output_through_a_link() {
    let dir = tempfile::tempdir().expect("temp dir");
    scenario_with_reference(dir.path(), "ref.csv");
    for k in ["0/2", "1/2"] {
        let name = format!("part{}.csv", &k[..1]);
        let args = [
            "sweep",
            "s.toml",
            "--samples",
            "2",
            "--shard",
            k,
            "--csv",
            &name,
        ];
        let out = usm(&args, dir.path());
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    }
    link("part1.csv", "out.csv", dir.path());
    refused(
        &["merge", "part0.csv", "part1.csv", "-o", "out.csv"],
        dir.path(),
        "part1.csv",
        "one of the shard files",
    );
}
