//! Nothing moves: the outputs of the binary on every shipped config, byte for byte, against
//! those recorded in `tests/golden/outputs.txt`.
//!
//! Each case runs `usm-cli` in a scratch folder that holds a copy of `configs/` (so that every
//! path in a message is relative, the same on any machine) and a few bad inputs, and records
//! its exit status, its stdout and stderr (a text longer than [`INLINE_LIMIT`] bytes as its
//! SHA-256) and the SHA-256 of each file it writes (traces, figures, sweep tables). Cases run in
//! order, and a later one may read what an earlier one wrote (`fit --from`, `plot`, `merge`).
//!
//! The record is changed only on purpose: `USM_BLESS=1 cargo test --test testsuite golden`
//! rewrites it, and the commit that does so says why every changed line changed.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

use crate::support::{BIN, root, text};

/// Outputs up to this many bytes are kept as text, longer ones as their digest.
const INLINE_LIMIT: usize = 6000;

/// The shipped configs every command runs on (the `.toml` files of `configs/`).
fn shipped() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root().join("configs"))
        .expect("configs/")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .map(|n| n.trim_end_matches(".toml").to_owned())
        .collect();
    names.sort();
    names
}

/// The minimal scenario the bad inputs are made from.
const BASE: &str = "duration = 0.01
[plant.friction]
model = \"stribeck\"
[controller]
kind = \"ismc-nn\"
[controller.ismc-nn]
k1 = 10.0
k2 = 2000.0
xi1 = 800.0
xi2 = 700.0
l = [100.0, 200.0, 200.0]
gamma = 0.1
";

