//! `usm-cli sweep`: a scenario over many samples of its settings, under several controllers;
//! the summary printed, the CSV table and the figures written whole or not at all.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use usm_scenario::parse::{self, Format};
use usm_sim::trace::WholeFile;
use usm_studies::sweep::{Plan, SweepError, SweepFlags, SweepResult, shard_from_env};

use crate::cli::SweepArgs;
use crate::inputs::{Inputs, same_path};
use crate::output::{Failure, emit};
use crate::progress::SweepBar;
use crate::render;
use crate::signals::{Signals, unless_stopped};

/// Runs `args`, then prints the summary (the table, or JSON).
pub fn sweep(args: SweepArgs, signals: &Signals) -> Result<(), Failure> {
    let text = run_sweep(args, signals.stop()).map_err(|e| failure(e, signals))?;
    emit(&text, false)
}

/// The exit status of a failed sweep or merge: 2 bad input, 1 I/O, 128 + the signal.
pub(super) fn failure(err: SweepError, signals: &Signals) -> Failure {
    let code = match &err {
        SweepError::Usage(_) => 2,
        SweepError::Io(_) => 1,
        SweepError::Interrupted(_) => signals.status(),
    };
    Failure {
        code,
        message: err.to_string(),
    }
}

/// A CSV output (`flag` names it) that cannot be created, in the words of a CSV file rather
/// than of a trace.
pub(super) fn output_error(flag: &str, e: usm_sim::trace::TraceError) -> SweepError {
    match e {
        usm_sim::trace::TraceError::Target { path, reason } => SweepError::Io(format!(
            "{flag} {path}: cannot write the CSV file there: {}",
            reason
                .replace(
                    "a trace is written to a regular file or a new name (it was left as it is; \
                     `--csv -` writes the CSV to stdout)",
                    "the CSV is written to a regular file or a new name (it was left as it is)",
                )
                .replace("trace.mcap", "sweep.csv")
        )),
        other => SweepError::Io(other.to_string()),
    }
}

/// The folder of `sweep --plot`, checked before anything runs: an existing folder, or a new
/// name in an existing one. Returns the figures' paths, in [`SweepResult::distributions`]'
/// order, and whether the folder is to be created.
fn plot_paths(dir: &Path, stem: &str) -> Result<(Vec<PathBuf>, bool), SweepError> {
    let create = match usm_sim::trace::output_folder(dir) {
        Ok(create) => create,
        Err(usm_sim::trace::FolderProblem::NotAFolder) => {
            return Err(SweepError::Io(format!(
                "--plot {}: it is not a folder; the figures are written into a folder (an \
                 existing one, or a new one in an existing folder)",
                dir.display()
            )));
        }
        Err(usm_sim::trace::FolderProblem::NoParent(parent)) => {
            return Err(SweepError::Io(format!(
                "--plot {}: neither it nor the folder {} it would be created in exists",
                dir.display(),
                parent.display()
            )));
        }
    };
    let paths: Vec<PathBuf> = ["e_ss", "e_rms", "u_tv"]
        .iter()
        .map(|m| dir.join(format!("{stem}-sweep-{m}.svg")))
        .collect();
    if !create {
        for path in &paths {
            render::files::check_target(path).map_err(|e| plot_error(&e))?;
        }
    }
    Ok((paths, create))
}

fn plot_error(e: &render::PlotError) -> SweepError {
    if e.is_usage() {
        SweepError::Usage(e.to_string())
    } else {
        SweepError::Io(e.to_string())
    }
}

/// Draws the sweep's distributions into `paths` (see [`plot_paths`]), all or none; a folder
/// created for them is removed again if they cannot be written. Returns the metrics left out
/// because no run scored them.
fn write_plots(
    result: &SweepResult,
    dir: &Path,
    paths: &[PathBuf],
    create: bool,
) -> Result<Vec<&'static str>, SweepError> {
    use render::{DEFAULT_SIZE, ImageFormat, files, render_distribution};
    let mut files_out = Vec::new();
    let mut skipped = Vec::new();
    for (d, path) in result.distributions().iter().zip(paths) {
        // A metric no run scored (e_ss of runs that end before t_settle) has no figure.
        if d.groups
            .iter()
            .all(|(_, v)| !v.iter().any(|x| x.is_finite()))
        {
            skipped.push(d.metric);
            continue;
        }
        let bytes = render_distribution(
            &d.title,
            d.value_label,
            &d.groups,
            ImageFormat::Svg,
            DEFAULT_SIZE,
        )
        .map_err(|e| plot_error(&e))?;
        files_out.push((path.clone(), bytes));
    }
    if files_out.is_empty() {
        return Ok(skipped);
    }
    if create {
        std::fs::create_dir(dir).map_err(|e| {
            SweepError::Io(format!("cannot create the folder {}: {e}", dir.display()))
        })?;
    }
    files::write_all(files_out).map(|_| skipped).map_err(|e| {
        if create {
            let _ = std::fs::remove_dir(dir);
        }
        plot_error(&e)
    })
}

