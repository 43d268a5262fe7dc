//! The `sweep` and `merge` subcommands' arguments and what they do, for the binary: it parses
//! the arguments, calls [`sweep`] or [`merge`] and prints the text returned.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use crate::parse::{self, Format, Override};
use crate::scenario::ControllerKind;
use crate::trace::WholeFile;

use super::{Plan, Shard, SweepError, SweepFlags, shard_from_env};

/// `usm-cli sweep`'s arguments.
#[derive(Clone, Debug, clap::Args)]
pub struct SweepArgs {
    /// The scenario file (.toml or .json); its `[sweep]` section, if any, gives the defaults
    /// of the flags below.
    pub scenario: PathBuf,
    /// Monte Carlo samples; default: `[sweep] samples`, else 100. With --grid: the grid's
    /// size, which need not be given.
    #[arg(long, value_name = "N")]
    pub samples: Option<u64>,
    /// Seed of the parameters' draws; default: `[sweep] seed`, else 0. Each sample still runs
    /// with the scenario's own `seed` (its noise); vary it with `--vary seed=[0,1,2,3]`.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Vary a setting (repeatable): uniform(a,b), normal(mean,std), log-uniform(a,b) with
    /// 0 < a <= b, or a list `[v1,v2,...]`; bounds with % are relative to the scenario's value,
    /// e.g. `--vary plant.b0=uniform(-20%,+20%)`. Replaces the `[sweep.vary]` entry of its key.
    #[arg(long = "vary", value_name = "KEY.PATH=DIST")]
    pub vary: Vec<String>,
    /// Override a scenario field in every sample (repeatable), as `run --set`.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<Override>,
    /// The controllers each sample runs under; default: `[sweep] controllers`, else every one
    /// the scenario has settings for.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub controllers: Vec<ControllerKind>,
    /// Enumerate every combination of the varied lists (the first key varying slowest)
    /// instead of drawing at random; every distribution must be a list.
    #[arg(long)]
    pub grid: bool,
    /// Run only the K-th (0-based) of N disjoint parts of the samples, for `merge`; default,
    /// in a Slurm array task: K = SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN,
    /// N = SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Write every sample's values and every controller's metrics to this CSV file (whole, or
    /// not at all when the sweep fails or is stopped).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Print the summary as JSON on stdout, for scripts.
    #[arg(long)]
    pub json: bool,
    /// Draw the distributions of e_ss, e_rms and u_tv per controller into this folder, as
    /// `DIR/<scenario>-sweep-<metric>.svg` (a new folder is created when its parent exists).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Worker threads; default: RAYON_NUM_THREADS (a whole number; 0: one per CPU), else one
    /// per CPU. The results are the same for any number.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
}

/// `usm-cli merge`'s arguments.
#[derive(Clone, Debug, clap::Args)]
pub struct MergeArgs {
    /// The CSV files of every shard of one sweep (`sweep --shard K/N --csv FILE`), in any
    /// order.
    #[arg(required = true, value_name = "FILES")]
    pub files: Vec<PathBuf>,
    /// The merged CSV file: the bytes `sweep --csv` writes for the whole sweep.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
}

/// The help text after `sweep`'s options.
pub const SWEEP_HELP: &str = "Sample i's values come from a generator seeded by (--seed, i) only, and the\n\
results are collected in sample order: the output is the same for any number of threads\n\
and shards. Every sample runs with the scenario's own `seed` (its sensor and disturbance\n\
noise). Every sample is checked before anything runs; a run that diverges or fails is\n\
recorded as such and the sweep goes on (exit status 0).\n\n\
Percentiles are nearest-rank (p of n values: the ceil(p n / 100)-th smallest), over the\n\
runs that ended. A sample's winner is the controller with the lowest e_ss among those\n\
whose run ended; an exact tie is counted apart.\n\n\
Examples:\n  \
usm-cli sweep configs/sweep.toml --csv sweep.csv\n  \
usm-cli sweep configs/paper.toml --samples 50 --vary 'plant.b0=uniform(-20%,+20%)'\n  \
usm-cli sweep configs/realistic.toml --grid --vary 'controller.ismc-nn.xi1=[800,1000,1200]' \\\n      --vary 'seed=[0,1,2,3]'\n  \
usm-cli sweep configs/sweep.toml --shard 0/4 --csv part-0.csv\n\n\
Exit status: 0 done; 1 a file cannot be read or written; 2 a bad scenario, flag or\n\
distribution (nothing was run); 129, 130, 143 stopped by a signal (no file is left).";