/// Bad scenarios: file name and contents (each run by `run` and `check`, some by `analyze`).
fn bad_files() -> Vec<(&'static str, String)> {
    let with = |from: &str, to: &str| BASE.replacen(from, to, 1);
    let plus = |tail: &str| format!("{BASE}{tail}");
    vec![
        ("syntax.toml", with("duration = 0.01", "duration = ")),
        ("type.toml", with("duration = 0.01", "duration = \"five\"")),
        ("unknown-top.toml", format!("durations = 1.0\n{BASE}")),
        (
            "unknown-key.toml",
            with("gamma = 0.1", "gamma = 0.1\nk3 = 1.0"),
        ),
        ("missing-duration.toml", with("duration = 0.01", "")),
        ("missing-k2.toml", with("k2 = 2000.0", "")),
        ("k1.toml", with("k1 = 10.0", "k1 = -1.0")),
        ("ts.toml", with("k1 = 10.0", "k1 = 10.0\nts = 0.0")),
        (
            "rate.toml",
            with("l = [100.0, 200.0, 200.0]", "l = [100.0, -1.0, 200.0]"),
        ),
        (
            "nodes.toml",
            with(
                "l = [100.0, 200.0, 200.0]",
                "l = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
            ),
        ),
        ("no-nodes.toml", with("l = [100.0, 200.0, 200.0]", "l = []")),
        (
            "w0-length.toml",
            with("gamma = 0.1", "gamma = 0.1\nw0 = [1.0, 2.0]"),
        ),
        ("duration.toml", with("duration = 0.01", "duration = -1.0")),
        (
            "duration-nan.toml",
            with("duration = 0.01", "duration = nan"),
        ),
        ("substeps.toml", plus("[sim]\nsubsteps = 0\n")),
        ("b0.toml", plus("[plant]\nb0 = 0.0\n")),
        (
            "model.toml",
            with("model = \"stribeck\"", "model = \"coulomb\""),
        ),
        (
            "beta1.toml",
            with(
                "model = \"stribeck\"",
                "model = \"stribeck\"\nbeta1 = -20.0",
            ),
        ),
        (
            "frequency.toml",
            plus("[reference]\nkind = \"sine\"\nfrequency = -1.0\n"),
        ),
        ("noise.toml", plus("[sensor]\nnoise_std = -1.0\n")),
        ("delay.toml", plus("[sensor]\ndelay = 100000000000\n")),
        (
            "analyse-delay.toml",
            plus("[sensor]\ndelay = 150\n[actuator]\ndelay = 60\n"),
        ),
        (
            "limits.toml",
            plus("[actuator]\nu_min = 1.0\nu_max = -1.0\n"),
        ),
        (
            "controller-limits.toml",
            with("gamma = 0.1", "gamma = 0.1\nu_min = 1.0\nu_max = -1.0"),
        ),
        (
            "cutoff.toml",
            with(
                "gamma = 0.1",
                "gamma = 0.1\nvelocity = { estimated = { cutoff_hz = 9000.0 } }",
            ),
        ),
        (
            "no-velocity.toml",
            plus("[sensor]\nmeasure_velocity = false\n"),
        ),
        ("kind.toml", with("kind = \"ismc-nn\"", "kind = \"lqr\"")),
        (
            "pid-missing.toml",
            with("kind = \"ismc-nn\"", "kind = \"pid\""),
        ),
        ("every.toml", plus("[trace]\nevery = 0\n")),
        (
            "level.toml",
            plus("[trace]\ncompression = \"none\"\nlevel = 3\n"),
        ),
        ("chunk.toml", plus("[trace]\nchunk_size = 10\n")),
        ("t-settle.toml", plus("[metrics]\nt_settle = -1.0\n")),
        ("band.toml", plus("[metrics]\nband = 0.0\n")),
        (
            "stiff.toml",
            with("model = \"stribeck\"", "model = \"lugre\"\nsigma0 = 1e9")
                + "[sim]\nsubsteps = 1\n",
        ),
        ("work.toml", plus("[sim]\nsubsteps = 4000000000\n")),
        ("samples.toml", with("duration = 0.01", "duration = 1e6")),
        (
            "h-min.toml",
            plus("[sim]\nintegrator = \"dopri\"\nh_min = 1e-12\n"),
        ),
        (
            "trace-size.toml",
            with("duration = 0.01", "duration = 20000.0"),
        ),
        (
            "csv-missing.toml",
            plus("[reference]\nkind = \"csv\"\npath = \"nowhere.csv\"\n"),
        ),
        (
            "kappa.toml",
            plus("[controller.ismc-nn.composite]\nkappa = -1.0\n"),
        ),
        (
            "composite-key.toml",
            plus("[controller.ismc-nn.composite]\nkapa = 1.0\n"),
        ),
        (
            "network-in-loop.toml",
            with("gamma = 0.1", "gamma = 0.1\nw0 = [1.0, 0.0, 0.0]"),
        ),
        ("positional.toml", plus("[plant]\nfriction = [1.0, 2.0]\n")),
        (
            "preset.toml",
            with("k1 = 10.0", "preset = \"nope\"\nk1 = 10.0"),
        ),
        (
            "stuck.toml",
            plus("[sensor.faults]\nstuck = [{ t0 = -1.0, duration = 0.1 }]\n"),
        ),
        ("json-syntax.json", "{\"duration\": }".to_owned()),
        (
            "json-key.json",
            r#"{"duration": 1.0, "seeds": 3, "controller": {"kind": "pid"}}"#.to_owned(),
        ),
        (
            "json-type.json",
            r#"{"duration": 1.0, "seed": "x", "controller": {"kind": "pid"}}"#.to_owned(),
        ),
        ("not-utf8.toml", "duration = \u{fffd}".to_owned()),
    ]
}

/// One invocation: a name, the arguments, and the files it writes (digested after it ran).
struct Case {
    name: String,
    args: Vec<String>,
    writes: Vec<String>,
}

fn case(name: impl Into<String>, args: &[&str], writes: &[&str]) -> Case {
    Case {
        name: name.into(),
        args: args.iter().map(|s| (*s).to_owned()).collect(),
        writes: writes.iter().map(|s| (*s).to_owned()).collect(),
    }
}

