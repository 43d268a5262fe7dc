//! The size limit of a trace, [`MAX_TRACE_RECORDS`], checked before a run starts.

use std::path::PathBuf;

use crate::parse::{ScenarioError, Source};
use crate::scenario::{ControllerKind, Scenario};
use crate::trace_settings::Compression;

/// Where a run writes its traces.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TraceTargets {
    /// The MCAP file, if any.
    pub mcap: Option<PathBuf>,
    /// The CSV file, if any (`-`: stdout).
    pub csv: Option<PathBuf>,
}

impl TraceTargets {
    /// Whether any trace is written.
    pub fn any(&self) -> bool {
        self.mcap.is_some() || self.csv.is_some()
    }
}

/// The most records a trace may hold: 1e8. A run whose trace would hold more is refused before
/// it simulates ([`super::Plan::trace_to`]), so that a long `duration` at a short sample time cannot fill
/// the disk: a run of 1e9 samples (the most a run may have) with `trace.every = 1` would write
/// about 160 GB of MCAP and 350 GB of CSV.
///
/// A record of configs/paper.toml (ISMC-NN with 3 nodes, 19 numbers) takes 163 bytes of MCAP
/// with zstd (the default), 288 with LZ4, 522 uncompressed, and 353 bytes of CSV; one of
/// configs/realistic.toml (20 numbers) 169, 295, 531 and 354; one of configs/paper-pid.toml
/// (12 numbers) 107, 180, 348 and 214 (each measured on 50 001 records). So 1e8 records of the
/// paper scenario are about 16 GB of MCAP (52 GB uncompressed) and 35 GB of CSV: 2.8 h of
/// samples at Ts = 1e-4 s with `trace.every = 1`, 28 h with `trace.every = 10`. The limit
/// applies only when a trace is written: not to `run --no-trace` without `--csv`, nor to
/// `compare`.
pub const MAX_TRACE_RECORDS: u64 = 100_000_000;

/// The records a trace of `samples` controller samples holds when it keeps every `every`-th
/// (`trace.every`): the samples k = 0, every, 2 every, ... below `samples`, that is
/// ceil(samples / every). An `every` of 0 (refused by the scenario's checks) counts as 1.
pub fn trace_records(samples: u64, every: u64) -> u64 {
    samples.div_ceil(every.max(1))
}

/// The smallest `trace.every` that keeps a trace of `samples` samples within `max` records
/// (`max` >= 1): ceil(samples / every) <= max exactly when every > (samples - 1) / max.
fn every_within(samples: u64, max: u64) -> u64 {
    samples.saturating_sub(1) / max.max(1) + 1
}

/// The numbers one trace record of `kind` holds: t, the reference's x, v, a, the plant's x and
/// v, the measured x, e, u, u_cmd, the friction and the disturbance; the velocity estimate when
/// the controller estimates one; ISMC's sigma1, theta and km; ISMC-NN's N weights and F_NN,
/// and with the composite law its lambda_min, gate and zeta (and da1, da0, db0 with its
/// model-error regressors, u_model with their compensation, rejected with a residual_limit).
fn record_numbers(scenario: &Scenario, kind: ControllerKind) -> u64 {
    let estimated = |velocity: Option<&ismc_nn::VelocitySource<f64>>| {
        u64::from(matches!(
            velocity,
            Some(ismc_nn::VelocitySource::Estimated { .. })
        ))
    };
    let section = scenario.controller.ismc_nn.as_ref();
    let ismc_velocity = section.map(|c| c.velocity());
    let ismc = ismc_velocity.as_ref();
    let pid = scenario.controller.pid.as_ref().map(|c| &c.velocity);
    12 + match kind {
        ControllerKind::IsmcNn => {
            let composite = section.and_then(|c| c.composite());
            let model_errors = composite.is_some_and(|c| c.model_errors);
            let nodes = section.map_or(0, |c| c.count());
            estimated(ismc)
                + 3
                + nodes as u64
                + 1
                + 3 * u64::from(composite.is_some())
                + 3 * u64::from(model_errors)
                + u64::from(composite.is_some_and(|c| c.compensate_model_errors))
        }
        ControllerKind::Ismc => estimated(ismc) + 3,
        ControllerKind::Pid => estimated(pid),
    }
}

