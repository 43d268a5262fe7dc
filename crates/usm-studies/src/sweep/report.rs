//! The report `sweep` prints: the summary's table, or JSON for scripts.

use super::result::{SweepResult, count};
use super::summary::{Summary, summarize};
use usm_scenario::printable::printable;

impl SweepResult {
    /// The percentiles and wins ([`summary`](super::summary)).
    pub fn summary(&self) -> Summary {
        summarize(self)
    }

    /// The report `sweep` prints: a title line, then the summary's table.
    pub fn table(&self) -> String {
        let runs = self.rows.len();
        let mut text = format!(
            "{}: {} sweep of {}{}, {} ({})\n\n",
            printable(&self.name),
            if self.grid { "grid" } else { "Monte Carlo" },
            count(self.samples as usize, "sample"),
            match self.shard {
                Some(s) => {
                    let r = s.range(self.samples);
                    format!(", shard {}/{} (samples {}..{})", s.k, s.n, r.start, r.end)
                }
                None if self.grid => String::new(),
                None => format!(", seed {}", self.seed),
            },
            count(self.controllers.len(), "controller"),
            count(runs * self.controllers.len(), "run")
        );
        text.push_str(&self.summary().table(runs));
        text
    }

    /// The summary as JSON, for scripts: the sweep's identity and size, and per controller the
    /// runs that ended, diverged and failed, the wins and the spreads (p50, p95, max) of e_ss,
    /// e_rms and u_tv.
    pub fn json(&self) -> String {
        let summary = self.summary();
        let range = self.rows.first().map(|r| r.sample).unwrap_or(0)
            ..self.rows.last().map(|r| r.sample + 1).unwrap_or(0);
        let value = serde_json::json!({
            "scenario": self.name,
            "sweep": self.id,
            "mode": if self.grid { "grid" } else { "monte-carlo" },
            "seed": self.seed,
            "samples": self.samples,
            "shard": self.shard.map(|s| serde_json::json!({"k": s.k, "n": s.n})),
            "ran": { "first": range.start, "end": range.end },
            "vary": self.keys.iter().zip(&self.dists)
                .map(|(k, d)| serde_json::json!({"key": k, "dist": d}))
                .collect::<Vec<_>>(),
            "controllers": summary.controllers,
            "ties": summary.ties,
            "no_winner": summary.no_winner,
        });
        format!("{value:#}\n")
    }
}
