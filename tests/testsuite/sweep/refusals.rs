//! What `sweep` and `merge` refuse: bad variations and settings, inconsistent environments,
//! outputs that cannot be written, and shards that do not make one sweep.

use super::*;

/// Bad input is refused before anything runs, naming the flag or the [sweep] key, with exit 2
/// and no CSV file.
#[test]
fn bad_variations_are_named_and_nothing_is_written() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (vary, says) in [
        (
            "plant.b00=uniform(1, 2)",
            "--vary plant.b00=uniform(1, 2): sample 0 sets `plant.b00`",
        ),
        ("plant.b0=[\"a\", \"b\"]", "expected a number"),
        (
            "plant.b0=uniform(6000, 4000)",
            "the lower bound 6000 is above",
        ),
        ("plant.b00=uniform(-5%, 5%)", "the scenario has none"),
        (
            "plant.x0=uniform(-5%, 5%)",
            "it is 0, so every % of it is 0",
        ),
        ("plant.b0", "expected KEY.PATH=DIST"),
        (
            "disturbance.terms[5].std=uniform(1, 2)",
            "--vary disturbance.terms[5].std=uniform(1, 2): sample 0 sets",
        ),
    ] {
        let out = sweep(
            &["--samples", "2", "--vary", vary, "--csv", "bad.csv"],
            dir.path(),
        );
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{vary}: {err}");
        assert!(err.contains(says), "{vary}: {err}");
        assert!(out.stdout.is_empty());
        assert!(crate::support::files_in(dir.path()).is_empty(), "{vary}");
    }
    // the same in the file's [sweep.vary]: named as the file gives it
    let file = dir.path().join("s.toml");
    let paper = crate::support::shipped("paper.toml");
    std::fs::write(
        &file,
        format!("{paper}\n[sweep]\nsamples = 2\n[sweep.vary]\n\"plant.b0\" = \"[true]\"\n"),
    )
    .expect("write");
    let out = usm(&["sweep", "s.toml"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("[sweep.vary] \"plant.b0\" = \"[true]\""),
        "{err}"
    );
    // shards: K/N out of range, and an inconsistent Slurm environment
    let out = sweep(&["--shard", "3/3"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("0 <= K < N"));
    let paper = self::paper();
    let out = Command::new(BIN)
        .args(["sweep", &paper])
        .current_dir(dir.path())
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .env("SLURM_ARRAY_TASK_ID", "x")
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("SLURM_ARRAY_TASK_ID = \"x\""));
}

/// A `[sweep]` section gives the sweep's defaults and the flags override them; `run`, `check`
/// and `compare` take the file as it is.
#[test]
fn the_sweep_section_is_read_and_overridden() {
    let dir = tempfile::tempdir().expect("temp dir");
    let paper = crate::support::shipped("paper.toml");
    let file = format!(
        "{paper}\n[sweep]\nsamples = 3\nseed = 4\ncontrollers = \"ismc\"\n\
         [sweep.vary]\n\"plant.b0\" = \"uniform(4000, 6000)\"\n"
    );
    std::fs::write(dir.path().join("s.toml"), file).expect("write");
    let run = |args: &[&str]| {
        let mut all = vec!["sweep", "s.toml", "--json"];
        all.extend(SHORT);
        all.extend(args);
        let v: serde_json::Value = serde_json::from_str(&ok(&usm(&all, dir.path()))).expect("JSON");
        v
    };
    let v = run(&[]);
    assert_eq!(
        (v["samples"].as_u64(), v["seed"].as_u64()),
        (Some(3), Some(4))
    );
    assert_eq!(v["controllers"].as_array().map(Vec::len), Some(1));
    assert_eq!(v["vary"][0]["dist"], "uniform(4000.0, 6000.0)");
    let v = run(&[
        "--samples",
        "2",
        "--controllers",
        "ismc-nn,ismc",
        "--vary",
        "plant.b0=[5000]",
    ]);
    assert_eq!(v["samples"].as_u64(), Some(2));
    assert_eq!(v["controllers"].as_array().map(Vec::len), Some(2));
    assert_eq!(v["vary"][0]["dist"], "[5000]");
    for command in ["run", "check", "compare"] {
        let mut args = vec![command, "s.toml"];
        args.extend(SHORT);
        if command == "run" {
            args.push("--no-trace");
        }
        ok(&usm(&args, dir.path()));
    }
}