/// Every case, in the order it runs.
fn cases() -> Vec<Case> {
    let mut cases = vec![
        case("version", &["--version"], &[]),
        case("help", &["--help"], &[]),
        case("no-command", &[], &[]),
        case("unknown-command", &["frobnicate"], &[]),
    ];
    for command in [
        "run", "compare", "analyze", "plot", "check", "fit", "sweep", "merge", "schema",
        "describe", "help",
    ] {
        cases.push(case(format!("help-{command}"), &[command, "--help"], &[]));
    }
    cases.push(case("schema", &["schema"], &[]));
    cases.push(case("describe", &["describe"], &[]));
    for path in [
        "plant",
        "plant.friction.karnopp",
        "plant.friction.lugre",
        "reference",
        "reference.point-to-point",
        "reference.staircase",
        "disturbance",
        "sensor",
        "sensor.faults",
        "actuator",
        "controller",
        "controller.ismc-nn",
        "controller.ismc-nn.composite",
        "controller.pid",
        "controller.ismc-nn.k1",
        "sim",
        "trace",
        "metrics",
        "sweep",
        "nothing.here",
    ] {
        cases.push(case(format!("describe-{path}"), &["describe", path], &[]));
    }
    for name in shipped() {
        let file = format!("configs/{name}.toml");
        let (mcap, csv) = (format!("out/{name}.mcap"), format!("out/{name}.csv"));
        cases.push(case(
            format!("run-{name}"),
            &["run", &file, "-o", &mcap, "--csv", &csv, "--json"],
            &[&mcap, &csv],
        ));
        cases.push(case(
            format!("run-text-{name}"),
            &["run", &file, "--no-trace"],
            &[],
        ));
        cases.push(case(format!("check-{name}"), &["check", &file], &[]));
        cases.push(case(
            format!("check-json-{name}"),
            &["check", &file, "--json"],
            &[],
        ));
        cases.push(case(format!("analyze-{name}"), &["analyze", &file], &[]));
        cases.push(case(
            format!("analyze-json-{name}"),
            &["analyze", &file, "--json"],
            &[],
        ));
        cases.push(case(format!("compare-{name}"), &["compare", &file], &[]));
        cases.push(case(
            format!("compare-json-{name}"),
            &["compare", &file, "--json"],
            &[],
        ));
    }
    cases.extend([
        case(
            "run-csv-stdout",
            &[
                "run",
                "configs/paper.toml",
                "--no-trace",
                "--csv",
                "-",
                "--set",
                "duration=0.01",
            ],
            &[],
        ),
        case(
            "run-controller-pid",
            &[
                "run",
                "configs/paper-pid.toml",
                "--controller",
                "pid",
                "--no-trace",
                "--json",
            ],
            &[],
        ),
        case(
            "run-set",
            &[
                "run",
                "configs/paper.toml",
                "--no-trace",
                "--set",
                "controller.ismc-nn.k1=12",
                "--set",
                "plant.friction.alpha0=2",
            ],
            &[],
        ),
        case(
            "run-set-composite",
            &[
                "run",
                "configs/paper.toml",
                "--no-trace",
                "--set",
                "controller.ismc-nn.composite.kappa=2",
                "--set",
                "duration=0.5",
            ],
            &[],
        ),
        case(
            "run-plot",
            &[
                "run",
                "configs/paper.toml",
                "-o",
                "out/plotted.mcap",
                "--plot",
                "figs-run",
            ],
            &[
                "out/plotted.mcap",
                "figs-run/paper-tracking.svg",
                "figs-run/paper-error.svg",
                "figs-run/paper-control.svg",
                "figs-run/paper-friction.svg",
                "figs-run/paper-weights.svg",
                "figs-run/paper-km.svg",
            ],
        ),
        case(
            "compare-traces",
            &[
                "compare",
                "configs/paper.toml",
                "--controllers",
                "ismc-nn,ismc",
                "-o",
                "cmp",
                "--csv",
                "cmp",
                "--plot",
                "figs-cmp",
            ],
            &[
                "cmp/paper-ismc-nn.mcap",
                "cmp/paper-ismc.mcap",
                "cmp/paper-ismc-nn.csv",
                "cmp/paper-ismc.csv",
                "figs-cmp/paper-compare-error.svg",
                "figs-cmp/paper-compare-tracking.svg",
                "figs-cmp/paper-compare-control.svg",
            ],
        ),
        case(
            "analyze-ismc",
            &[
                "analyze",
                "configs/paper.toml",
                "--controller",
                "ismc",
                "--json",
            ],
            &[],
        ),
        case(
            "analyze-pid",
            &["analyze", "configs/paper-pid.toml", "--controller", "pid"],
            &[],
        ),
        case(
            "plot-paper",
            &["plot", "out/paper.mcap", "-o", "figs"],
            &[
                "figs/paper-tracking.svg",
                "figs/paper-error.svg",
                "figs/paper-control.svg",
                "figs/paper-friction.svg",
                "figs/paper-weights.svg",
                "figs/paper-km.svg",
            ],
        ),
        case(
            "plot-composite-png",
            &[
                "plot",
                "out/composite.mcap",
                "-o",
                "figs",
                "--format",
                "png",
                "--figures",
                "weights,excitation,prediction-error",
                "--size",
                "600x400",
            ],
            &[
                "figs/composite-weights.png",
                "figs/composite-excitation.png",
                "figs/composite-prediction-error.png",
            ],
        ),
        case(
            "plot-pid-weights",
            &["plot", "out/paper-pid.mcap", "--figures", "weights"],
            &[],
        ),
        case("plot-missing", &["plot", "out/none.mcap"], &[]),
        case(
            "plot-size",
            &["plot", "out/paper.mcap", "--size", "10x10"],
            &[],
        ),
        case("fit", &["fit"], &[]),
        case("fit-json", &["fit", "--json"], &[]),
        case(
            "fit-auto",
            &["fit", "--nodes", "4", "--vs", "auto", "--json"],
            &[],
        ),
        case(
            "fit-karnopp",
            &["fit", "configs/karnopp.toml", "--range", "-2,2"],
            &[],
        ),
        case(
            "fit-plot",
            &["fit", "--plot", "figs/fit.svg"],
            &["figs/fit.svg"],
        ),
        case(
            "fit-from",
            &["fit", "--from", "out/paper.mcap", "--json"],
            &[],
        ),
        case(
            "fit-from-composite",
            &[
                "fit",
                "--from",
                "out/composite.mcap",
                "--at",
                "5",
                "--after",
                "1",
            ],
            &[],
        ),
        case(
            "fit-from-pid",
            &["fit", "--from", "out/paper-pid.mcap"],
            &[],
        ),
        case("fit-nodes", &["fit", "--nodes", "9"], &[]),
        case("fit-vs", &["fit", "--vs", "-1"], &[]),
        case("fit-range", &["fit", "--range", "2,1"], &[]),
        case("fit-from-missing", &["fit", "--from", "out/none.mcap"], &[]),
        case(
            "sweep",
            &[
                "sweep",
                "configs/sweep.toml",
                "--samples",
                "4",
                "--set",
                "duration=0.5",
                "--csv",
                "out/sweep.csv",
                "--plot",
                "figs-sweep",
            ],
            &["out/sweep.csv", "figs-sweep/sweep-e_ss.svg"],
        ),
        case(
            "sweep-json",
            &[
                "sweep",
                "configs/paper.toml",
                "--samples",
                "3",
                "--seed",
                "7",
                "--set",
                "duration=0.2",
                "--vary",
                "plant.b0=uniform(-20%,+20%)",
                "--vary",
                "controller.ismc-nn.k1=[8, 10, 12]",
                "--json",
            ],
            &[],
        ),
        case(
            "sweep-grid",
            &[
                "sweep",
                "configs/paper.toml",
                "--grid",
                "--set",
                "duration=0.1",
                "--vary",
                "controller.ismc-nn.k1=[8, 12]",
                "--vary",
                "plant.a1=[-10%, 10%]",
                "--controllers",
                "ismc-nn",
            ],
            &[],
        ),
        case(
            "sweep-shard-1",
            &[
                "sweep",
                "configs/paper.toml",
                "--samples",
                "3",
                "--set",
                "duration=0.1",
                "--vary",
                "plant.b0=uniform(-20%,+20%)",
                "--shard",
                "1/2",
                "--csv",
                "out/part-1.csv",
            ],
            &["out/part-1.csv"],
        ),
        case(
            "sweep-shard-2",
            &[
                "sweep",
                "configs/paper.toml",
                "--samples",
                "3",
                "--set",
                "duration=0.1",
                "--vary",
                "plant.b0=uniform(-20%,+20%)",
                "--shard",
                "2/2",
                "--csv",
                "out/part-2.csv",
            ],
            &["out/part-2.csv"],
        ),
        case(
            "merge",
            &[
                "merge",
                "out/part-1.csv",
                "out/part-2.csv",
                "-o",
                "out/merged.csv",
            ],
            &["out/merged.csv"],
        ),
        case(
            "merge-one",
            &["merge", "out/part-1.csv", "-o", "out/merged-1.csv"],
            &[],
        ),
        case(
            "merge-bad",
            &["merge", "configs/paper.toml", "-o", "out/merged-2.csv"],
            &[],
        ),
        case(
            "sweep-vary-bad",
            &[
                "sweep",
                "configs/paper.toml",
                "--vary",
                "plant.b0=triangle(1)",
            ],
            &[],
        ),
        case(
            "sweep-vary-key",
            &["sweep", "configs/paper.toml", "--vary", "plant.b1=[1, 2]"],
            &[],
        ),
        case(
            "sweep-shard-bad",
            &["sweep", "configs/paper.toml", "--shard", "3/2"],
            &[],
        ),
        case(
            "sweep-samples",
            &["sweep", "configs/paper.toml", "--samples", "0"],
            &[],
        ),
        case(
            "sweep-csv-scenario",
            &[
                "sweep",
                "configs/paper.toml",
                "--samples",
                "1",
                "--csv",
                "configs/paper.toml",
            ],
            &[],
        ),
        case("run-missing", &["run", "configs/nowhere.toml"], &[]),
        case("run-folder", &["run", "configs"], &[]),
        case(
            "run-stdout-mcap",
            &["run", "configs/paper.toml", "-o", "-"],
            &[],
        ),
        case(
            "run-stdout-json",
            &["run", "configs/paper.toml", "--csv", "-", "--json"],
            &[],
        ),
        case(
            "run-overwrite",
            &["run", "configs/paper.toml", "-o", "configs/paper.toml"],
            &[],
        ),
        case(
            "run-overwrite-reference",
            &[
                "run",
                "configs/csv-reference.toml",
                "--csv",
                "configs/csv-reference.csv",
            ],
            &[],
        ),
        case(
            "run-same",
            &[
                "run",
                "configs/paper.toml",
                "-o",
                "out/same",
                "--csv",
                "out/same",
            ],
            &[],
        ),
        case(
            "run-no-dir",
            &["run", "configs/paper.toml", "-o", "missing/dir/t.mcap"],
            &[],
        ),
        case(
            "run-unknown-flag",
            &["run", "configs/paper.toml", "--frob"],
            &[],
        ),
        case(
            "run-bad-set",
            &["run", "configs/paper.toml", "--set", "novalue"],
            &[],
        ),
        case(
            "run-set-key",
            &["run", "configs/paper.toml", "--set", "plant.b1=3"],
            &[],
        ),
        case(
            "run-set-index",
            &[
                "run",
                "configs/paper.toml",
                "--set",
                "controller.ismc-nn.l[7]=3",
            ],
            &[],
        ),
        case(
            "run-controller-bad",
            &["run", "configs/paper.toml", "--controller", "lqr"],
            &[],
        ),
        case(
            "compare-csv-stdout",
            &["compare", "configs/paper.toml", "--csv", "-"],
            &[],
        ),
        case(
            "compare-not-folder",
            &["compare", "configs/paper.toml", "-o", "configs/paper.toml"],
            &[],
        ),
        case(
            "compare-pid-missing",
            &["compare", "configs/paper.toml", "--controllers", "pid"],
            &[],
        ),
        case(
            "check-set-json",
            &["check", "configs/paper.toml", "--json", "--set", "seed=3"],
            &[],
        ),
    ]);
    for (file, _) in bad_files() {
        let path = format!("bad/{file}");
        for command in ["run", "check", "analyze"] {
            cases.push(case(
                format!("{command}-bad-{file}"),
                &[command, &path],
                &[],
            ));
        }
    }
    cases
}

