//! `usm-cli sweep` and `usm-cli merge`: shards merged into the bytes of the whole sweep (in the
//! library and through the binary), the same bytes for any number of threads, the summary
//! against a case computed by hand, the grid's order, relative spreads, diverged runs, bad
//! input named, and Ctrl-C leaving no file.

use std::path::Path;
use std::process::{Command, Output};
use std::sync::atomic::AtomicBool;

use crate::support::{BIN, configs, text, usm};
use usm_scenario::parse::{Format, Override};
use usm_scenario::scenario::ControllerKind;
use usm_studies::sweep::{Plan, RunStatus, SampleRow, Shard, SweepError, SweepFlags, SweepResult};

/// The paper's scenario, cut to 0.05 s and scored from 0.02 s on: a run takes milliseconds.
const SHORT: [&str; 4] = ["--set", "duration=0.05", "--set", "metrics.t_settle=0.02"];

fn paper() -> String {
    configs()
        .join("paper.toml")
        .to_str()
        .expect("UTF-8 path")
        .to_owned()
}

/// `usm-cli sweep <paper.toml> SHORT ARGS...` in `dir`.
fn sweep(args: &[&str], dir: &Path) -> Output {
    let paper = paper();
    let mut all = vec!["sweep", paper.as_str()];
    all.extend(SHORT);
    all.extend(args);
    usm(&all, dir)
}

fn ok(out: &Output) -> String {
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    text(&out.stdout)
}

const VARY: [&str; 6] = [
    "--vary",
    "plant.b0=uniform(-20%,+20%)",
    "--vary",
    "plant.friction.alpha0=log-uniform(0.5,2)",
    "--vary",
    "controller.ismc-nn.k1=[8, 10, 12]",
];

/// The plan of the library for the paper's scenario, SHORT, VARY, 7 samples, seed 3.
fn plan(shard: Option<Shard>) -> Plan {
    let file = configs().join("paper.toml");
    let bytes = std::fs::read(&file).expect("read");
    let set: Vec<Override> = ["duration=0.05", "metrics.t_settle=0.02"]
        .iter()
        .map(|s| s.parse().expect("override"))
        .collect();
    let flags = SweepFlags {
        samples: Some(7),
        seed: Some(3),
        vary: VARY
            .iter()
            .skip(1)
            .step_by(2)
            .map(|s| (*s).to_owned())
            .collect(),
        controllers: vec![ControllerKind::IsmcNn, ControllerKind::Ismc],
        grid: false,
        shard,
    };
    Plan::new(&bytes, Format::Toml, &file, &set, &flags).expect("a plan")
}

/// In the library: the three shards of 7 samples (0..2, 2..4, 4..7) merged are the whole
/// sweep's CSV, byte for byte; each shard's file has the same first lines as the whole one.
#[test]
fn shards_merged_in_process_equal_the_whole_sweep() {
    let stop = AtomicBool::new(false);
    let whole = plan(None).run(&stop, &|_| {}).expect("runs").csv();
    let mut files = Vec::new();
    for k in [2, 0, 1] {
        let part = plan(Some(Shard { k, n: 3 }))
            .run(&stop, &|_| {})
            .expect("runs");
        let expected = [0..2, 2..4, 4..7][k as usize].clone();
        assert_eq!(
            part.rows.iter().map(|r| r.sample).collect::<Vec<_>>(),
            expected.collect::<Vec<_>>()
        );
        files.push((format!("part-{k}.csv"), part.csv()));
    }
    let merged = usm_studies::sweep::merge::merge(&files).expect("merges");
    assert_eq!(merged, whole);
    assert_eq!(whole.lines().filter(|l| !l.starts_with('#')).count(), 8);
    assert!(whole.starts_with("# usm-cli sweep "), "{whole}");
    assert!(!whole.contains("# shard"), "{whole}");
}

