//! Traces (docs/design.md §5): one record per kept controller sample, streamed to MCAP and CSV
//! files as the run goes, so memory does not grow with the simulated duration.
//!
//! Each file is written under a temporary name beside its final one and renamed only once it is
//! complete, so a failed or interrupted run never leaves a half trace under the final name. The
//! files are written by a thread of their own ([`TraceWriter`]), beside the simulation, whose
//! thread encodes each record's JSON.
//!
//! An output path that is a symbolic link is written through to the end of its chain (the
//! temporary file goes beside that final file; [`final_path`]); an existing regular file is
//! replaced and its mode kept; a new file gets 0666 less the umask; any other existing path (a
//! folder, a named pipe, a device, a socket) is refused with [`TraceError::Target`] before the
//! trace starts, checked again before the rename, and left as it is. The MCAP and CSV files are
//! renamed together, all or nothing as far as the filesystem allows ([`TraceWriter::finish`]).
//! A CSV path of [`STDOUT`] (`-`) streams the CSV to stdout.

mod csv_file;
mod error;
mod mcap_file;
mod pending;
pub mod read;
mod record;
mod whole;
mod writer;

pub use csv_file::{CsvTrace, STDOUT};
pub use error::TraceError;
pub use mcap_file::{McapTrace, encode_step};
pub use pending::{FolderProblem, final_path, lock_folders_of, output_folder};
pub use record::{
    METRICS_SCHEMA, METRICS_TOPIC, Reported, SCENARIO_KEY, SCENARIO_METADATA, STEP_FIELDS,
    STEP_SCHEMA, STEP_TOPIC, StepRecord, Weights, metrics_schema, step_schema,
};
pub use whole::WholeFile;
pub use writer::{CompletedTrace, TraceWriter, Written, commit_together};

#[cfg(test)]
mod tests;