/// The thread count `RAYON_NUM_THREADS` asks for (`value`): none when unset, empty or 0 (one
/// per CPU, as rayon reads it); anything but a whole number up to 65535 is refused, where
/// rayon would ignore it without a word.
fn rayon_threads(value: Option<std::ffi::OsString>) -> Result<Option<u16>, SweepError> {
    let Some(value) = value else {
        return Ok(None);
    };
    let text = value.to_string_lossy();
    match text.trim().parse::<u16>() {
        Ok(0) => Ok(None),
        Ok(n) => Ok(Some(n)),
        Err(_) if text.trim().is_empty() => Ok(None),
        Err(_) => Err(SweepError::Usage(format!(
            "RAYON_NUM_THREADS = {text:?}: expected a whole number of worker threads, 1 to \
             65535 (0 or unset: one per CPU); unset it or give --threads N"
        ))),
    }
}

/// Reads a file named on the command line: too large is bad input, unreadable an I/O error;
/// a signal (`stop`) ends a read that blocks.
fn read_scenario(path: &Path, stop: &AtomicBool) -> Result<Vec<u8>, SweepError> {
    let owned = path.to_owned();
    let read = unless_stopped(stop, move || parse::read_scenario_file(&owned))
        .map_err(|e| SweepError::Io(format!("cannot start the thread for the read: {e}")))?
        .ok_or_else(|| {
            SweepError::Interrupted(format!(
                "interrupted while reading the scenario {}",
                path.display()
            ))
        })?;
    read.map_err(|e| {
        let message = format!("cannot read the scenario {}: {e}", path.display());
        match e {
            parse::ReadError::TooLarge => SweepError::Usage(message),
            parse::ReadError::Io(_) => SweepError::Io(message),
        }
    })
}

/// A sweep estimated to take longer than this (s) says so before it starts: an hour.
const LONG_SWEEP_SECONDS: f64 = 3600.0;

/// The warning of a sweep of `samples` samples that will take about `estimate.total`.
fn long_sweep_warning(estimate: &usm_studies::sweep::Estimate, samples: u64) -> String {
    let total = estimate.total;
    let (amount, unit) = if total >= 2.0 * 86_400.0 {
        (total / 86_400.0, "days")
    } else {
        (total / 3600.0, "h")
    };
    format!(
        "warning: this sweep will take about {amount:.1} {unit}: {samples} samples at about {} \
         ms each (every controller, timed on the first sample's first {} s) on {} worker \
         thread{}; run fewer with --samples, or split it with --shard K/N (on Slurm: \
         docs/sweeps.md)",
        // three significant digits
        format!("{:.2e}", estimate.per_sample * 1e3)
            .parse::<f64>()
            .map_or_else(|_| "?".to_owned(), |ms| ismc_nn::Number(ms).to_string()),
        usm_studies::sweep::PROBE_SECONDS,
        estimate.threads,
        if estimate.threads == 1 { "" } else { "s" }
    )
}

