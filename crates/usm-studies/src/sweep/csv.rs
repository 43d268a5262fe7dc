//! The CSV file of a sweep: every sample's values and every controller's metrics.
//!
//! ```text
//! # usm-cli sweep 3f1c0d9a6b2e4f70 samples=64
//! # scenario "sweep", monte-carlo, seed 1, controllers ismc-nn,ismc,pid
//! # vary plant.a1 = uniform(-20.0%, 20.0%)
//! # built by usm-cli 0.1.0
//! # shard 1/4 samples 16..32
//! sample,plant.a1,ismc-nn.status,ismc-nn.e_ss,ismc-nn.e_rms,...
//! 16,205.3170637749938,ok,0.000126,...
//! ```
//!
//! - The first line names the sweep: its identity ([`super::Plan::id`], a hash of the scenario
//!   after `--set`, the variations, mode, seed, sample count and controllers) and its sample
//!   count; the next lines say the same in words, one `# vary` line per varied setting, then
//!   what else the results depend on: the version of the tool that ran them, and (for a CSV
//!   reference) `# reference.path data: HASH (FNV-1a of its N bytes)`. They are the same in
//!   every shard of a sweep and in the file of the whole sweep.
//! - `# shard K/N samples A..B` follows in a shard's file only (samples A to B - 1); `merge`
//!   checks it and leaves it out.
//! - Then the header and one row per sample, in sample order: `sample` (its index in the whole
//!   sweep), each varied setting's value as `--set` takes it (so `--set KEY=VALUE` re-runs
//!   the sample), then per controller `<controller>.status` (`ok`, `diverged` or `failed`) and
//!   its metrics, `e_ss, e_rms, e_max, iae` (mm, mm s), `u_rms` (V), `u_tv` (V/s), `sat_frac`
//!   and `faults`; empty for a run that did not end (and `e_ss` when the run scored none).
//!
//! Numbers are written as Rust's shortest text that reads back to the same `f64`. A cell that
//! holds a comma, a quote or a line break is quoted (RFC 4180).

use super::result::{RunStatus, SweepResult};
use super::shard::Shard;

/// The metrics each controller has columns for, in order.
pub const METRICS: [&str; 8] = [
    "e_ss", "e_rms", "e_max", "iae", "u_rms", "u_tv", "sat_frac", "faults",
];

/// A CSV cell: quoted when it must be.
pub fn cell(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// The lines that name the sweep (without the shard line), each ending in a newline.
pub fn identity(result: &SweepResult) -> String {
    let mut text = format!(
        "# usm-cli sweep {} samples={}\n# scenario {:?}, {}, seed {}, controllers {}\n",
        result.id,
        result.samples,
        result.name,
        if result.grid { "grid" } else { "monte-carlo" },
        result.seed,
        result
            .controllers
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(",")
    );
    for (key, dist) in result.keys.iter().zip(&result.dists) {
        text.push_str(&format!("# vary {key} = {dist}\n"));
    }
    for line in &result.sources {
        text.push_str(&format!("# {line}\n"));
    }
    text
}

/// The shard line of a part's file.
pub fn shard_line(shard: Shard, samples: u64) -> String {
    let r = shard.range(samples);
    format!(
        "# shard {}/{} samples {}..{}\n",
        shard.k, shard.n, r.start, r.end
    )
}

/// The header row.
pub fn header(result: &SweepResult) -> String {
    let mut cells = vec!["sample".to_owned()];
    cells.extend(result.keys.iter().map(|k| cell(k)));
    for c in &result.controllers {
        cells.push(format!("{c}.status"));
        cells.extend(METRICS.iter().map(|m| format!("{c}.{m}")));
    }
    cells.join(",") + "\n"
}

/// The whole file.
pub fn write(result: &SweepResult) -> String {
    let mut text = identity(result);
    if let Some(shard) = result.shard {
        text.push_str(&shard_line(shard, result.samples));
    }
    text.push_str(&header(result));
    for row in &result.rows {
        let mut cells = vec![row.sample.to_string()];
        cells.extend(row.values.iter().map(|v| cell(v)));
        for run in &row.runs {
            cells.push(run.word().to_owned());
            match run {
                RunStatus::Ended(m) => {
                    let number = |x: f64| format!("{x:?}");
                    cells.push(m.e_ss.map(number).unwrap_or_default());
                    for x in [m.e_rms, m.e_max, m.iae, m.u_rms, m.u_tv, m.sat_frac] {
                        cells.push(number(x));
                    }
                    cells.push(m.faults.to_string());
                }
                _ => cells.extend(METRICS.iter().map(|_| String::new())),
            }
        }
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    text
}

impl SweepResult {
    /// The CSV file's text (see the module's documentation).
    pub fn csv(&self) -> String {
        write(self)
    }
}