/// The record of one case: what it printed, its status and the digests of its files.
fn record(case: &Case, dir: &Path) -> String {
    let out = Command::new(BIN)
        .args(&case.args)
        .current_dir(dir)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .env_remove("RAYON_NUM_THREADS")
        .output()
        .expect("the binary runs");
    let mut r = format!("=== {}\n$ usm-cli {}\n", case.name, case.args.join(" "));
    match out.status.code() {
        Some(code) => writeln!(r, "status {code}"),
        None => writeln!(r, "status: killed by a signal"),
    }
    .expect("write to a String");
    for (what, bytes) in [("stdout", &out.stdout), ("stderr", &out.stderr)] {
        if bytes.is_empty() {
            continue;
        }
        if bytes.len() > INLINE_LIMIT {
            writeln!(
                r,
                "--- {what}: {} bytes, sha256 {}",
                bytes.len(),
                digest(bytes)
            )
        } else {
            writeln!(r, "--- {what}\n{}", text(bytes).trim_end_matches('\n'))
        }
        .expect("write to a String");
    }
    for file in &case.writes {
        let line = match std::fs::read(dir.join(file)) {
            Ok(bytes) => format!(
                "--- file {file}: {} bytes, sha256 {}",
                bytes.len(),
                digest(&bytes)
            ),
            Err(e) => format!("--- file {file}: not written ({})", e.kind()),
        };
        r.push_str(&line);
        r.push('\n');
    }
    r
}

