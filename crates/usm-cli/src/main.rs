//! `usm-cli`: runs ultrasonic-motor control scenarios, writes MCAP and CSV traces, prints
//! metrics, and compares controllers; the command line over `usm-scenario` (scenario files),
//! `usm-sim` (the runner) and `usm-studies` (analysis, fit, sweeps).
//!
//! Exit status: 0 on success, 2 for a bad scenario or bad arguments (nothing was simulated),
//! 1 when a file cannot be read or written or the simulation fails or diverges (`compare`: when
//! any controller diverges, after printing the others' metrics), 128 + the signal's number
//! when a signal stopped it (SIGHUP 129, SIGINT 130, SIGTERM 143: a run stops at its next
//! sample and removes its temporary files), 141 when stdout was closed by its reader (the
//! status of a program ended by SIGPIPE; nothing more is printed), and 141 too, before anything
//! is done, when stdout was closed at the start (`>&-`, on Linux).
//!
//! Output: `--csv -` writes the CSV trace to stdout as it is produced; the report then goes to
//! stderr (and `--json`, which would share stdout with it, is refused). The MCAP trace needs a
//! file (`-o -` is refused). See `usm_sim::trace` for what happens to links, existing files and
//! paths that are not regular files. `compare -o DIR` (and `--csv DIR`) writes each controller's
//! trace as `DIR/<scenario>-<controller>.mcap` (`.csv`), all of them or none.
//!
//! Progress: a run longer than a second shows a bar on stderr when stderr is a terminal (never
//! in a pipe or a file), cleared before anything else is printed.
//!
//! Layout: [`cli`] defines the arguments, [`commands`] carries out each subcommand (one module
//! each), [`output`] prints and maps failures to exit statuses, [`render`] draws figures,
//! [`progress`] the bars, [`signals`] the signal flags.

#![allow(
    rustdoc::invalid_html_tags,
    reason = "the arguments' doc comments are the --help text, where <scenario> is a placeholder"
)]

use std::process::ExitCode;

use clap::Parser;

mod cli;
mod commands;
mod inputs;
mod output;
mod progress;
mod render;
mod signals;

fn main() -> ExitCode {
    if usm_stdio::stdout_was_closed() {
        // every command reports on stdout (and --help too): refuse before anything is done,
        // so that nothing runs whose report would be lost
        return output::exit(Err(output::Failure::stdout_closed_at_start()));
    }
    let cli = cli::Cli::parse();
    let signals = signals::Signals::catch();
    output::exit(commands::execute(cli.command, &signals))
}