/// merge refuses shards of different sweeps, a missing part, a part given twice, a file cut
/// short, a row with a cell too many and a whole sweep's file, naming the files and their samples; it writes nothing then.
#[test]
fn merge_refuses_what_does_not_make_one_sweep() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    for (shard, seed, csv) in [
        ("0/3", "1", "a0.csv"),
        ("1/3", "1", "a1.csv"),
        ("2/3", "1", "a2.csv"),
        ("1/3", "2", "b1.csv"),
    ] {
        ok(&sweep(
            &[
                "--samples",
                "4",
                "--seed",
                seed,
                "--shard",
                shard,
                "--csv",
                csv,
                "--vary",
                "plant.b0=uniform(4000, 6000)",
                "--controllers",
                "ismc",
            ],
            d,
        ));
    }
    ok(&sweep(
        &[
            "--samples",
            "4",
            "--controllers",
            "ismc",
            "--csv",
            "whole.csv",
        ],
        d,
    ));
    let full = std::fs::read_to_string(d.join("a2.csv")).expect("a2");
    std::fs::write(d.join("cut.csv"), &full[..full.len() - 5]).expect("write");
    let short_rows: String = full
        .lines()
        .take(full.lines().count() - 1)
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(d.join("short.csv"), short_rows).expect("write");
    // a cell added to the last row: as many rows, each starting with its sample
    std::fs::write(
        d.join("wide.csv"),
        format!("{},1.0\n", full.trim_end_matches('\n')),
    )
    .expect("write");
    for (files, says) in [
        (
            vec!["a0.csv", "b1.csv", "a2.csv"],
            vec![
                "a0.csv (shard 0/3, samples 0..1)",
                "b1.csv (shard 1/3, samples 1..2)",
                "different sweeps",
            ],
        ),
        (
            vec!["a0.csv", "a2.csv"],
            vec![
                "shard 1/3 (samples 1..2) is missing",
                "a0.csv (shard 0/3",
                "a2.csv (shard 2/3, samples 2..4)",
            ],
        ),
        (
            vec!["a0.csv", "a1.csv", "a1.csv"],
            vec![
                "a1.csv (shard 1/3, samples 1..2) and a1.csv (shard 1/3, samples 1..2) are the same part",
            ],
        ),
        (
            vec!["a0.csv", "a1.csv", "cut.csv"],
            vec!["cut.csv: the file ends in the middle of a line"],
        ),
        (
            vec!["a0.csv", "a1.csv", "short.csv"],
            vec!["short.csv (shard 2/3, samples 2..4): it holds 1 rows, expected 2"],
        ),
        (
            vec!["whole.csv"],
            vec!["whole.csv: the file of a whole sweep, not of a shard"],
        ),
        (
            vec!["a0.csv", "a1.csv", "wide.csv"],
            vec![
                "wide.csv (shard 2/3, samples 2..4): the row of sample 3 has 12 cells where the header has 11",
            ],
        ),
    ] {
        let mut args = vec!["merge"];
        args.extend(&files);
        args.extend(["-o", "out.csv"]);
        let out = usm(&args, d);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{files:?}: {err}");
        for s in says {
            assert!(err.contains(s), "{files:?}: {s:?} not in {err}");
        }
        assert!(!d.join("out.csv").exists());
    }
    ok(&usm(
        &["merge", "a1.csv", "a0.csv", "a2.csv", "-o", "out.csv"],
        d,
    ));
}