/// Whether `case` can run beside any other: it names no figure folder (`figs...`, which
/// cases create and fill in turn), every path it names under `out/` (which the scratch folder
/// has from the start) is one it writes, and no other case writes those. The others read what
/// earlier cases wrote (a trace to plot, shards to merge) or write where another does, and
/// keep their order.
fn stands_alone(case: &Case, all: &[Case]) -> bool {
    let own = |p: &String| case.writes.contains(p);
    case.args.iter().all(|a| !a.starts_with("figs"))
        && case.writes.iter().all(|w| w.starts_with("out/"))
        && case.args.iter().filter(|a| a.starts_with("out/")).all(own)
        && all
            .iter()
            .filter(|other| other.name != case.name)
            .all(|other| other.writes.iter().all(|w| !case.writes.contains(w)))
}

/// The records of `cases` in their order, run in `dir`: first every case that stands alone
/// ([`stands_alone`]), on as many threads as there are CPUs (the shipped configs' runs are
/// most of the work), then the rest one after the other in their order.
fn record_all(cases: &[Case], dir: &Path) -> Vec<(String, String)> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let alone: Vec<usize> = (0..cases.len())
        .filter(|&i| stands_alone(&cases[i], cases))
        .collect();
    let records: Mutex<Vec<Option<String>>> = Mutex::new(vec![None; cases.len()]);
    let next = AtomicUsize::new(0);
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                while let Some(&i) = alone.get(next.fetch_add(1, Ordering::SeqCst)) {
                    let r = record(&cases[i], dir);
                    records.lock().expect("no panic while held")[i] = Some(r);
                }
            });
        }
    });
    let mut records = records.into_inner().expect("no panic while held");
    for (i, c) in cases.iter().enumerate() {
        if records[i].is_none() {
            records[i] = Some(record(c, dir));
        }
    }
    cases
        .iter()
        .zip(records)
        .map(|(c, r)| (c.name.clone(), r.unwrap_or_default()))
        .collect()
}