/// Through the binary: `--shard K/3` files merged equal `sweep --csv` without shards byte for
/// byte, the files given in any order; the Slurm array's environment picks the same part as
/// `--shard`.
#[test]
fn shards_merged_by_the_binary_equal_the_whole_sweep() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let mut args: Vec<&str> = vec!["--samples", "5", "--seed", "9"];
    args.extend(VARY);
    let mut whole = args.clone();
    whole.extend(["--csv", "whole.csv"]);
    ok(&sweep(&whole, d));
    for k in 0..3 {
        let (shard, csv) = (format!("{k}/3"), format!("part-{k}.csv"));
        let mut part = args.clone();
        part.extend(["--shard", &shard, "--csv", &csv]);
        ok(&sweep(&part, d));
    }
    let merged = usm(
        &[
            "merge",
            "part-2.csv",
            "part-0.csv",
            "part-1.csv",
            "-o",
            "merged.csv",
        ],
        d,
    );
    ok(&merged);
    let read = |name: &str| std::fs::read(d.join(name)).expect(name);
    assert_eq!(read("merged.csv"), read("whole.csv"));
    assert!(text(&read("part-1.csv")).contains("\n# shard 1/3 samples 1..3\n"));

    let paper = paper();
    let mut slurm = vec!["sweep", paper.as_str()];
    slurm.extend(SHORT);
    slurm.extend(&args);
    slurm.extend(["--csv", "slurm.csv"]);
    let out = Command::new(BIN)
        .args(&slurm)
        .current_dir(d)
        .env("SLURM_ARRAY_TASK_COUNT", "3")
        .env("SLURM_ARRAY_TASK_ID", "11")
        .env("SLURM_ARRAY_TASK_MIN", "10")
        .output()
        .expect("runs");
    ok(&out);
    assert_eq!(read("slurm.csv"), read("part-1.csv"));
}

/// One thread and two give the same CSV and the same JSON summary, byte for byte (through
/// --threads and through RAYON_NUM_THREADS).
#[test]
fn one_and_two_threads_give_the_same_bytes() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let mut outputs = Vec::new();
    for (threads, csv) in [("1", "t1.csv"), ("2", "t2.csv")] {
        let mut args: Vec<&str> = vec!["--samples", "6", "--json", "--threads", threads];
        args.extend(VARY);
        args.extend(["--csv", csv]);
        let out = ok(&sweep(&args, d));
        outputs.push((out, std::fs::read(d.join(csv)).expect("csv")));
    }
    let paper = paper();
    let mut env_args = vec!["sweep", paper.as_str()];
    env_args.extend(SHORT);
    env_args.extend(["--samples", "6", "--json", "--csv", "env.csv"]);
    env_args.extend(VARY);
    let out = Command::new(BIN)
        .args(&env_args)
        .current_dir(d)
        .env("RAYON_NUM_THREADS", "2")
        .output()
        .expect("runs");
    outputs.push((ok(&out), std::fs::read(d.join("env.csv")).expect("csv")));
    assert_eq!(outputs[0], outputs[1]);
    assert_eq!(outputs[0], outputs[2]);
    let summary: serde_json::Value = serde_json::from_str(&outputs[0].0).expect("JSON");
    assert_eq!(summary["samples"], 6);
    assert_eq!(summary["controllers"][0]["ended"], 6);
}

/// Metrics with the given e_ss, e_rms and u_tv (the rest zero).
fn metrics(e_ss: f64, e_rms: f64, u_tv: f64) -> RunStatus {
    let value = serde_json::json!({
        "samples": 10, "e_rms": e_rms, "e_max": 0.0, "e_ss": e_ss, "iae": 0.0,
        "u_rms": 0.0, "u_max": 0.0, "u_tv": u_tv, "sat_frac": 0.0, "faults": 0,
    });
    RunStatus::Ended(Box::new(serde_json::from_value(value).expect("metrics")))
}