/// The help text after `merge`'s options.
pub const MERGE_HELP: &str = "A shard's CSV file starts with the sweep's identity,\n  \
    # usm-cli sweep <id> samples=N\n\
followed by lines describing the sweep (# scenario ..., # vary ...), the same in every shard\n\
and in the whole sweep's file; then `# shard K/N samples A..B`, in a shard's file only;\n\
then the header and one row per sample, whose first cell is the sample's index. The id is\n\
a hash of all that defines the sweep: the scenario after --set, the variations, the mode,\n\
seed, sample count and controllers.\n\n\
merge checks that every file is a shard of the same sweep, that each part 0..N-1 is given\n\
exactly once and holds the rows of its samples, and writes the first lines, the header\n\
and the rows in sample order: exactly the file `sweep --csv` writes without --shard. The\n\
output is written whole or not at all.\n\n\
Example:\n  \
for k in 0 1 2 3; do usm-cli sweep configs/sweep.toml --shard $k/4 --csv part-$k.csv; done\n  \
usm-cli merge part-*.csv -o sweep.csv";

/// A progress bar on stderr, drawn only when stderr is a terminal, from one second after the
/// start: over the samples while they are checked, then over the runs; cleared when dropped.
struct Bar {
    bar: Option<indicatif::ProgressBar>,
    started: Instant,
}

