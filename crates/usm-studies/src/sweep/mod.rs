//! `usm-cli sweep`: a scenario run over many samples of its uncertain settings, under several
//! controllers, in parallel; and `usm-cli merge`, which joins the parts of a sweep run apart.
//!
//! - **Samples.** Each varied setting (`--vary KEY=DIST` or `[sweep.vary]`, see [`dist`]) gets
//!   one value per sample. In Monte Carlo mode, sample `i`'s value of the `j`-th varied key is
//!   drawn from a generator seeded by (`seed`, `i`, `j`) only, so that a sample's parameters
//!   do not depend on the threads, the shards or the other samples. In grid mode the samples are
//!   the Cartesian product of every key's list, the first key varying slowest (sample `i`'s
//!   index into the last key's list is `i mod len`), and `seed` is not used.
//! - **Noise.** Every sample runs with the scenario's own `seed` (its sensor and disturbance
//!   noise): samples differ by their parameters only. To spread the noise too, vary it:
//!   `--vary seed=[0, 1, 2, 3]`.
//! - **Runs.** A sample's values become `--set`-style overrides after the scenario's own
//!   `--set`s; the scenario bytes are parsed again with them and run under each controller,
//!   without a trace. Every sample is parsed and checked before anything runs: a key that does
//!   not exist or a value of the wrong type is an error naming the `--vary` flag or the
//!   `[sweep.vary]` key. A run that diverges or fails is recorded as such (its status) and the
//!   sweep goes on.
//! - **Order.** The runs go in parallel (rayon) over samples and controllers; the results are
//!   collected in sample order, so the output is byte-identical for any number of threads.
//! - **Shards.** `--shard K/N` runs samples `K S / N .. (K + 1) S / N` (integer division) of the
//!   `S` samples: N disjoint, contiguous parts whose CSV files [`merge`] joins into the bytes
//!   of the whole sweep's CSV ([`csv`] gives the format).

pub mod csv;
pub mod dist;
mod error;
pub mod merge;
mod plan;
mod report;
mod result;
mod shard;
pub mod summary;
#[cfg(test)]
mod tests;
mod variation;

pub use error::SweepError;
pub use plan::{DEFAULT_SAMPLES, Estimate, MAX_SAMPLES, PROBE_SECONDS, Plan, SweepFlags};
pub use result::{Distribution, RunStatus, SampleRow, SweepResult};
pub use shard::{Shard, shard_from_env};
pub use variation::{Origin, Variation};