/// Percentiles and wins of a small case computed by hand. Five samples, two controllers:
///
/// | sample | A e_ss | B e_ss   |
/// |--------|--------|----------|
/// | 0      | 3      | 2        | B wins
/// | 1      | 1      | diverged | A wins
/// | 2      | 4      | 4        | tie
/// | 3      | 1      | 5        | A wins
/// | 4      | 5      | failed   | A wins
///
/// A's e_ss 3, 1, 4, 1, 5 (sorted 1, 1, 3, 4, 5): nearest-rank p50 = the ceil(2.5) = 3rd = 3,
/// p95 = the ceil(4.75) = 5th = 5, max 5. B's 2, 4, 5: p50 = the ceil(1.5) = 2nd = 4, p95 = the
/// ceil(2.85) = 3rd = 5. e_rms is e_ss / 10 and u_tv e_ss * 100: their spreads follow.
#[test]
fn percentiles_and_wins_of_a_case_computed_by_hand() {
    let a = [3.0, 1.0, 4.0, 1.0, 5.0];
    let b = [Some(2.0), None, Some(4.0), Some(5.0), None];
    let rows = (0..5)
        .map(|i| SampleRow {
            sample: i as u64,
            values: vec![],
            runs: vec![
                metrics(a[i], a[i] / 10.0, a[i] * 100.0),
                match (i, b[i]) {
                    (_, Some(e)) => metrics(e, e / 10.0, e * 100.0),
                    (1, None) => RunStatus::Diverged { t: 0.01 },
                    _ => RunStatus::Failed {
                        message: "x".to_owned(),
                    },
                },
            ],
        })
        .collect();
    let result = SweepResult {
        id: "0".repeat(16),
        name: "hand".to_owned(),
        grid: false,
        seed: 0,
        samples: 5,
        shard: None,
        keys: vec![],
        dists: vec![],
        controllers: vec![ControllerKind::IsmcNn, ControllerKind::Pid],
        sources: vec![],
        rows,
    };
    let s = result.summary();
    let (ca, cb) = (&s.controllers[0], &s.controllers[1]);
    let spread = |x: Option<usm_studies::sweep::summary::Spread>| {
        let x = x.expect("a spread");
        (x.p50, x.p95, x.max)
    };
    assert_eq!(spread(ca.e_ss), (3.0, 5.0, 5.0));
    assert_eq!(spread(cb.e_ss), (4.0, 5.0, 5.0));
    assert_eq!(spread(ca.e_rms), (0.3, 0.5, 0.5));
    assert_eq!(spread(cb.u_tv), (400.0, 500.0, 500.0));
    assert_eq!((ca.wins, cb.wins, s.ties, s.no_winner), (3, 1, 1, 0));
    assert_eq!((ca.ended, cb.ended, cb.diverged, cb.failed), (5, 3, 1, 1));
    assert_eq!(
        result.e_ss_by_controller(),
        vec![
            (ControllerKind::IsmcNn, a.to_vec()),
            (ControllerKind::Pid, vec![2.0, 4.0, 5.0])
        ]
    );
    let table = result.table();
    assert!(
        table.contains("wins (lowest e_ss of a sample, by more than 2 %): ismc-nn 3 (60 %), pid 1 (20 %); ties 1"),
        "{table}"
    );
    assert!(
        table.contains("pid diverged in 1 and failed in 1 of 5 samples"),
        "{table}"
    );
}

