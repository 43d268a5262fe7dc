//! `usm-cli`: runs ultrasonic-motor control scenarios, writes MCAP and CSV traces, prints
//! metrics, and compares controllers.
//!
//! Exit status: 0 on success, 2 for a bad scenario or bad arguments (nothing was simulated),
//! 1 when a file cannot be read or written or the simulation fails or diverges (`compare`: when
//! any controller diverges, after printing the others' metrics), 128 + the signal's number
//! when a signal stopped it (SIGHUP 129, SIGINT 130, SIGTERM 143: a run stops at its next
//! sample and removes its temporary files), 141 when stdout was closed by its reader (the
//! status of a program ended by SIGPIPE; nothing more is printed).
//!
//! Output: `--csv -` writes the CSV trace to stdout as it is produced; the report then goes to
//! stderr (and `--json`, which would share stdout with it, is refused). The MCAP trace needs a
//! file (`-o -` is refused). See `usm_cli::trace` for what happens to links, existing files and
//! paths that are not regular files.

use std::io::Write;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use clap::{Parser, Subcommand};
use usm_cli::parse::{self, Format, Override, ScenarioError, Source, WithScenario};
use usm_cli::report;
use usm_cli::runner::{self, RunError, RunOutcome, TraceTargets};
use usm_cli::scenario::{ControllerKind, Scenario};
use usm_cli::trace::{STDOUT, TraceError};

#[derive(Parser)]
#[command(
    name = "usm-cli",
    version,
    about = "Simulate ISMC-NN, ISMC and PID control of a piezoelectric ultrasonic motor",
    after_help = "Examples:\n  usm-cli run configs/paper.toml\n  usm-cli run configs/paper.toml --csv paper.csv --set controller.ismc-nn.k1=12\n  usm-cli compare configs/realistic.toml\n  usm-cli check configs/mismatch.toml\n\nExit status: 0 success; 1 a file cannot be read or written, or the simulation failed; 2 a bad\nscenario or bad arguments; 129, 130, 143 stopped by SIGHUP, SIGINT (Ctrl-C), SIGTERM (no trace\nis left); 141 stdout closed by its reader."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario, print its metrics and write its trace.
    #[command(
        after_help = "Example:\n  usm-cli run configs/paper.toml -o paper.mcap --csv paper.csv"
    )]
    Run {
        /// The scenario file (.toml or .json).
        scenario: PathBuf,
        /// The MCAP trace to write; default: the scenario's file stem with .mcap, here. A
        /// symbolic link is written through; a path that is not a regular file is refused.
        #[arg(short, long, value_name = "TRACE.mcap")]
        output: Option<PathBuf>,
        /// Also write the trace as CSV; `-`: to stdout, and the report goes to stderr.
        #[arg(long, value_name = "TRACE.csv")]
        csv: Option<PathBuf>,
        /// Write no MCAP file (--csv still writes its file).
        #[arg(long, conflicts_with = "output")]
        no_trace: bool,
        /// Print the metrics as JSON on stdout, for scripts.
        #[arg(long)]
        json: bool,
        /// Run this controller instead of the scenario's `controller.kind`.
        #[arg(long, value_enum)]
        controller: Option<ControllerKind>,
        /// Override a scenario field, e.g. `--set controller.ismc-nn.k1=12` (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        set: Vec<Override>,
    },
    /// Run one scenario under several controllers and print their metrics side by side.
    #[command(
        after_help = "Example:\n  usm-cli compare configs/paper.toml --controllers ismc-nn,ismc"
    )]
    Compare {
        /// The scenario file (.toml or .json).
        scenario: PathBuf,
        /// The controllers to run; default: each one the scenario has settings for.
        #[arg(long, value_enum, value_delimiter = ',')]
        controllers: Vec<ControllerKind>,
        /// Print the metrics as JSON on stdout, for scripts.
        #[arg(long)]
        json: bool,
        /// Override a scenario field (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        set: Vec<Override>,
    },
    /// Validate a scenario and print it fully resolved, every default filled in.
    Check {
        /// The scenario file (.toml or .json).
        scenario: PathBuf,
        /// Print the resolved scenario as JSON instead of TOML.
        #[arg(long)]
        json: bool,
        /// Override a scenario field (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        set: Vec<Override>,
    },
    /// Print the JSON Schema of a scenario file (what configs/scenario.schema.json holds).
    #[command(
        after_help = "Example:\n  usm-cli schema > configs/scenario.schema.json\n\nA scenario file whose first line is `#:schema ./scenario.schema.json` is completed and\nchecked as it is typed by editors that read Taplo's directive (VS Code's Even Better TOML)."
    )]
    Schema,
    /// Print the reference of a scenario section, variant or key: each field's type, unit,
    /// default and meaning.
    #[command(
        after_help = "Examples:\n  usm-cli describe\n  usm-cli describe reference.point-to-point\n  usm-cli describe plant.friction.karnopp\n  usm-cli describe controller.ismc-nn"
    )]
    Describe {
        /// A section, variant or key, e.g. `plant.friction.karnopp`; none: the top-level
        /// sections.
        #[arg(value_name = "KEY.PATH")]
        path: Option<String>,
    },
}