fn digest(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .fold(String::new(), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

/// The scratch folder: `configs/` copied, `bad/` with the bad scenarios, `out/` empty.
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    let configs = dir.path().join("configs");
    std::fs::create_dir(&configs).expect("configs/");
    for entry in std::fs::read_dir(root().join("configs")).expect("configs/") {
        let entry = entry.expect("entry");
        std::fs::copy(entry.path(), configs.join(entry.file_name())).expect("copy a config");
    }
    let bad = dir.path().join("bad");
    std::fs::create_dir(&bad).expect("bad/");
    for (name, contents) in bad_files() {
        let bytes = if name == "not-utf8.toml" {
            b"duration = \xff\n".to_vec()
        } else {
            contents.into_bytes()
        };
        std::fs::write(bad.join(name), bytes).expect("a bad scenario");
    }
    std::fs::create_dir(dir.path().join("out")).expect("out/");
    dir
}

fn golden_path() -> PathBuf {
    root().join("tests/golden/outputs.txt")
}

/// Every case's record equals the committed one.
#[test]
fn outputs_are_the_recorded_bytes() {
    let dir = scratch();
    let records = record_all(&cases(), dir.path());
    let now: String = records.iter().map(|(_, r)| r.as_str()).collect();
    if std::env::var_os("USM_BLESS").is_some() {
        std::fs::write(golden_path(), &now).expect("write the record");
        return;
    }
    let recorded = std::fs::read_to_string(golden_path()).expect("tests/golden/outputs.txt");
    if now == recorded {
        return;
    }
    // The first case that differs, both ways.
    let split = |all: &str| -> Vec<String> {
        all.split("\n=== ")
            .enumerate()
            .map(|(i, s)| {
                if i == 0 {
                    s.to_owned()
                } else {
                    format!("=== {s}")
                }
            })
            .collect()
    };
    let (was, is) = (split(&recorded), split(&now));
    let changed: Vec<String> = is
        .iter()
        .filter(|r| !was.contains(r))
        .map(|r| r.lines().next().unwrap_or("").to_owned())
        .collect();
    let first = is
        .iter()
        .find(|r| !was.contains(r))
        .cloned()
        .unwrap_or_default();
    let name = first.lines().next().unwrap_or("");
    let before = was
        .iter()
        .find(|r| r.lines().next() == Some(name))
        .cloned()
        .unwrap_or_else(|| "(no such case recorded)".to_owned());
    panic!(
        "{} of {} cases differ from tests/golden/outputs.txt: {changed:?}\n\nrecorded:\n{before}\n\nnow:\n{first}",
        changed.len(),
        records.len()
    );
}
