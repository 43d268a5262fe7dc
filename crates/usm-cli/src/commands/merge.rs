//! `usm-cli merge`: the CSV files of a sweep's shards joined into the file of the whole sweep.

use std::sync::atomic::AtomicBool;

use usm_sim::trace::WholeFile;
use usm_studies::sweep::SweepError;

use super::sweep::{failure, output_error};
use crate::cli::MergeArgs;
use crate::inputs::Inputs;
use crate::output::{Failure, emit};
use crate::signals::{Signals, unless_stopped};

/// Merges `args.files` into `args.output`, then says so on stdout.
pub fn merge(args: MergeArgs, signals: &Signals) -> Result<(), Failure> {
    let text = run_merge(args, signals.stop()).map_err(|e| failure(e, signals))?;
    emit(&text, false)
}

/// Runs `usm-cli merge`: writes the merged file; returns a line for stdout. `stop` (the
/// signal flag) ends a read that blocks.
fn run_merge(args: MergeArgs, stop: &AtomicBool) -> Result<String, SweepError> {
    let mut inputs = Inputs::new();
    for path in &args.files {
        inputs.push("one of the shard files being merged", path);
    }
    inputs
        .check("merge -o", &args.output)
        .map_err(SweepError::Usage)?;
    let mut files = Vec::with_capacity(args.files.len());
    for path in &args.files {
        let owned = path.clone();
        let text = unless_stopped(stop, move || usm_studies::sweep::merge::read_shard(&owned))
            .map_err(|e| SweepError::Io(format!("cannot start the thread for the read: {e}")))?
            .ok_or_else(|| {
                SweepError::Interrupted(format!("interrupted while reading {}", path.display()))
            })??;
        files.push((path.display().to_string(), text));
    }
    let merged = usm_studies::sweep::merge::merge(&files)?;
    let out = WholeFile::create(&args.output).map_err(|e| output_error("merge -o", e))?;
    out.write(merged.as_bytes())
        .map_err(|e| SweepError::Io(e.to_string()))?;
    Ok(format!(
        "merged {} into {}\n",
        match files.len() {
            1 => "1 shard".to_owned(),
            n => format!("{n} shards"),
        },
        args.output.display()
    ))
}