/// The CSV's rows: `sample, <values>, <controller>.status, <metrics>...` per sample.
fn rows(csv: &str) -> Vec<Vec<String>> {
    csv.lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

/// A grid enumerates the Cartesian product, first key slowest, and its sample count is the
/// product's size; relative items scale the scenario's value (b0 = 4940 mm/(V s^2)).
#[test]
fn a_grid_enumerates_the_product_first_key_slowest() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = sweep(
        &[
            "--grid",
            "--controllers",
            "ismc",
            "--vary",
            "plant.b0=[-10%, 10%]",
            "--vary",
            "controller.ismc-nn.k1=[8, 10, 12]",
            "--csv",
            "grid.csv",
        ],
        dir.path(),
    );
    let table = ok(&out);
    assert!(table.contains("grid sweep of 6 samples"), "{table}");
    let csv = std::fs::read_to_string(dir.path().join("grid.csv")).expect("csv");
    let rows = rows(&csv);
    assert_eq!(
        rows[0][..4],
        ["sample", "plant.b0", "controller.ismc-nn.k1", "ismc.status"]
    );
    let b0: Vec<f64> = rows[1..]
        .iter()
        .map(|r| r[1].parse().expect("b0"))
        .collect();
    let k1: Vec<&str> = rows[1..].iter().map(|r| r[2].as_str()).collect();
    let expected_b0 = [4446.0, 4446.0, 4446.0, 5434.0, 5434.0, 5434.0];
    for (got, want) in b0.iter().zip(expected_b0) {
        assert!((got - want).abs() < 1e-9, "{b0:?}");
    }
    assert_eq!(k1, ["8", "10", "12", "8", "10", "12"]);
    assert!(rows[1..].iter().all(|r| r[3] == "ok"), "{csv}");
    // a grid with a sample count that is not its size, or a non-list, is refused
    let out = sweep(
        &["--grid", "--samples", "5", "--vary", "plant.b0=[1, 2]"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("the grid has 2 combinations"));
    let out = sweep(
        &[
            "--grid",
            "--vary",
            "plant.b0=[1, 2]",
            "--vary",
            "plant.a1=normal(200, 5)",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("--vary plant.a1=normal(200, 5)") && err.contains("normal"),
        "{err}"
    );
}

/// A sample's values depend on the seed and its index only: the first three samples of a
/// sweep of 3 and of 8 are the same, another seed changes them, and +/-20 % of b0 stays within
/// 3952 .. 5928.
#[test]
fn sample_values_depend_on_seed_and_index_only() {
    let dir = tempfile::tempdir().expect("temp dir");
    let values = |samples: &str, seed: &str| {
        let csv = format!("v-{samples}-{seed}.csv");
        let mut args = vec![
            "--samples",
            samples,
            "--seed",
            seed,
            "--controllers",
            "ismc",
        ];
        args.extend(VARY);
        args.extend(["--csv", &csv]);
        ok(&sweep(&args, dir.path()));
        let csv = std::fs::read_to_string(dir.path().join(&csv)).expect("csv");
        rows(&csv)[1..]
            .iter()
            .map(|r| r[..4].to_vec())
            .collect::<Vec<_>>()
    };
    let (three, eight, other) = (values("3", "1"), values("8", "1"), values("3", "2"));
    assert_eq!(three[..], eight[..3]);
    assert_ne!(three, other);
    for row in &eight {
        let b0: f64 = row[1].parse().expect("b0");
        assert!((3952.0..=5928.0).contains(&b0), "{b0}");
        let alpha0: f64 = row[2].parse().expect("alpha0");
        assert!((0.5..=2.0).contains(&alpha0), "{alpha0}");
    }
}

/// A sample whose loop diverges is recorded with its status and the sweep goes on (exit 0):
/// xi1 = 1e7 1/s diverges within a millisecond under both controllers.
#[test]
fn a_diverged_sample_is_recorded_not_fatal() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = sweep(
        &[
            "--grid",
            "--vary",
            "controller.ismc-nn.xi1=[800, 1e7]",
            "--csv",
            "d.csv",
        ],
        dir.path(),
    );
    let table = ok(&out);
    assert!(
        table.contains("ismc-nn diverged in 1 and failed in 0 of 2 samples")
            && table.contains("ismc diverged in 1"),
        "{table}"
    );
    let csv = std::fs::read_to_string(dir.path().join("d.csv")).expect("csv");
    let rows = rows(&csv);
    let status = rows[0]
        .iter()
        .position(|c| c == "ismc-nn.status")
        .expect("column");
    assert_eq!(rows[1][status], "ok");
    assert_eq!(rows[2][status], "diverged");
    assert_eq!(rows[2][status + 1], "", "no e_ss for a diverged run");
}

/// Ctrl-C (SIGINT) during a sweep: exit 130 and no CSV file, nor a temporary one.
#[test]
fn ctrl_c_stops_a_sweep_and_leaves_no_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = paper();
    let child = Command::new(BIN)
        .args([
            "sweep",
            &paper,
            "--samples",
            "200",
            "--csv",
            "s.csv",
            "--set",
            "duration=20",
        ])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    // Until the temporary CSV file exists: the sweep is under way.
    let started = std::time::Instant::now();
    while crate::support::files_in(dir.path()).is_empty() {
        assert!(started.elapsed().as_secs() < 30, "the sweep did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let out = child.wait_with_output().expect("waits");
    assert_eq!(out.status.code(), Some(130), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("interrupted"),
        "{}",
        text(&out.stderr)
    );
    assert!(out.stdout.is_empty());
    let left = crate::support::files_in(dir.path());
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// configs/sweep.toml declares docs/sweeps.md's study: 64 samples under the three controllers,
/// +/-20 % on a1, a0, b0 and +/-50 % on the friction levels; two samples of it (cut to 1.2 s)
/// stay within those spreads of eq. (26) and realistic.toml's levels.
#[test]
fn the_shipped_sweep_declares_its_study() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = configs().join("sweep.toml");
    let config = config.to_str().expect("UTF-8 path");
    let out = usm(
        &[
            "sweep",
            config,
            "--samples",
            "2",
            "--set",
            "duration=1.2",
            "--json",
            "--csv",
            "s.csv",
        ],
        dir.path(),
    );
    let v: serde_json::Value = serde_json::from_str(&ok(&out)).expect("JSON");
    let names: Vec<&str> = v["controllers"]
        .as_array()
        .expect("controllers")
        .iter()
        .map(|c| c["controller"].as_str().expect("name"))
        .collect();
    assert_eq!(names, ["ismc-nn", "ismc", "pid"]);
    let csv = std::fs::read_to_string(dir.path().join("s.csv")).expect("csv");
    assert!(
        csv.starts_with("# usm-cli sweep ") && csv.contains(" samples=2\n"),
        "{csv}"
    );
    let check = usm(&["check", config, "--json"], dir.path());
    let resolved: serde_json::Value = serde_json::from_str(&ok(&check)).expect("JSON");
    assert_eq!(resolved["sweep"]["samples"], 64);
    assert_eq!(
        resolved["sweep"]["vary"].as_object().map(|m| m.len()),
        Some(6)
    );
    let rows = rows(&csv);
    let spreads = [
        ("plant.a0", 248.4, 0.2),
        ("plant.a1", 202.0, 0.2),
        ("plant.b0", 4940.0, 0.2),
        ("plant.friction.alpha0", 250.0, 0.5),
        ("plant.friction.alpha1", 250.0, 0.5),
        ("plant.friction.alpha2", 100.0, 0.5),
    ];
    for (column, (key, nominal, spread)) in spreads.iter().enumerate() {
        assert_eq!(rows[0][column + 1], *key);
        for row in &rows[1..] {
            let x: f64 = row[column + 1].parse().expect("a number");
            assert!(
                (x / nominal - 1.0).abs() <= *spread + 1e-12,
                "{key} = {x}, nominal {nominal}"
            );
        }
    }
    assert_eq!(rows.len(), 3);
}

/// On a terminal (a pseudo-terminal from `script`, where it exists), a sweep longer than a
/// second draws its bar over the runs on stderr; Ctrl-C (SIGINT after 2.5 s) stops it with exit
/// 130, the bar cleared before the message, and no CSV left. In a pipe (every other test here)
/// stderr stays empty.
#[test]
fn progress_bar_on_a_terminal_only() {
    let has = |tool: &str| {
        Command::new(tool)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !(has("script") && has("timeout")) {
        eprintln!("skipped: needs script(1) and timeout(1) for a pseudo-terminal");
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let command = format!(
        "timeout --preserve-status -s INT 2.5 {BIN} sweep {} --samples 100 --threads 1 \
         --set duration=2 --csv s.csv",
        paper()
    );
    let out = Command::new("script")
        .args(["-qec", &command, "/dev/null"])
        .current_dir(dir.path())
        .output()
        .expect("script runs");
    let shown = text(&out.stdout);
    assert_eq!(out.status.code(), Some(130), "{shown}");
    // checking the 100 samples, or running their 200 runs by then
    assert!(
        shown.contains("% of 100 samples") || shown.contains("% of 200 runs"),
        "{shown:?}"
    );
    let after_bar = shown.rsplit("\r\u{1b}[2K").next().unwrap_or_default();
    assert!(after_bar.starts_with("error: interrupted"), "{shown:?}");
    assert!(
        crate::support::files_in(dir.path()).is_empty(),
        "left behind"
    );

    let piped = sweep(&["--samples", "2"], dir.path());
    ok(&piped);
    assert!(piped.stderr.is_empty(), "{}", text(&piped.stderr));
}

/// Runs that end before `metrics.t_settle` (the minimal scenario's 0.01 s against 1 s) score no
/// e_ss: the sweep still runs, warns of the setting as `run` does, leaves e_ss empty and says
/// that no sample has a winner.
#[test]
fn a_sweep_without_e_ss_says_so() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(
        dir.path().join("min.toml"),
        crate::support::MINIMAL_SCENARIO,
    )
    .expect("write");
    let out = usm(
        &[
            "sweep",
            "min.toml",
            "--samples",
            "3",
            "--vary",
            "plant.b0=uniform(4000,6000)",
            "--csv",
            "min.csv",
        ],
        dir.path(),
    );
    let table = ok(&out);
    assert!(
        text(&out.stderr).starts_with("warning: `metrics.t_settle`: t_settle = 1 s"),
        "{}",
        text(&out.stderr)
    );
    assert!(table.contains("no winner 3"), "{table}");
    assert!(table.contains("e_ss: none scored"), "{table}");
    let csv = std::fs::read_to_string(dir.path().join("min.csv")).expect("csv");
    let rows = rows(&csv);
    let e_ss = rows[0]
        .iter()
        .position(|c| c == "ismc-nn.e_ss")
        .expect("column");
    assert!(
        rows[1..]
            .iter()
            .all(|r| r[e_ss].is_empty() && r[e_ss - 1] == "ok"),
        "{csv}"
    );
}

/// Varying the plant's a1, a0 or b0 while a controller has no model of its own warns: that
/// controller's nominal model is then each sample's plant. With a model given, no warning.
#[test]
fn a_controller_whose_model_follows_the_varied_plant_is_warned_of() {
    let dir = tempfile::tempdir().expect("temp dir");
    let base = ["--samples", "2", "--vary", "plant.b0=uniform(-20%,+20%)"];
    let mut args = base.to_vec();
    args.extend(["--controllers", "ismc-nn"]);
    let out = sweep(&args, dir.path());
    ok(&out);
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("`controller.ismc-nn.model` is not set")
            && stderr.contains("varied plant.b0"),
        "{stderr}"
    );
    let mut fixed = args.clone();
    fixed.extend([
        "--set",
        "controller.ismc-nn.model={ a1 = 202.0, a0 = 248.4, b0 = 4940.0 }",
    ]);
    let out = sweep(&fixed, dir.path());
    ok(&out);
    assert!(
        !text(&out.stderr).contains("model` is not set"),
        "{}",
        text(&out.stderr)
    );
    // Friction levels do not make the controller know its plant: no warning.
    let out = sweep(
        &[
            "--samples",
            "2",
            "--vary",
            "plant.friction.alpha0=uniform(0.5,2)",
            "--controllers",
            "ismc-nn",
        ],
        dir.path(),
    );
    ok(&out);
    assert!(!text(&out.stderr).contains("model` is not set"));
}

/// A sweep whose every run diverges says so: not that the runs end before t_settle (they do
/// not), and no figure or folder is drawn, in words.
#[test]
fn a_sweep_whose_runs_all_diverge_says_why_nothing_is_scored() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = sweep(
        &[
            "--samples",
            "2",
            "--controllers",
            "ismc-nn",
            "--set",
            "controller.ismc-nn.xi1=1e7",
            "--plot",
            "figs",
        ],
        dir.path(),
    );
    let table = ok(&out);
    assert!(
        table.contains("ismc-nn diverged in 2 and failed in 0 of 2 samples"),
        "{table}"
    );
    assert!(
        table.contains("e_ss: none scored (no run ended: each diverged or failed)"),
        "{table}"
    );
    assert!(!table.contains("t_settle"), "{table}");
    assert!(
        table.contains("figures: none (no run scored e_ss, e_rms, u_tv)"),
        "{table}"
    );
    assert!(!dir.path().join("figs").exists());
}

mod refusals;

/// A sweep that will take more than an hour says so before it starts, with the time of a
/// sample it measured (10 million samples of the paper's 5 s scenario, 50 000 controller
/// steps each, on one thread: more than an hour at any speed above 7 ns a step); a short one
/// says nothing of the kind. Ctrl-C then stops the long one.
#[test]
fn a_sweep_of_more_than_an_hour_says_so_first() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = paper();
    let mut child = Command::new(BIN)
        .args(["sweep", &paper, "--samples", "10000000", "--threads", "1"])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("the binary runs");
    let stderr = child.stderr.take().expect("stderr");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
        {
            let _ = tx.send(line);
        }
    });
    let line = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("a first line on stderr");
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let status = child.wait().expect("waits");
    assert!(
        line.starts_with("warning: this sweep will take about ")
            && line.contains(": 10000000 samples at about ")
            && line.contains("on 1 worker thread;")
            && line.contains("--shard"),
        "{line}"
    );
    assert_eq!(status.code(), Some(130));
    let out = usm(
        &["sweep", &paper, "--samples", "2", "--set", "duration=0.2"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        !text(&out.stderr).contains("will take"),
        "{}",
        text(&out.stderr)
    );
}