/// A failure and the exit status it gives.
struct Failure {
    code: u8,
    message: String,
}

impl Failure {
    fn scenario(err: ScenarioError, file: &Path) -> Self {
        Self {
            code: 2,
            message: err.in_file(file.display().to_string()).to_string(),
        }
    }

    fn run(err: RunError, file: &Path) -> Self {
        match err {
            RunError::Scenario(e) => Self::scenario(e, file),
            RunError::Interrupted { .. } => Self {
                code: signal_status(),
                message: err.to_string(),
            },
            // The CSV on stdout, whose reader has gone.
            RunError::Trace(TraceError::Io { source, .. })
                if source.kind() == std::io::ErrorKind::BrokenPipe =>
            {
                Self::closed_stdout()
            }
            other => Self {
                code: 1,
                message: other.to_string(),
            },
        }
    }

    fn usage(message: String) -> Self {
        Self { code: 2, message }
    }

    /// Stdout's reader has gone: end quietly with the status of a program ended by SIGPIPE.
    fn closed_stdout() -> Self {
        Self {
            code: 128 + SIGPIPE_NUMBER,
            message: String::new(),
        }
    }
}

/// SIGPIPE's number, for the status of a closed stdout.
const SIGPIPE_NUMBER: u8 = 13;

/// Set by SIGINT, SIGTERM or SIGHUP: a run stops at its next sample.
static STOP: AtomicBool = AtomicBool::new(false);
/// The number of the last of those signals caught, 0 for none.
static CAUGHT: AtomicUsize = AtomicUsize::new(0);
/// Set by SIGXFSZ, which is caught so that a write past the file size limit fails (and the run
/// cleans up) instead of ending the program.
static FILE_TOO_LARGE: AtomicBool = AtomicBool::new(false);

/// The exit status for the signal caught: 128 + its number (130 if none was recorded).
fn signal_status() -> u8 {
    match CAUGHT.load(Ordering::SeqCst) {
        0 => 130,
        n => u8::try_from(128 + n).unwrap_or(130),
    }
}

/// SIGINT, SIGTERM and SIGHUP stop a run at its next sample, so that its temporary trace
/// files are removed, and the program then exits with 128 + the signal's number. Where a
/// handler cannot be installed, the signal keeps its default action.
fn catch_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
    for signal in [SIGINT, SIGTERM, SIGHUP] {
        // The number first, so that the flag never stands without it.
        let Ok(number) = usize::try_from(signal) else {
            continue;
        };
        let _ = signal_hook::flag::register_usize(signal, &CAUGHT, number);
        let _ = signal_hook::flag::register(signal, &STOP);
    }
    let _ = signal_hook::flag::register(SIGXFSZ, &FILE_TOO_LARGE);
}

