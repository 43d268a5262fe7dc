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
//! paths that are not regular files. `compare -o DIR` (and `--csv DIR`) writes each controller's
//! trace as `DIR/<scenario>-<controller>.mcap` (`.csv`), all of them or none.
//!
//! Progress: a run longer than a second shows a bar on stderr when stderr is a terminal (never
//! in a pipe or a file), cleared before anything else is printed.

use std::io::{IsTerminal, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};
use usm_cli::parse::{self, Format, Override, ScenarioError, Source, WithScenario};
use usm_cli::report;
use usm_cli::runner::{self, RunError, RunOutcome, TraceTargets};
use usm_cli::scenario::{ControllerKind, Scenario};
use usm_cli::trace::{FolderProblem, STDOUT, TraceError};

mod plot_cmd;

#[derive(Parser)]
#[command(
    name = "usm-cli",
    version,
    about = "Simulate ISMC-NN, ISMC and PID control of a piezoelectric ultrasonic motor",
    after_help = "Examples:\n  usm-cli run configs/paper.toml\n  usm-cli run configs/paper.toml --csv paper.csv --set controller.ismc-nn.k1=12\n  usm-cli compare configs/realistic.toml\n  usm-cli check configs/mismatch.toml\n  usm-cli describe plant.friction.karnopp\n  usm-cli analyze configs/realistic.toml\n  usm-cli run configs/paper.toml --plot figures\n  usm-cli fit --vs auto --plot fit.svg\n  usm-cli sweep configs/sweep.toml --csv sweep.csv --plot figures\n\nExit status: 0 success; 1 a file cannot be read or written, or the simulation failed or\ndiverged; 2 a bad scenario or bad arguments; 129, 130, 143 stopped by SIGHUP, SIGINT (Ctrl-C),\nSIGTERM (no trace is left); 141 stdout closed by its reader."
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
        /// Also draw the run's figures (as `usm-cli plot` does) into this folder:
        /// DIR/<scenario>-tracking.svg, -error, -control, -friction, -weights, -km.
        #[arg(long, value_name = "DIR")]
        plot: Option<PathBuf>,
        /// The figures' format with --plot.
        #[arg(long, value_enum, default_value_t = usm_cli::plot::ImageFormat::Svg, requires = "plot")]
        plot_format: usm_cli::plot::ImageFormat,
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
        after_help = "Examples:\n  usm-cli compare configs/paper.toml --controllers ismc-nn,ismc\n  usm-cli compare configs/paper.toml -o traces --csv traces"
    )]
    Compare {
        /// The scenario file (.toml or .json).
        scenario: PathBuf,
        /// The controllers to run; default: each one the scenario has settings for.
        #[arg(long, value_enum, value_delimiter = ',')]
        controllers: Vec<ControllerKind>,
        /// Write each controller's MCAP trace into this folder, as
        /// DIR/<scenario>-<controller>.mcap; a new folder is created when its parent exists.
        /// All or nothing: the traces appear together once every controller has run, and none
        /// if one fails or diverges.
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Also write each controller's trace as CSV into this folder (it may be that of -o),
        /// as DIR/<scenario>-<controller>.csv; all or nothing with the MCAP traces.
        #[arg(long, value_name = "DIR")]
        csv: Option<PathBuf>,
        /// Also draw the controllers' errors, positions and controls overlaid into this
        /// folder: DIR/<scenario>-compare-error.svg, -compare-tracking, -compare-control.
        #[arg(long, value_name = "DIR")]
        plot: Option<PathBuf>,
        /// The figures' format with --plot.
        #[arg(long, value_enum, default_value_t = usm_cli::plot::ImageFormat::Svg, requires = "plot")]
        plot_format: usm_cli::plot::ImageFormat,
        /// Print the metrics as JSON on stdout, for scripts.
        #[arg(long)]
        json: bool,
        /// Override a scenario field (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        set: Vec<Override>,
    },
    /// The linear sampled loop of a scenario's controller: its closed-loop poles, its gain and
    /// phase margins at the plant input and its sensitivity peak.
    #[command(
        after_help = "The loop: the controller's nominal model with a zero-order hold at its Ts, the\nsensor's and actuator's delays, the velocity estimator, the controller's integral\nas it runs; ISMC-NN and ISMC with km = 0 and W frozen (their linear part); no\nlimits, friction or noise. An unstable loop is reported as such (exit status 0).\n\nExample:\n  usm-cli analyze configs/paper.toml --json"
    )]
    Analyze {
        /// The scenario file (.toml or .json).
        scenario: PathBuf,
        /// Analyse this controller instead of the scenario's `controller.kind`.
        #[arg(long, value_enum)]
        controller: Option<ControllerKind>,
        /// Print the analysis as JSON on stdout, for scripts.
        #[arg(long)]
        json: bool,
        /// Override a scenario field (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        set: Vec<Override>,
    },
    /// Draw the figures of an MCAP trace: tracking, error, control, friction against the
    /// network's estimate, weights W and gain km, and the composite law's excitation and
    /// prediction error (those its controller has).
    #[command(
        after_help = "Files: DIR/<trace-stem>-<figure>.svg (or .png), <figure> one of tracking, error,\ncontrol, friction, weights, km, excitation, prediction-error; written all together or none.\n\nExamples:\n  usm-cli plot paper.mcap -o figures\n  usm-cli plot paper.mcap --figures error,weights --format png --size 1200x600"
    )]
    Plot {
        /// The MCAP trace written by `usm-cli run`.
        trace: PathBuf,
        /// The folder for the figures (an existing one, or a new one in an existing folder).
        #[arg(short, long, value_name = "DIR", default_value = ".")]
        output: PathBuf,
        /// The image format.
        #[arg(long, value_enum, default_value_t = usm_cli::plot::ImageFormat::Svg)]
        format: usm_cli::plot::ImageFormat,
        /// Only these figures (comma-separated); default: every one the controller has.
        #[arg(long, value_enum, value_delimiter = ',')]
        figures: Vec<usm_cli::plot::Figure>,
        /// The size of each figure in pixels, WIDTHxHEIGHT.
        #[arg(long, value_name = "WxH", default_value = "900x500", value_parser = plot_cmd::parse_size)]
        size: (u32, u32),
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
    /// Least-squares weights of the jump-basis network, eq. (3)-(5), for a friction model
    /// (Fig. 4), beside the paper's W = [2, -2.68, 2.05].
    #[command(
        after_help = "The friction: eq. (2) with the paper's parameters and sign, or the [plant.friction] of\nSCENARIO (or of the trace). Over v = sin(2 pi t) mm/s, t in [0, 1] s, a range, or the\nvelocities of a run. --vs auto searches v_s from 1e-3 to 1e2 times the largest speed.\n\nExamples:\n  usm-cli fit\n  usm-cli fit --nodes 4 --vs auto --json\n  usm-cli fit configs/karnopp.toml --range -2,2\n  usm-cli fit --from paper.mcap\n  usm-cli fit --from composite.mcap --at 5 --after 1\n\nWith --from, two measures of the learned curve: the RMS error over the run's samples\n(time-weighted, `rms error`), and the range measure, the RMS error over |v| uniform in\n[0, vmax], vmax the largest |v| visited up to --at, each beside its least-squares floor\n(the range's is that of --range 0,VMAX). The range measure weighs each speed alike; the\nclaims of composite learning are stated on it (docs/design.md §9)."
    )]
    Fit {
        /// A scenario whose [plant.friction] is fitted (.toml or .json); its network's node
        /// count and v_s are the defaults. None: eq. (2) with the paper's parameters.
        scenario: Option<PathBuf>,
        /// Nodes of the network, 1 to 8; default the scenario's or trace's network's, else 3.
        #[arg(long, value_parser = usm_cli::fit::parse_nodes)]
        nodes: Option<usize>,
        /// Velocity scale v_s of eq. (3) (mm/s), or `auto` for the best; default the
        /// scenario's or trace's network's, else 1.
        #[arg(long, value_name = "S|auto", allow_hyphen_values = true)]
        vs: Option<usm_cli::fit::VsChoice>,
        /// Fit over velocities uniform in [VMIN, VMAX] (mm/s) instead of v = sin(2 pi t).
        #[arg(
            long,
            value_name = "VMIN,VMAX",
            allow_hyphen_values = true,
            conflicts_with = "from"
        )]
        range: Option<usm_cli::fit::VelocityRange>,
        /// Fit over the velocities a run visited (its MCAP trace), and compare with the
        /// weights W it learned.
        #[arg(long, value_name = "TRACE.mcap")]
        from: Option<PathBuf>,
        /// With --from: score the weights W the run had at time T (s, the sample at or before
        /// it), over the velocities visited up to T.
        #[arg(long, value_name = "T", value_parser = usm_cli::fit::parse_time, allow_hyphen_values = true)]
        at: Option<f64>,
        /// With --from: the worst ratio learned / floor on the range measure over every sample
        /// from T0 (s) on (up to --at).
        #[arg(long, value_name = "T0", value_parser = usm_cli::fit::parse_time, allow_hyphen_values = true)]
        after: Option<f64>,
        /// Print the fit as JSON on stdout, for scripts.
        #[arg(long)]
        json: bool,
        /// Draw the friction against the networks (Fig. 4) into this file (.svg or .png).
        #[arg(long, value_name = "FILE.svg")]
        plot: Option<PathBuf>,
        /// Override a field of SCENARIO (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        set: Vec<Override>,
    },
    /// Run a scenario over many samples of its uncertain settings (Monte Carlo or a grid),
    /// under several controllers, and print percentiles of their metrics and how often each
    /// wins.
    #[command(after_help = usm_cli::sweep::cli::SWEEP_HELP)]
    Sweep(usm_cli::sweep::cli::SweepArgs),
    /// Join the CSV files of a sweep's shards into the file the whole sweep writes.
    #[command(after_help = usm_cli::sweep::cli::MERGE_HELP)]
    Merge(usm_cli::sweep::cli::MergeArgs),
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
        | Command::Check { scenario, set, .. }
        | Command::Analyze { scenario, set, .. } => (scenario.clone(), set.clone()),
        Command::Fit {
            scenario,
            nodes,
            vs,
            range,
            from,
            at,
            after,
            json,
            plot,
            set,
        } => {
            let args = usm_cli::fit::FitArgs {
                scenario: scenario.clone(),
                set: set.clone(),
                nodes: *nodes,
                vs: *vs,
                range: *range,
                from: from.clone(),
                at: *at,
                after: *after,
            };
            // The figure's path and format are checked before the fit is computed.
            if let Some(path) = plot {
                let inputs: Vec<(&str, &Path)> =
                    [("the scenario", &args.scenario), ("the trace", &args.from)]
                        .into_iter()
                        .filter_map(|(what, p)| p.as_deref().map(|p| (what, p)))
                        .collect();
                plot_cmd::check_figure_path(path, &inputs)?;
            }
            let outcome = usm_cli::fit::run(&args).map_err(|e| Failure {
                code: e.code,
                message: e.message,
            })?;
            let figure = plot
                .as_deref()
                .map(|path| plot_cmd::write_figure(path, &usm_cli::fit::chart(&outcome)))
                .transpose()?;
            if *json {
                emit(&format!("{:#}\n", usm_cli::fit::json(&outcome)), false)?;
            } else {
                emit(&usm_cli::fit::text(&outcome), false)?;
            }
            // On stderr: stdout holds the fit alone (its JSON parses as one document).
            if let Some(path) = figure {
                note(&format!("figure: {}", path.display()));
            }
            return Ok(());
        }
        Command::Schema => return emit(&usm_cli::schema::scenario_schema_text(), false),
        Command::Sweep(args) => {
            let args = args.clone();
            return emit(
                &usm_cli::sweep::cli::sweep(args, stop).map_err(sweep_failure)?,
                false,
            );
        }
        Command::Merge(args) => {
            let args = args.clone();
            return emit(
                &usm_cli::sweep::cli::merge(args).map_err(sweep_failure)?,
                false,
            );
        }
        Command::Plot {
            trace,
            output,
            format,
            figures,
            size,
        } => return plot_cmd::plot(trace, output, *format, figures, *size),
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
    let format = Format::from_path(&path);
    if let Some(key) = usm_cli::composite_section::added_by_override(&bytes, format, &set) {
        note(&format!(
            "note: --set {key}: {} has no [controller.ismc-nn.composite] table, so this adds \
             one and turns the composite law on, every other key of it at its recommended value",
            path.display()
        ));
    }
    parse::parse(&bytes, format, &set, task).map_err(|e| Failure::scenario(e, &path))?
}

