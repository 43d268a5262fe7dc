//! One module per subcommand, each with one entry function that takes the subcommand's
//! arguments ([`crate::cli`]) and carries it out; [`execute`] dispatches to them.

mod analyze;
mod check;
mod compare;
mod describe;
mod figures;
mod fit;
mod merge;
mod outputs;
mod plot;
mod run;
mod scenario_file;
mod schema;
mod sweep;
mod warn;

use crate::cli::Command;
use crate::output::Failure;
use crate::signals::Signals;

/// Carries out `command`.
pub fn execute(command: Command, signals: &Signals) -> Result<(), Failure> {
    match command {
        Command::Run(args) => run::run(args, signals),
        Command::Compare(args) => compare::compare(args, signals),
        Command::Analyze(args) => analyze::analyze(args, signals),
        Command::Plot(args) => plot::plot(&args, signals),
        Command::Check(args) => check::check(args, signals),
        Command::Fit(args) => fit::fit(args, signals),
        Command::Sweep(args) => sweep::sweep(args, signals),
        Command::Merge(args) => merge::merge(args, signals),
        Command::Schema => schema::schema(),
        Command::Describe(args) => describe::describe(&args),
    }
}