/// Writes `text` to stdout (or stderr, when stdout carries a trace); a closed stdout is
/// [`Failure::closed_stdout`], never a panic.
fn emit(text: &str, to_stderr: bool) -> Result<(), Failure> {
    let written = if to_stderr {
        let mut err = std::io::stderr().lock();
        err.write_all(text.as_bytes()).and_then(|()| err.flush())
    } else {
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes()).and_then(|()| out.flush())
    };
    match written {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Failure::closed_stdout()),
        Err(e) => Err(Failure {
            code: 1,
            message: format!(
                "cannot write to {}: {e}",
                if to_stderr { "stderr" } else { "stdout" }
            ),
        }),
    }
}

/// A line on stderr; a stderr that cannot be written to is let be.
fn note(text: &str) {
    let _ = writeln!(std::io::stderr(), "{text}");
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    catch_signals();
    match execute(cli.command, &STOP) {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            if !failure.message.is_empty() {
                note(&format!("error: {}", failure.message));
            }
            ExitCode::from(failure.code)
        }
    }
}

fn execute(command: Command, stop: &AtomicBool) -> Result<(), Failure> {
    let (path, set) = match &command {
        Command::Run { scenario, set, .. }
        | Command::Compare { scenario, set, .. }
        | Command::Check { scenario, set, .. } => (scenario.clone(), set.clone()),
        Command::Schema => return emit(&usm_cli::schema::scenario_schema_text(), false),
        Command::Describe { path } => {
            let text =
                usm_cli::schema::describe(path.as_deref().unwrap_or("")).map_err(Failure::usage)?;
            return emit(&text, false);
        }
    };
    let bytes = parse::read_scenario_file(&path).map_err(|e| Failure {
        // too large: a bad scenario (2); unreadable: an I/O failure (1)
        code: if matches!(e, parse::ReadError::TooLarge) {
            2
        } else {
            1
        },
        message: format!("cannot read the scenario {}: {e}", path.display()),
    })?;
    let task = Task {
        command,
        stem: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".to_owned()),
        base_dir: path.parent().map(Path::to_owned).unwrap_or_default(),
        file: path.clone(),
        stop,
    };
    parse::parse(&bytes, Format::from_path(&path), &set, task)
        .map_err(|e| Failure::scenario(e, &path))?
}

/// A command, to be carried out on the parsed scenario.
struct Task<'a> {
    command: Command,
    stem: String,
    base_dir: PathBuf,
    file: PathBuf,
    stop: &'a AtomicBool,
}