/// The library's errors are bad input (exit 2) for a bad plan.
#[test]
fn a_bad_plan_is_bad_input() {
    let file = configs().join("paper.toml");
    let bytes = std::fs::read(&file).expect("read");
    let flags = SweepFlags {
        vary: vec!["plant.b0=normal(1)".to_owned()],
        ..SweepFlags::default()
    };
    let err = Plan::new(&bytes, Format::Toml, &file, &[], &flags).expect_err("refused");
    assert!(
        matches!(&err, SweepError::Usage(m) if m.contains("--vary plant.b0=normal(1)")),
        "{err:?}"
    );
}

/// A setting varied by two --vary flags is refused (neither silently wins), and so are
/// variations that change no run: of `controller.kind`, which the sweep's controller list
/// overrides in every run, and of the `[sweep]` section itself.
#[test]
fn a_setting_varied_twice_or_the_controller_kind_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = sweep(
        &[
            "--samples",
            "2",
            "--vary",
            "plant.b0=uniform(1, 2)",
            "--vary",
            "plant.b0=uniform(3, 4)",
            "--csv",
            "twice.csv",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--vary plant.b0=uniform(3, 4): `plant.b0` is already varied by --vary plant.b0=uniform(1, 2)"),
        "{err}"
    );
    let out = sweep(
        &[
            "--samples",
            "2",
            "--vary",
            "controller.kind=[\"pid\", \"ismc\"]",
        ],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("choose the controllers there"), "{err}");
    // [sweep] is left out of every sample's scenario: varying it would change nothing
    let out = sweep(
        &["--samples", "2", "--vary", "sweep.samples=[1, 2]"],
        dir.path(),
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--vary sweep.samples=[1, 2]: `[sweep]` describes the sweep"),
        "{err}"
    );
    // in the file's [sweep.vary] too
    let paper = crate::support::shipped("paper.toml");
    std::fs::write(
        dir.path().join("k.toml"),
        format!(
            "{paper}\n[sweep]\nsamples = 2\n[sweep.vary]\n\"controller.kind\" = \"[\\\"pid\\\"]\"\n"
        ),
    )
    .expect("write");
    let out = usm(&["sweep", "k.toml"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("controller.kind"), "{err}");
    assert!(!dir.path().join("twice.csv").exists());
}

/// `--csv` and `--plot` naming one path is refused before anything runs (the figures' folder
/// would otherwise be written and the CSV file then fail on it), and an output path that
/// cannot take the CSV file is named as a CSV file, by its flag.
#[test]
fn csv_outputs_that_cannot_be_written_are_refused_up_front() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    let out = sweep(&["--samples", "2", "--csv", "same", "--plot", "same"], d);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--csv same and --plot same: the same path"),
        "{err}"
    );
    assert!(
        crate::support::files_in(d).is_empty(),
        "{:?}",
        crate::support::files_in(d)
    );
    // a folder where the CSV file should go
    std::fs::create_dir(d.join("folder")).expect("mkdir");
    let out = sweep(&["--samples", "2", "--csv", "folder"], d);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--csv folder: cannot write the CSV file there: it is a folder"),
        "{err}"
    );
    assert!(!err.contains("trace"), "{err}");
    ok(&sweep(
        &["--samples", "2", "--shard", "0/1", "--csv", "p.csv"],
        d,
    ));
    let out = usm(&["merge", "p.csv", "-o", "folder"], d);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("merge -o folder: cannot write the CSV file there: it is a folder"),
        "{err}"
    );
    assert!(!err.contains("trace"), "{err}");
}

/// `usm-cli sweep <paper.toml> SHORT --samples 2 ARGS...` in `dir` with the environment `env`.
fn sweep_env(env: &[(&str, &str)], args: &[&str], dir: &Path) -> Output {
    let paper = paper();
    Command::new(BIN)
        .args(["sweep", &paper, "--samples", "2"])
        .args(SHORT)
        .args(args)
        .envs(env.iter().copied())
        .current_dir(dir)
        .output()
        .expect("runs")
}