/// Bytes a number of a record takes in an MCAP trace compressed with `compression`, and in a
/// CSV trace: the figures of [`MAX_TRACE_RECORDS`] per number, rounded up, for estimates.
fn bytes_per_number(compression: Option<Compression>) -> f64 {
    match compression {
        Some(Compression::Zstd) => 9.0,
        Some(Compression::Lz4) => 16.0,
        Some(Compression::None) => 30.0,
        // CSV
        None => 19.0,
    }
}

/// The trace of a run of `samples` samples of `ts` (s) of `scenario` (resolved for `kind`)
/// to `outputs`: more than [`MAX_TRACE_RECORDS`] records is refused at `trace.every`, with its
/// records, its estimated sizes (MCAP compressed with `compression`, CSV) and what to do;
/// without a trace there is no limit.
pub(super) fn check(
    source: &Source,
    scenario: &Scenario,
    kind: ControllerKind,
    samples: u64,
    ts: f64,
    compression: Compression,
    outputs: &TraceTargets,
) -> Result<(), ScenarioError> {
    let every = scenario.trace.every;
    let records = trace_records(samples, every);
    if records <= MAX_TRACE_RECORDS || !outputs.any() {
        return Ok(());
    }
    let numbers = record_numbers(scenario, kind) as f64;
    let gb = |format| records as f64 * numbers * bytes_per_number(format) / 1e9;
    let mut sizes = Vec::new();
    if outputs.mcap.is_some() {
        sizes.push(format!(
            "{:.0} GB as MCAP ({})",
            gb(Some(compression)),
            compression.name()
        ));
    }
    if outputs.csv.is_some() {
        sizes.push(format!("{:.0} GB as CSV", gb(None)));
    }
    Err(source.error_at(
        "trace.every",
        format!(
            "found {every}, which keeps {records} records of the {samples} samples \
             (duration = {duration} s at ts = {ts} s), about {sizes}: a trace holds at most \
             {MAX_TRACE_RECORDS} records; expected trace.every = {needed} or more, a shorter \
             `duration`, or --no-trace (without --csv) to run without a trace",
            duration = ismc_nn::Number(scenario.duration),
            sizes = sizes.join(" and "),
            needed = every_within(samples, MAX_TRACE_RECORDS),
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The records of a trace, counted by keeping the samples k with k % every == 0 one by one,
    /// and the smallest `every` within a limit, found by trying each: both agree with the
    /// arithmetic, at the boundaries too.
    #[test]
    fn trace_records_and_the_every_that_fits() {
        for samples in 0..40_u64 {
            for every in 1..12_u64 {
                let kept = (0..samples).filter(|k| k % every == 0).count() as u64;
                assert_eq!(trace_records(samples, every), kept, "{samples}, {every}");
            }
        }
        assert_eq!(trace_records(50_001, 1), 50_001);
        assert_eq!(trace_records(50_001, 10), 5_001);
        for samples in 1..60_u64 {
            for max in 1..8_u64 {
                let smallest = (1..)
                    .find(|&e| (0..samples).filter(|k| k % e == 0).count() as u64 <= max)
                    .expect("every = samples keeps one");
                assert_eq!(every_within(samples, max), smallest, "{samples}, {max}");
            }
        }
        // 1e9 + 1 samples: every = 10 keeps 1e8 + 1 records, 11 keeps 90 909 091.
        assert_eq!(trace_records(1_000_000_001, 10), MAX_TRACE_RECORDS + 1);
        assert_eq!(every_within(1_000_000_001, MAX_TRACE_RECORDS), 11);
    }
}