/// The same file, as far as can be told before it exists: the same file on the disk, or the
/// same path once symbolic links are followed (a trace is written through its links).
fn same_file(a: &Path, b: &Path) -> bool {
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b))
        && ma.dev() == mb.dev()
        && ma.ino() == mb.ino()
    {
        return true;
    }
    let (a, b) = (usm_cli::trace::final_path(a), usm_cli::trace::final_path(b));
    match (std::path::absolute(&a), std::path::absolute(&b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// Stops before a command when a signal came during the parse.
fn check_signal() -> Result<(), Failure> {
    if STOP.load(Ordering::SeqCst) {
        return Err(Failure {
            code: signal_status(),
            message: "interrupted before anything was run".to_owned(),
        });
    }
    Ok(())
}

impl WithScenario for Task<'_> {
    type Output = Result<(), Failure>;

    fn call<const N: usize>(self, mut scenario: Scenario<N>, source: &Source) -> Self::Output {
        // Only the name here: the runner resolves the other defaults for the controller that
        // runs (those depending on its sample time differ between controllers).
        if scenario.name.is_empty() {
            scenario.name.clone_from(&self.stem);
        }
        let file = &self.file;
        check_signal()?;
        match self.command {
            Command::Run {
                output,
                csv,
                no_trace,
                json,
                controller,
                ..
            } => {
                let kind = controller.unwrap_or(scenario.controller.kind);
                let stdout = Path::new(STDOUT);
                if output.as_deref() == Some(stdout) {
                    return Err(Failure::usage(
                        "-o -: the MCAP trace cannot go to stdout (an MCAP file is written \
                         with its index at the end and needs a file); give a file name, or \
                         --no-trace --csv - for the trace as CSV on stdout"
                            .to_owned(),
                    ));
                }
                let csv_on_stdout = csv.as_deref() == Some(stdout);
                if csv_on_stdout && json {
                    return Err(Failure::usage(
                        "--csv - and --json would both write to stdout: write the CSV to a \
                         file, or leave out --json (with --csv -, the report goes to stderr)"
                            .to_owned(),
                    ));
                }
                let mcap = if no_trace {
                    None
                } else {
                    Some(output.unwrap_or_else(|| PathBuf::from(format!("{}.mcap", self.stem))))
                };
                for out in mcap.iter().chain(csv.iter().filter(|_| !csv_on_stdout)) {
                    if same_file(out, file) {
                        return Err(Failure::usage(format!(
                            "the trace {} would overwrite the scenario file",
                            out.display()
                        )));
                    }
                }
                if let (Some(m), Some(c)) = (&mcap, &csv)
                    && same_file(m, c)
                {
                    return Err(Failure::usage(format!(
                        "the MCAP and the CSV trace are both {}: give them different names",
                        m.display()
                    )));
                }
                let targets = TraceTargets { mcap, csv };
                let outcome =
                    runner::run(&scenario, source, kind, &self.base_dir, &targets, self.stop)
                        .map_err(|e| Failure::run(e, file))?;
                warn_faults(&outcome);
                emit(&run_report(&scenario.name, &outcome, json), csv_on_stdout)
            }
            Command::Compare {
                controllers, json, ..
            } => {
                let kinds = if controllers.is_empty() {
                    available(&scenario)
                } else {
                    controllers
                };
                // Check every controller before running any.
                for &kind in &kinds {
                    runner::check(&scenario, source, kind, &self.base_dir)
                        .map_err(|e| Failure::scenario(e, file))?;
                }
                // A controller that diverges does not stop the others: their results are
                // printed, the diverged one named with its time, and the exit status is 1.
                let mut outcomes = Vec::new();
                let mut diverged = Vec::new();
                for &kind in &kinds {
                    match runner::run(
                        &scenario,
                        source,
                        kind,
                        &self.base_dir,
                        &TraceTargets::default(),
                        self.stop,
                    ) {
                        Ok(outcome) => {
                            warn_faults(&outcome);
                            outcomes.push(outcome);
                        }
                        Err(err @ RunError::Diverged { t, .. }) => {
                            diverged.push((kind, t, err.to_string()))
                        }
                        Err(err) => return Err(Failure::run(err, file)),
                    }
                }
                emit(
                    &compare_report(&scenario.name, &outcomes, &diverged, json),
                    false,
                )?;
                match diverged.len() {
                    0 => Ok(()),
                    n => Err(Failure {
                        code: 1,
                        message: diverged
                            .iter()
                            .map(|(kind, _, message)| format!("{kind}: {message}"))
                            .chain([format!("{n} of {} controllers diverged", kinds.len())])
                            .collect::<Vec<_>>()
                            .join("\nerror: "),
                    }),
                }
            }
            Command::Schema | Command::Describe { .. } => Ok(()),
            Command::Check { json, .. } => {
                for kind in available(&scenario) {
                    runner::check(&scenario, source, kind, &self.base_dir)
                        .map_err(|e| Failure::scenario(e, file))?;
                }
                scenario.resolve(&self.stem, &self.base_dir);
                let text = if json {
                    serde_json::to_string_pretty(&scenario).map_err(|e| Failure {
                        code: 1,
                        message: e.to_string(),
                    })?
                } else {
                    let text = toml::to_string(&scenario).map_err(|e| Failure {
                        code: 1,
                        message: e.to_string(),
                    })?;
                    let value = serde_json::to_value(&scenario).map_err(|e| Failure {
                        code: 1,
                        message: e.to_string(),
                    })?;
                    usm_cli::schema::annotate_toml(&text, &value)
                };
                emit(&format!("{text}\n"), false)
            }
        }
    }
}

/// The controllers a scenario has settings for, its own kind first.
fn available<const N: usize>(scenario: &Scenario<N>) -> Vec<ControllerKind> {
    let mut kinds = vec![scenario.controller.kind];
    let has_ismc = scenario.controller.ismc_nn.is_some();
    for (kind, present) in [
        (ControllerKind::IsmcNn, has_ismc),
        (ControllerKind::Ismc, has_ismc),
        (ControllerKind::Pid, scenario.controller.pid.is_some()),
    ] {
        if present && !kinds.contains(&kind) {
            kinds.push(kind);
        }
    }
    kinds
}

/// A run in which the controller output its safe value is not a normal run: say so.
fn warn_faults(outcome: &RunOutcome) {
    let m = &outcome.metrics;
    if m.faults > 0 {
        note(&format!(
            "warning: {}: the controller output its safe value at {} of {} samples \
             (a non-finite or missing measurement, or a numeric fault)",
            outcome.kind, m.faults, m.samples
        ));
    }
}

/// The report of a run: its metrics as a table, or as JSON for scripts.
fn run_report(name: &str, outcome: &RunOutcome, json: bool) -> String {
    if json {
        let value = serde_json::json!({
            "scenario": name,
            "controller": outcome.kind.name(),
            "metrics": outcome.metrics,
            "trace": outcome.mcap,
            "csv": outcome.csv,
        });
        return format!("{value:#}\n");
    }
    let mut text = format!(
        "{name}: {}, {} samples\n\n",
        outcome.kind, outcome.metrics.samples
    );
    text.push_str(&report::table(&[(outcome.kind.name(), &outcome.metrics)]));
    for (what, path) in [("trace", &outcome.mcap), ("csv", &outcome.csv)] {
        if let Some(path) = path {
            let shown = if path == Path::new(STDOUT) {
                "stdout".to_owned()
            } else {
                path.display().to_string()
            };
            text.push_str(&format!(
                "\n{what}: {shown} ({} records)\n",
                outcome.records
            ));
        }
    }
    text
}

/// The report of a comparison: the controllers' metrics side by side, or as JSON;
/// `diverged`: the controllers whose runs diverged, with the time (s) and the message.
fn compare_report(
    name: &str,
    outcomes: &[RunOutcome],
    diverged: &[(ControllerKind, f64, String)],
    json: bool,
) -> String {
    if json {
        let results: Vec<_> = outcomes
            .iter()
            .map(|o| serde_json::json!({ "controller": o.kind.name(), "metrics": o.metrics }))
            .chain(diverged.iter().map(|(kind, t, message)| {
                serde_json::json!({
                    "controller": kind.name(),
                    "diverged": { "t": t, "message": message },
                })
            }))
            .collect();
        let value = serde_json::json!({ "scenario": name, "results": results });
        return format!("{value:#}\n");
    }
    let columns: Vec<(&str, &usm_cli::metrics::Metrics)> = outcomes
        .iter()
        .map(|o| (o.kind.name(), &o.metrics))
        .collect();
    let mut text = format!("{name}\n\n");
    if !columns.is_empty() {
        text.push_str(&report::table(&columns));
    }
    for (kind, t, _) in diverged {
        text.push_str(&format!("\n{kind}: diverged at t = {t} s (no metrics)\n"));
    }
    text
}