/// An environment that cannot be read as asked is refused (exit 2) where it was ignored: a
/// Slurm array task's ID without the array's size (each task would run the whole sweep), and
/// a RAYON_NUM_THREADS that is not a number. RAYON_NUM_THREADS=0 is rayon's "one per CPU".
#[test]
fn an_inconsistent_environment_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (env, says) in [
        (
            &[("SLURM_ARRAY_TASK_ID", "1")][..],
            "SLURM_ARRAY_TASK_ID = \"1\" is set, but SLURM_ARRAY_TASK_COUNT is not",
        ),
        (
            &[("RAYON_NUM_THREADS", "garbage")][..],
            "RAYON_NUM_THREADS = \"garbage\": expected a whole number of worker threads",
        ),
        (
            &[("RAYON_NUM_THREADS", "-2")][..],
            "RAYON_NUM_THREADS = \"-2\"",
        ),
    ] {
        let out = sweep_env(env, &["--csv", "e.csv"], dir.path());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{env:?}: {err}");
        assert!(err.contains(says), "{env:?}: {err}");
        assert!(crate::support::files_in(dir.path()).is_empty());
    }
    // --threads decides when given; 0 is one per CPU
    ok(&sweep_env(
        &[("RAYON_NUM_THREADS", "garbage")],
        &["--threads", "1"],
        dir.path(),
    ));
    ok(&sweep_env(&[("RAYON_NUM_THREADS", "0")], &[], dir.path()));
    // with --shard, the array's environment is not read
    ok(&sweep_env(
        &[("SLURM_ARRAY_TASK_ID", "1")],
        &["--shard", "0/2"],
        dir.path(),
    ));
}

/// Shards run against different data of the CSV reference, or by different versions of the
/// tool, are shards of different sweeps: merge refuses them and quotes the line that differs.
#[test]
fn merge_refuses_shards_of_other_reference_data_or_another_version() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = crate::support::shipped("csv-reference.toml");
    std::fs::write(dir.path().join("s.toml"), scenario).expect("write");
    let reference = configs().join("csv-reference.csv");
    let data = std::fs::read_to_string(&reference).expect("reference");
    std::fs::write(dir.path().join("csv-reference.csv"), &data).expect("write");
    let shard = |k: &str, name: &str| {
        let out = usm(
            &[
                "sweep",
                "s.toml",
                "--samples",
                "2",
                "--shard",
                k,
                "--csv",
                name,
                SHORT[0],
                SHORT[1],
                SHORT[2],
                SHORT[3],
                "--vary",
                "plant.b0=uniform(-5%, 5%)",
            ],
            dir.path(),
        );
        ok(&out);
        std::fs::read_to_string(dir.path().join(name)).expect("the shard")
    };
    let first = shard("0/2", "a.csv");
    assert!(first.contains("\n# built by usm-cli "), "{first}");
    assert!(first.contains("\n# reference.path data: "), "{first}");
    // the same data: the shards merge
    shard("1/2", "b.csv");
    let out = usm(&["merge", "a.csv", "b.csv", "-o", "all.csv"], dir.path());
    ok(&out);
    // one position changed in the reference between the shards
    let edited = data.replacen("0.5", "0.6", 1);
    assert_ne!(edited, data);
    std::fs::write(dir.path().join("csv-reference.csv"), edited).expect("write");
    let second = shard("1/2", "b.csv");
    let out = usm(&["merge", "a.csv", "b.csv", "-o", "out.csv"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("`# reference.path data: "), "{err}");
    assert!(!dir.path().join("out.csv").exists());
    // the same data, but another version of the tool wrote one shard
    std::fs::write(dir.path().join("csv-reference.csv"), &data).expect("write");
    shard("1/2", "b.csv");
    let version = format!("# built by usm-cli {}", env!("CARGO_PKG_VERSION"));
    let older = std::fs::read_to_string(dir.path().join("b.csv"))
        .expect("shard")
        .replace(&version, "# built by usm-cli 0.0.1");
    std::fs::write(dir.path().join("b.csv"), older).expect("write");
    let out = usm(&["merge", "a.csv", "b.csv", "-o", "out.csv"], dir.path());
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("`{version}` against `# built by usm-cli 0.0.1`")),
        "{err}"
    );
    // the identity covers them: the first lines differ too
    assert_ne!(first.lines().next(), second.lines().next());
}