/// Runs `usm-cli sweep`: returns what goes to stdout (the table, or the JSON summary), after
/// writing the CSV file if asked. `stop` is the binary's signal flag.
fn run_sweep(args: SweepArgs, stop: &AtomicBool) -> Result<String, SweepError> {
    let shard = match args.shard {
        Some(shard) => Some(shard),
        None => shard_from_env(|k| std::env::var(k).ok()).map_err(SweepError::Usage)?,
    };
    let bytes = read_scenario(&args.scenario, stop)?;
    let flags = SweepFlags {
        samples: args.samples,
        seed: args.seed,
        vary: args.vary,
        controllers: args.controllers,
        grid: args.grid,
        shard,
    };
    let plan = Plan::new(
        &bytes,
        Format::from_path(&args.scenario),
        &args.scenario,
        &args.set,
        &flags,
    )?;
    let mut inputs = Inputs::new().with("the scenario file", &args.scenario);
    if let Some(reference) = &plan.reference {
        inputs.push("the scenario's CSV reference (`reference.path`)", reference);
    }
    let csv = match &args.csv {
        Some(path) if path.as_os_str() == "-" => {
            return Err(SweepError::Usage(
                "--csv -: the sweep's CSV goes to a file (stdout carries the summary); give a \
                 file name"
                    .to_owned(),
            ));
        }
        Some(path) => {
            inputs
                .check("sweep --csv", path)
                .map_err(SweepError::Usage)?;
            if let Some(dir) = &args.plot
                && same_path(path, dir)
            {
                return Err(SweepError::Usage(format!(
                    "--csv {} and --plot {}: the same path, for a file and a folder; give the \
                     CSV file another name (or put it inside the folder)",
                    path.display(),
                    dir.display()
                )));
            }
            Some((
                path.clone(),
                WholeFile::create(path).map_err(|e| output_error("--csv", e))?,
            ))
        }
        None => None,
    };
    let plots = match &args.plot {
        Some(dir) => {
            let stem = args.scenario.file_stem().map_or_else(
                || "scenario".to_owned(),
                |s| s.to_string_lossy().into_owned(),
            );
            let (paths, create) = plot_paths(dir, &stem)?;
            if let Some(csv) = &args.csv {
                inputs.push("the CSV file", csv);
            }
            render::files::check_inputs(&paths, &inputs).map_err(|e| plot_error(&e))?;
            Some((dir.clone(), paths, create))
        }
        None => None,
    };
    let range = plan.range();
    let result = {
        let bar = SweepBar::new();
        let work = || {
            if let Some(estimate) = plan.estimate(rayon::current_num_threads(), stop)
                && estimate.total > LONG_SWEEP_SECONDS
            {
                bar.note(&long_sweep_warning(&estimate, range.end - range.start));
            }
            bar.phase("checking", plan.samples, "samples");
            plan.check(stop, &|done| bar.update(done))?;
            // as `run`, warnings only for a scenario that can run
            for warning in &plan.warnings {
                bar.note(&format!("warning: {warning}"));
            }
            let runs = (range.end - range.start) * plan.controllers.len() as u64;
            bar.phase("sweep", runs, "runs");
            plan.run(stop, &|done| bar.update(done))
        };
        let threads = match args.threads {
            Some(n) => Some(n),
            None => rayon_threads(std::env::var_os("RAYON_NUM_THREADS"))?,
        };
        match threads {
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(usize::from(n))
                .build()
                .map_err(|e| SweepError::Io(format!("cannot start {n} worker threads: {e}")))?
                .install(work),
            None => work(),
        }?
    };
    let mut text = if args.json {
        result.json()
    } else {
        result.table()
    };
    let skipped = match &plots {
        Some((dir, paths, create)) => write_plots(&result, dir, paths, *create)?,
        None => Vec::new(),
    };
    if let Some((path, file)) = csv {
        file.write(result.csv().as_bytes())
            .map_err(|e| SweepError::Io(e.to_string()))?;
        if !args.json {
            text.push_str(&format!(
                "\ncsv: {} ({} samples)\n",
                path.display(),
                result.rows.len()
            ));
        }
    }
    if let Some((_, paths, _)) = &plots {
        let names: Vec<String> = ["e_ss", "e_rms", "u_tv"]
            .iter()
            .zip(paths)
            .filter(|(metric, _)| !skipped.contains(metric))
            .map(|(_, p)| p.display().to_string())
            .collect();
        let mut line = if names.is_empty() {
            format!("figures: none (no run scored {})", skipped.join(", "))
        } else {
            format!("figures: {}", names.join(", "))
        };
        if !skipped.is_empty() && !names.is_empty() {
            line.push_str(&format!(
                " (none for {}: no run scored it)",
                skipped.join(", ")
            ));
        }
        if args.json {
            // stdout holds the JSON alone
            crate::output::note(&line);
        } else {
            text.push_str(&format!("{line}\n"));
        }
    }
    Ok(text)
}
