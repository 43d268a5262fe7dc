//! `usm-cli describe`: the reference of a scenario section, variant or key.

use crate::cli::DescribeArgs;
use crate::output::{Failure, emit};

/// Prints the reference of `args.path` (none: the top-level sections).
pub fn describe(args: &DescribeArgs) -> Result<(), Failure> {
    let text = usm_scenario::describe::describe(args.path.as_deref().unwrap_or(""))
        .map_err(Failure::usage)?;
    emit(&text, false)
}