/// merge reads only regular files of bounded size and lines, and copies only cells that are
/// exactly what `sweep` writes: its output is the bytes of the whole sweep, or an error.
#[test]
fn merge_bounds_its_inputs_and_checks_every_cell() {
    let dir = tempfile::tempdir().expect("temp dir");
    let d = dir.path();
    for (k, csv) in [("0/2", "p0.csv"), ("1/2", "p1.csv")] {
        ok(&sweep(&["--samples", "4", "--shard", k, "--csv", csv], d));
    }
    let merge = |second: &str| {
        let out = usm(&["merge", "p0.csv", second, "-o", "out.csv"], d);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{second}: {err}");
        assert!(!d.join("out.csv").exists(), "{second}");
        err
    };
    // a device, answered at once
    let err = merge("/dev/zero");
    assert!(err.contains("/dev/zero: it is not a regular file"), "{err}");
    // a file over the limit (sparse: nothing is written to the disk)
    let big = std::fs::File::create(d.join("big.csv")).expect("create");
    big.set_len(usm_studies::sweep::merge::MAX_SHARD_BYTES + 1)
        .expect("set_len");
    let err = merge("big.csv");
    assert!(err.contains("larger than 1024 MiB"), "{err}");
    let good = std::fs::read_to_string(d.join("p1.csv")).expect("shard");
    let edited = |name: &str, text: String| {
        assert_ne!(text, good, "{name} is an edit");
        std::fs::write(d.join(name), text).expect("write");
        merge(name)
    };
    // a line of more than 1 MiB
    let long = format!(
        "{good}{}\n",
        "9".repeat(usm_studies::sweep::merge::MAX_LINE_BYTES + 1)
    );
    let err = edited("long.csv", long);
    assert!(err.contains("more than the 1024 KiB"), "{err}");
    // a status that is not one
    let last = good.lines().last().expect("a row").to_owned();
    let status = last.replacen(",ok,", ",okay,", 1);
    let err = edited("status.csv", good.replace(&last, &status));
    assert!(err.contains("the status `okay`"), "{err}");
    // a metric in another form than sweep's shortest f64 text
    let cells: Vec<&str> = last.split(',').collect();
    let metric = cells
        .iter()
        .position(|c| c.contains('.') && c.parse::<f64>().is_ok() && !c.contains('e'))
        .expect("a decimal metric");
    let mut other = cells.clone();
    let longer = format!("{}0", cells[metric]);
    other[metric] = &longer;
    let err = edited("metric.csv", good.replace(&last, &other.join(",")));
    assert!(
        err.contains("not what sweep writes for a run that ended"),
        "{err}"
    );
    // a number where a run that did not end has none
    let diverged = last.replacen(",ok,", ",diverged,", 1);
    let err = edited("diverged.csv", good.replace(&last, &diverged));
    assert!(err.contains("did not end (nothing)"), "{err}");
    // a header edited in both shards alike
    let header = good
        .lines()
        .find(|l| l.starts_with("sample,"))
        .expect("a header")
        .to_owned();
    let renamed = header.replacen("e_rms", "e_rmz", 1);
    for name in ["p0.csv", "p1.csv"] {
        let t = std::fs::read_to_string(d.join(name)).expect("shard");
        std::fs::write(d.join(format!("h-{name}")), t.replace(&header, &renamed)).expect("write");
    }
    let out = usm(&["merge", "h-p0.csv", "h-p1.csv", "-o", "out.csv"], d);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("is not the one its identity lines give"),
        "{err}"
    );
    // and the shards as written still merge
    let out = usm(&["merge", "p0.csv", "p1.csv", "-o", "out.csv"], d);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}
