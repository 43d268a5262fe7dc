//! `usm-cli merge`: the CSV files of a sweep's shards joined into the file of the whole sweep.

use std::sync::atomic::AtomicBool;

use usm_sim::trace::WholeFile;
use usm_studies::sweep::SweepError;

use super::sweep::{failure, output_error};
use crate::cli::MergeArgs;
use crate::inputs::Inputs;
use crate::output::{Failure, emit, note};
use crate::signals::{Signals, unless_stopped};

/// Merges `args.files` into `args.output`, then says so on stdout; with `-o -`, the merged
/// file goes to stdout and the line to stderr.
pub fn merge(args: MergeArgs, signals: &Signals) -> Result<(), Failure> {
    let (csv, line) = run_merge(args, signals.stop()).map_err(|e| failure(e, signals))?;
    match csv {
        Some(csv) => {
            emit(&csv, false)?;
            note(line.trim_end());
            Ok(())
        }
        None => emit(&line, false),
    }
}

/// Runs `usm-cli merge`: writes the merged file (or, for `-o -`, returns it); returns the line
/// that says so. `stop` (the signal flag) ends a read that blocks.
fn run_merge(args: MergeArgs, stop: &AtomicBool) -> Result<(Option<String>, String), SweepError> {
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
    let shards = match files.len() {
        1 => "1 shard".to_owned(),
        n => format!("{n} shards"),
    };
    if args.output.as_os_str() == usm_sim::trace::STDOUT {
        return Ok((Some(merged), format!("merged {shards} to stdout\n")));
    }
    let out = WholeFile::create(&args.output).map_err(|e| output_error("merge -o", e))?;
    out.write(merged.as_bytes())
        .map_err(|e| SweepError::Io(e.to_string()))?;
    Ok((
        None,
        format!("merged {shards} into {}\n", args.output.display()),
    ))
}