impl Bar {
    fn new() -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::hidden())
        });
        Self {
            bar,
            started: Instant::now(),
        }
    }

    /// Starts a phase of `total` steps, each a `unit` ("samples", "runs").
    fn phase(&self, prefix: &str, total: u64, unit: &str) {
        if let Some(bar) = &self.bar {
            let style = indicatif::ProgressStyle::with_template(&format!(
                "{{prefix}} {{wide_bar}} {{percent:>3}}% of {{human_len}} {unit}, {{eta}} left"
            ))
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_prefix(prefix.to_owned());
            bar.set_length(total);
            bar.reset();
        }
    }

    /// A line on stderr, with the bar (if drawn) out of its way.
    fn note(&self, text: &str) {
        let write = || {
            let _ = writeln!(std::io::stderr(), "{text}");
        };
        match &self.bar {
            Some(bar) => bar.suspend(write),
            None => write(),
        }
    }

    fn update(&self, done: u64) {
        if let Some(bar) = &self.bar {
            if bar.is_hidden() && self.started.elapsed() >= Duration::from_secs(1) {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
            bar.set_position(done);
        }
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// Whether `a` and `b` are the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    let a = crate::trace::final_path(a);
    match (std::fs::metadata(&a), std::fs::metadata(b)) {
        (Ok(ma), Ok(mb)) => ma.dev() == mb.dev() && ma.ino() == mb.ino(),
        _ => false,
    }
}

/// Whether `a` and `b` name the same place: the same existing file or folder, or the same
/// absolute path (for names that do not exist yet).
fn same_path(a: &Path, b: &Path) -> bool {
    let absolute = |p: &Path| {
        std::path::absolute(p)
            .map(|p| p.components().collect::<PathBuf>())
            .ok()
    };
    same_file(a, b) || matches!((absolute(a), absolute(b)), (Some(x), Some(y)) if x == y)
}

/// A CSV output (`flag` names it) that cannot be created, in the words of a CSV file rather
/// than of a trace.
fn output_error(flag: &str, e: crate::trace::TraceError) -> SweepError {
    match e {
        crate::trace::TraceError::Target { path, reason } => SweepError::Io(format!(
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
/// name in an existing one. Returns the figures' paths, in [`super::SweepResult::distributions`]'
/// order, and whether the folder is to be created.
fn plot_paths(dir: &Path, stem: &str) -> Result<(Vec<PathBuf>, bool), SweepError> {
    let create = match crate::trace::output_folder(dir) {
        Ok(create) => create,
        Err(crate::trace::FolderProblem::NotAFolder) => {
            return Err(SweepError::Io(format!(
                "--plot {}: it is not a folder; the figures are written into a folder (an \
                 existing one, or a new one in an existing folder)",
                dir.display()
            )));
        }
        Err(crate::trace::FolderProblem::NoParent(parent)) => {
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
            crate::plot::files::check_target(path).map_err(|e| plot_error(&e))?;
        }
    }
    Ok((paths, create))
}

fn plot_error(e: &crate::plot::PlotError) -> SweepError {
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
    result: &super::SweepResult,
    dir: &Path,
    paths: &[PathBuf],
    create: bool,
) -> Result<Vec<&'static str>, SweepError> {
    use crate::plot::{DEFAULT_SIZE, ImageFormat, files, render_distribution};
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

/// Reads a file named on the command line: too large is bad input, unreadable an I/O error.
fn read_scenario(path: &Path) -> Result<Vec<u8>, SweepError> {
    parse::read_scenario_file(path).map_err(|e| {
        let message = format!("cannot read the scenario {}: {e}", path.display());
        match e {
            parse::ReadError::TooLarge => SweepError::Usage(message),
            parse::ReadError::Io(_) => SweepError::Io(message),
        }
    })
}

/// Runs `usm-cli sweep`: returns what goes to stdout (the table, or the JSON summary), after
/// writing the CSV file if asked. `stop` is the binary's signal flag.
pub fn sweep(args: SweepArgs, stop: &AtomicBool) -> Result<String, SweepError> {
    let shard = match args.shard {
        Some(shard) => Some(shard),
        None => shard_from_env(|k| std::env::var(k).ok()).map_err(SweepError::Usage)?,
    };
    let bytes = read_scenario(&args.scenario)?;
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
    let csv = match &args.csv {
        Some(path) if path.as_os_str() == "-" => {
            return Err(SweepError::Usage(
                "--csv -: the sweep's CSV goes to a file (stdout carries the summary); give a \
                 file name"
                    .to_owned(),
            ));
        }
        Some(path) if same_file(path, &args.scenario) => {
            return Err(SweepError::Usage(format!(
                "--csv {}: it would overwrite the scenario file",
                path.display()
            )));
        }
        Some(path) => {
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
            let mut inputs: Vec<(&str, &Path)> = vec![("the scenario", &args.scenario)];
            if let Some(csv) = &args.csv {
                inputs.push(("the CSV file", csv));
            }
            crate::plot::files::check_inputs(&paths, &inputs).map_err(|e| plot_error(&e))?;
            Some((dir.clone(), paths, create))
        }
        None => None,
    };
    let range = plan.range();
    let result = {
        let bar = Bar::new();
        let work = || {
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
            let _ = writeln!(std::io::stderr(), "{line}");
        } else {
            text.push_str(&format!("{line}\n"));
        }
    }
    Ok(text)
}

/// Runs `usm-cli merge`: writes the merged file; returns a line for stdout.
pub fn merge(args: MergeArgs) -> Result<String, SweepError> {
    let mut files = Vec::with_capacity(args.files.len());
    for path in &args.files {
        if same_file(&args.output, path) {
            return Err(SweepError::Usage(format!(
                "merge -o {}: it is one of the shard files being merged; give another name",
                args.output.display()
            )));
        }
        let text = std::fs::read(path)
            .map_err(|e| SweepError::Io(format!("cannot read {}: {e}", path.display())))?;
        let text = String::from_utf8(text).map_err(|_| {
            SweepError::Usage(format!(
                "{}: not a sweep's CSV file (it is not UTF-8 text)",
                path.display()
            ))
        })?;
        files.push((path.display().to_string(), text));
    }
    let merged = super::merge::merge(&files)?;
    let out = WholeFile::create(&args.output).map_err(|e| output_error("merge -o", e))?;
    out.write(merged.as_bytes())
        .map_err(|e| SweepError::Io(e.to_string()))?;
    Ok(format!(
        "merged {} shards into {}\n",
        files.len(),
        args.output.display()
    ))
}