/// The exit status of a failed sweep or merge: 2 bad input, 1 I/O, 128 + the signal.
fn sweep_failure(err: usm_cli::sweep::SweepError) -> Failure {
    use usm_cli::sweep::SweepError;
    let code = match &err {
        SweepError::Usage(_) => 2,
        SweepError::Io(_) => 1,
        SweepError::Interrupted(_) => signal_status(),
    };
    Failure {
        code,
        message: err.to_string(),
    }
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
                plot,
                plot_format,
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
                // The run's inputs: the scenario file and a CSV reference (taken from the
                // scenario's folder, as the runner reads it).
                let reference = match &scenario.reference {
                    usm_plant::ReferenceConfig::Csv(p) => Some(self.base_dir.join(&p.path)),
                    _ => None,
                };
                for out in mcap.iter().chain(csv.iter().filter(|_| !csv_on_stdout)) {
                    if same_file(out, file) {
                        return Err(Failure::usage(format!(
                            "the trace {} would overwrite the scenario file",
                            out.display()
                        )));
                    }
                    if let Some(input) = &reference
                        && same_file(out, input)
                    {
                        return Err(Failure::usage(format!(
                            "the trace {} would overwrite the scenario's CSV reference \
                             (`reference.path`, {}): give the trace another name",
                            out.display(),
                            input.display()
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
                let mut plot = plot
                    .map(|dir| plot_cmd::PlotDir::new(&dir, "run --plot", plot_format))
                    .transpose()?;
                let mut mcap = mcap;
                if let Some(plot) = &mut plot {
                    let mut inputs = vec![("the scenario file", file.as_path())];
                    inputs.extend(mcap.as_deref().map(|m| ("the trace", m)));
                    inputs.extend(csv.as_deref().map(|c| ("the CSV trace", c)));
                    plot.check(&plot.trace_paths(&self.stem), &inputs)?;
                    plot.trace_target(&mut mcap, &format!("{}.mcap", self.stem))?;
                }
                let targets = TraceTargets { mcap, csv };
                // warnings only on a scenario that can run
                runner::check_run(&scenario, source, kind, &self.base_dir, &targets)
                    .map_err(|e| Failure::scenario(e, file))?;
                warn_settings(&scenario, &[kind], &self.base_dir);
                let mut bar = Bar::new(kind.name().to_owned(), Instant::now());
                // The CSV on the same terminal would be broken up by the bar's redraws.
                bar.on &= !(csv_on_stdout && std::io::stdout().is_terminal());
                let staged = runner::run_staged(
                    &scenario,
                    source,
                    kind,
                    &self.base_dir,
                    &targets,
                    self.stop,
                    &mut bar,
                );
                // The bar is gone before anything else is printed.
                drop(bar);
                let mut outcome = staged
                    .and_then(runner::Staged::commit)
                    .map_err(|e| Failure::run(e, file))?;
                if let Some(plot) = &plot {
                    plot.after_run(&mut outcome, &self.stem)?;
                }
                warn_faults(&outcome);
                warn_unused_band(scenario.metrics.band, &[&outcome]);
                emit(&run_report(&scenario.name, &outcome, json), csv_on_stdout)
            }
            Command::Compare {
                controllers,
                json,
                output,
                csv,
                plot,
                plot_format,
                ..
            } => {
                let kinds = if controllers.is_empty() {
                    available(&scenario)
                } else {
                    controllers
                };
                let folders = TraceFolders::new(output, csv, &scenario.name)?;
                let mut targets: Vec<TraceTargets> =
                    kinds.iter().map(|&kind| folders.targets(kind)).collect();
                folders.check_paths(&targets, file)?;
                let mut plot = plot
                    .map(|dir| plot_cmd::PlotDir::new(&dir, "compare --plot", plot_format))
                    .transpose()?;
                if let Some(plot) = &mut plot {
                    let mut inputs = vec![("the scenario file", file.as_path())];
                    for t in &targets {
                        inputs.extend(t.mcap.as_deref().map(|m| ("a trace", m)));
                        inputs.extend(t.csv.as_deref().map(|c| ("a CSV trace", c)));
                    }
                    plot.check(&plot.comparison_paths(&self.stem), &inputs)?;
                    for (kind, t) in kinds.iter().zip(&mut targets) {
                        plot.trace_target(&mut t.mcap, &format!("{}.mcap", kind.name()))?;
                    }
                }
                // Check every controller before running any.
                for (&kind, targets) in kinds.iter().zip(&targets) {
                    runner::check_run(&scenario, source, kind, &self.base_dir, targets)
                        .map_err(|e| Failure::scenario(e, file))?;
                }
                warn_settings(&scenario, &kinds, &self.base_dir);
                let created = folders.create()?;
                // A controller that diverges does not stop the others: their results are
                // printed, the diverged one named with its time, and the exit status is 1.
                // Their traces are committed together, and only if none diverged.
                let started = Instant::now();
                let mut staged = Vec::new();
                let mut diverged = Vec::new();
                for (i, (&kind, targets)) in kinds.iter().zip(&targets).enumerate() {
                    let label = format!("{kind} ({}/{})", i + 1, kinds.len());
                    let mut bar = Bar::new(label, started);
                    let result = runner::run_staged(
                        &scenario,
                        source,
                        kind,
                        &self.base_dir,
                        targets,
                        self.stop,
                        &mut bar,
                    );
                    drop(bar);
                    match result {
                        Ok(run) => {
                            warn_faults(&run.outcome);
                            staged.push(run);
                        }
                        Err(err @ RunError::Diverged { t, .. }) => {
                            diverged.push((kind, t, err.to_string()))
                        }
                        Err(err) => {
                            drop(staged);
                            created.remove_if_empty();
                            return Err(match err {
                                RunError::Overflow { .. } => Failure {
                                    code: 1,
                                    message: format!("{kind}: {err}"),
                                },
                                RunError::Interrupted { .. } => Failure {
                                    code: signal_status(),
                                    message: format!("{kind}: {err}"),
                                },
                                err => Failure::run(err, file),
                            });
                        }
                    }
                }
                let ran: Vec<&RunOutcome> = staged.iter().map(|run| &run.outcome).collect();
                warn_unused_band(scenario.metrics.band, &ran);
                let outcomes = if diverged.is_empty() {
                    let mut outcomes = runner::commit_all(staged).map_err(|e| {
                        created.remove_if_empty();
                        Failure::run(e, file)
                    })?;
                    if let Some(plot) = &plot {
                        plot.after_compare(&mut outcomes, &self.stem)?;
                    }
                    outcomes
                } else {
                    // No partial set: the traces of the runs that ended are dropped (removed).
                    let outcomes = staged.into_iter().map(|run| run.outcome).collect();
                    created.remove_if_empty();
                    outcomes
                };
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
                            .chain(folders.any().then(|| {
                                "no trace was written: the traces of a comparison are \
                                 written all together or not at all"
                                    .to_owned()
                            }))
                            .collect::<Vec<_>>()
                            .join("\nerror: "),
                    }),
                }
            }
            Command::Schema
            | Command::Describe { .. }
            | Command::Fit { .. }
            | Command::Plot { .. }
            | Command::Sweep(_)
            | Command::Merge(_) => Ok(()),
            Command::Analyze {
                controller, json, ..
            } => {
                let kind = controller.unwrap_or(scenario.controller.kind);
                let analysis = usm_cli::analysis::analyze(&scenario, source, kind, &self.base_dir)
                    .map_err(|e| Failure::scenario(e, file))?;
                let text = if json {
                    let json = serde_json::to_string_pretty(&analysis).map_err(|e| Failure {
                        code: 1,
                        message: e.to_string(),
                    })?;
                    format!("{json}\n")
                } else {
                    analysis.to_text()
                };
                emit(&text, false)
            }
            Command::Check { json, .. } => {
                for kind in available(&scenario) {
                    runner::check(&scenario, source, kind, &self.base_dir)
                        .map_err(|e| Failure::scenario(e, file))?;
                }
                warn_settings(&scenario, &available(&scenario), &self.base_dir);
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

/// A `[metrics] band` scores only a move: set for a reference that is none, it is unused, and
/// said so once.
fn warn_unused_band(band: Option<f64>, outcomes: &[&RunOutcome]) {
    if let Some(band) = band
        && outcomes.iter().any(|o| o.metrics.motion.is_none())
    {
        note(&format!(
            "warning: `metrics.band` = {} mm is not used: the reference is not a move (it does \
             not end at rest away from its start), so there is no settling time to score",
            ismc_nn::Number(band)
        ));
    }
}

/// Settings that are legal but almost surely a mistake (`usm_cli::warnings`), on stderr.
fn warn_settings<const N: usize>(scenario: &Scenario<N>, kinds: &[ControllerKind], base: &Path) {
    for warning in usm_cli::warnings::warnings(scenario, kinds, base) {
        note(&format!("warning: {warning}"));
    }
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
            .map(|o| {
                let mut result =
                    serde_json::json!({ "controller": o.kind.name(), "metrics": o.metrics });
                for (key, path) in [("trace", &o.mcap), ("csv", &o.csv)] {
                    if let Some(path) = path {
                        result[key] = serde_json::json!(path);
                    }
                }
                result
            })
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
    let written: Vec<String> = outcomes
        .iter()
        .flat_map(|o| {
            [("trace", &o.mcap), ("csv", &o.csv)]
                .into_iter()
                .filter_map(move |(what, path)| {
                    path.as_ref().map(|p| {
                        format!("{what} {}: {} ({} records)", o.kind, p.display(), o.records)
                    })
                })
        })
        .collect();
    if !written.is_empty() {
        text.push('\n');
        for line in written {
            text.push_str(&line);
            text.push('\n');
        }
    }
    text
}

/// A progress bar on stderr, for a run that takes longer than [`Bar::SHOW_AFTER`] of wall time:
/// drawn only when stderr is a terminal (never into a pipe or a file), with `--json` too (it is
/// on stderr, and cleared before the report is printed), but not when `--csv -` streams the CSV
/// to a terminal too. The sample loop tells it how far it
/// has come every few thousand samples ([`runner::PROGRESS_EVERY`]), so it costs the loop
/// nothing measurable. Dropped (at the end, on an error or a signal), it clears itself.
struct Bar {
    label: String,
    /// When the command started: the bar appears once it has been running this long.
    started: Instant,
    /// Whether stderr is a terminal.
    on: bool,
    bar: Option<indicatif::ProgressBar>,
}

impl Bar {
    /// How long a command runs before its bar appears.
    const SHOW_AFTER: Duration = Duration::from_secs(1);

    fn new(label: String, started: Instant) -> Self {
        Self {
            label,
            started,
            on: std::io::stderr().is_terminal(),
            bar: None,
        }
    }
}

impl runner::Progress for Bar {
    fn update(&mut self, done: u64, total: u64) {
        if !self.on {
            return;
        }
        // The bar exists, hidden, from the first update, so that its estimate of the time left
        // follows the run from its start: made only when it appears, it would take the jump from
        // 0 to `done` as the rate and say "0s left" for seconds.
        let bar = self.bar.get_or_insert_with(|| {
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(total),
                indicatif::ProgressDrawTarget::hidden(),
            );
            let style = indicatif::ProgressStyle::with_template(
                "{prefix} {wide_bar} {percent:>3}% of {human_len} samples, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_prefix(self.label.clone());
            bar
        });
        if bar.is_hidden() && self.started.elapsed() >= Self::SHOW_AFTER {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
        bar.set_position(done);
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// Where `compare -o DIR --csv DIR` writes each controller's traces.
struct TraceFolders {
    mcap: Option<PathBuf>,
    csv: Option<PathBuf>,
    /// The scenario's name, the first part of each file's name.
    name: String,
}

/// A folder `compare` created for its traces, removed again if it stays empty (a comparison
/// that failed).
struct Created(Vec<PathBuf>);

impl Created {
    fn remove_if_empty(&self) {
        for folder in &self.0 {
            // Fails, and leaves it, unless it is empty.
            let _ = std::fs::remove_dir(folder);
        }
    }
}

impl TraceFolders {
    /// The folders, after checking that the scenario's name can name a file in them.
    fn new(mcap: Option<PathBuf>, csv: Option<PathBuf>, name: &str) -> Result<Self, Failure> {
        if csv.as_deref() == Some(Path::new(STDOUT)) {
            return Err(Failure::usage(
                "compare --csv -: the CSV traces of several controllers cannot share stdout; \
                 give a folder (compare --csv DIR writes DIR/<scenario>-<controller>.csv)"
                    .to_owned(),
            ));
        }
        if (mcap.is_some() || csv.is_some()) && (name.contains('/') || name.contains('\0')) {
            return Err(Failure::usage(format!(
                "the scenario's `name` = {name:?} cannot be part of a file name (it holds a \
                 `/` or a NUL): compare -o DIR writes DIR/<name>-<controller>.mcap; expected a \
                 name without them"
            )));
        }
        Ok(Self {
            mcap,
            csv,
            name: name.to_owned(),
        })
    }

    /// Whether any trace is asked for.
    fn any(&self) -> bool {
        self.mcap.is_some() || self.csv.is_some()
    }

    /// The trace files of `kind`'s run.
    fn targets(&self, kind: ControllerKind) -> TraceTargets {
        let file = |dir: &Option<PathBuf>, ext: &str| {
            dir.as_ref()
                .map(|d| d.join(format!("{}-{}.{ext}", self.name, kind.name())))
        };
        TraceTargets {
            mcap: file(&self.mcap, "mcap"),
            csv: file(&self.csv, "csv"),
        }
    }

    /// No trace may overwrite the scenario file, nor two traces be the same file (through
    /// links); and each folder must be a folder, or a new name in one.
    fn check_paths(&self, targets: &[TraceTargets], scenario: &Path) -> Result<(), Failure> {
        for (flag, folder) in [("-o", &self.mcap), ("--csv", &self.csv)] {
            let Some(folder) = folder else { continue };
            match usm_cli::trace::output_folder(folder) {
                Ok(_) => {}
                Err(FolderProblem::NotAFolder) => {
                    return Err(Failure {
                        code: 1,
                        message: format!(
                            "compare {flag} {}: it is not a folder; compare writes one trace \
                             per controller into the folder it is given (an existing one, or \
                             a new one, created in an existing folder)",
                            folder.display()
                        ),
                    });
                }
                Err(FolderProblem::NoParent(parent)) => {
                    return Err(Failure {
                        code: 1,
                        message: format!(
                            "compare {flag} {}: neither it nor the folder {} it would be \
                             created in exists; create that first, or give an existing \
                             folder",
                            folder.display(),
                            parent.display()
                        ),
                    });
                }
            }
        }
        let paths: Vec<&PathBuf> = targets
            .iter()
            .flat_map(|t| t.mcap.iter().chain(t.csv.iter()))
            .collect();
        for (i, a) in paths.iter().enumerate() {
            // Refused here, before any controller runs, as each run would refuse it at its start.
            if let Ok(meta) = std::fs::metadata(a)
                && !meta.is_file()
            {
                return Err(Failure {
                    code: 1,
                    message: format!(
                        "cannot create the trace {}: it exists and is not a regular file; a \
                         trace is written to a regular file or a new name (it was left as it is)",
                        a.display()
                    ),
                });
            }
            if same_file(a, scenario) {
                return Err(Failure::usage(format!(
                    "the trace {} would overwrite the scenario file",
                    a.display()
                )));
            }
            if let Some(b) = paths[i + 1..].iter().find(|b| same_file(a, b)) {
                return Err(Failure::usage(format!(
                    "the traces {} and {} are the same file: give them different names",
                    a.display(),
                    b.display()
                )));
            }
        }
        Ok(())
    }

    /// Creates the folders that do not exist yet (in an existing parent, checked before), and
    /// says so on stderr.
    fn create(&self) -> Result<Created, Failure> {
        let mut created = Vec::new();
        for folder in [&self.mcap, &self.csv].into_iter().flatten() {
            if folder.is_dir() {
                continue;
            }
            match std::fs::create_dir(folder) {
                Ok(()) => {
                    note(&format!(
                        "note: created the folder {} for the traces",
                        folder.display()
                    ));
                    created.push(folder.clone());
                }
                Err(e) => {
                    Created(created).remove_if_empty();
                    return Err(Failure {
                        code: 1,
                        message: format!("cannot create the folder {}: {e}", folder.display()),
                    });
                }
            }
        }
        Ok(Created(created))
    }
}
