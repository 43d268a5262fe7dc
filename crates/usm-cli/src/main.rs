//! `usm-cli`: runs ultrasonic-motor control scenarios, writes MCAP and CSV traces, prints
//! metrics, and compares controllers.
//!
//! Exit status: 0 on success, 2 for a bad scenario or bad arguments (nothing was simulated),
//! 1 when a file cannot be read or written or the simulation fails, 130 when interrupted.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, Subcommand};
use usm_cli::parse::{self, Format, Override, ScenarioError, Source, WithScenario};
use usm_cli::report;
use usm_cli::runner::{self, RunError, RunOutcome, TraceTargets};
use usm_cli::scenario::{ControllerKind, Scenario};

#[derive(Parser)]
#[command(
    name = "usm-cli",
    version,
    about = "Simulate ISMC-NN, ISMC and PID control of a piezoelectric ultrasonic motor",
    after_help = "Examples:\n  usm-cli run configs/paper.toml\n  usm-cli run configs/paper.toml --csv paper.csv --set controller.ismc-nn.k1=12\n  usm-cli compare configs/realistic.toml\n  usm-cli check configs/mismatch.toml"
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
        /// The MCAP trace to write; default: the scenario's file stem with .mcap, here.
        #[arg(short, long, value_name = "TRACE.mcap")]
        output: Option<PathBuf>,
        /// Also write the trace as CSV.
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
                code: 130,
                message: err.to_string(),
            },
            other => Self {
                code: 1,
                message: other.to_string(),
            },
        }
    }

    fn usage(message: String) -> Self {
        Self { code: 2, message }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Ctrl-C ends a run at the next sample, so that its temporary trace files are removed.
    let stop = Arc::new(AtomicBool::new(false));
    let handler_stop = Arc::clone(&stop);
    // Without a handler (e.g. one is already set), Ctrl-C keeps its default action.
    let _ = ctrlc::set_handler(move || handler_stop.store(true, Ordering::Relaxed));
    match execute(cli.command, &stop) {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {}", failure.message);
            ExitCode::from(failure.code)
        }
    }
}

fn execute(command: Command, stop: &AtomicBool) -> Result<(), Failure> {
    let (path, set) = match &command {
        Command::Run { scenario, set, .. }
        | Command::Compare { scenario, set, .. }
        | Command::Check { scenario, set, .. } => (scenario.clone(), set.clone()),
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

/// The same file, as far as can be told before it exists.
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::path::absolute(a), std::path::absolute(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

impl WithScenario for Task<'_> {
    type Output = Result<(), Failure>;

    fn call<const N: usize>(self, mut scenario: Scenario<N>, source: &Source) -> Self::Output {
        scenario.resolve(&self.stem, &self.base_dir);
        let file = &self.file;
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
                let mcap = if no_trace {
                    None
                } else {
                    Some(output.unwrap_or_else(|| PathBuf::from(format!("{}.mcap", self.stem))))
                };
                for out in mcap.iter().chain(csv.iter()) {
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
                print_run(&scenario.name, &outcome, json);
                Ok(())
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
                let mut outcomes = Vec::new();
                for &kind in &kinds {
                    let outcome = runner::run(
                        &scenario,
                        source,
                        kind,
                        &self.base_dir,
                        &TraceTargets::default(),
                        self.stop,
                    )
                    .map_err(|e| Failure::run(e, file))?;
                    warn_faults(&outcome);
                    outcomes.push(outcome);
                }
                print_compare(&scenario.name, &outcomes, json);
                Ok(())
            }
            Command::Check { json, .. } => {
                for kind in available(&scenario) {
                    runner::check(&scenario, source, kind, &self.base_dir)
                        .map_err(|e| Failure::scenario(e, file))?;
                }
                let text = if json {
                    serde_json::to_string_pretty(&scenario).map_err(|e| Failure {
                        code: 1,
                        message: e.to_string(),
                    })?
                } else {
                    toml::to_string(&scenario).map_err(|e| Failure {
                        code: 1,
                        message: e.to_string(),
                    })?
                };
                println!("{text}");
                Ok(())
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
        eprintln!(
            "warning: {}: the controller output its safe value at {} of {} samples \
             (a non-finite or missing measurement, or a numeric fault)",
            outcome.kind, m.faults, m.samples
        );
    }
}

fn print_run(name: &str, outcome: &RunOutcome, json: bool) {
    if json {
        let value = serde_json::json!({
            "scenario": name,
            "controller": outcome.kind.name(),
            "metrics": outcome.metrics,
            "trace": outcome.mcap,
            "csv": outcome.csv,
        });
        println!("{value:#}");
        return;
    }
    println!(
        "{name}: {}, {} samples",
        outcome.kind, outcome.metrics.samples
    );
    println!();
    print!(
        "{}",
        report::table(&[(outcome.kind.name(), &outcome.metrics)])
    );
    for (what, path) in [("trace", &outcome.mcap), ("csv", &outcome.csv)] {
        if let Some(path) = path {
            println!("\n{what}: {} ({} records)", path.display(), outcome.records);
        }
    }
}

fn print_compare(name: &str, outcomes: &[RunOutcome], json: bool) {
    if json {
        let results: Vec<_> = outcomes
            .iter()
            .map(|o| serde_json::json!({ "controller": o.kind.name(), "metrics": o.metrics }))
            .collect();
        println!(
            "{:#}",
            serde_json::json!({ "scenario": name, "results": results })
        );
        return;
    }
    println!("{name}");
    println!();
    let columns: Vec<(&str, &usm_cli::metrics::Metrics)> = outcomes
        .iter()
        .map(|o| (o.kind.name(), &o.metrics))
        .collect();
    print!("{}", report::table(&columns));
}
