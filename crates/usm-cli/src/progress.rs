//! Progress bars on stderr (indicatif), drawn only when stderr is a terminal, from a second
//! after a command starts, and cleared before anything else is printed.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use usm_sim::runner::Progress;

/// A progress bar on stderr, for a run that takes longer than [`RunBar::SHOW_AFTER`] of wall time:
/// drawn only when stderr is a terminal (never into a pipe or a file), with `--json` too (it is
/// on stderr, and cleared before the report is printed), but not when `--csv -` streams the CSV
/// to a terminal too. The sample loop tells it how far it
/// has come every few thousand samples ([`usm_sim::runner::PROGRESS_EVERY`]), so it costs the loop
/// nothing measurable. Dropped (at the end, on an error or a signal), it clears itself.
pub struct RunBar {
    label: String,
    /// When the command started: the bar appears once it has been running this long.
    started: Instant,
    /// Whether stderr is a terminal (and the bar may be drawn).
    pub on: bool,
    bar: Option<indicatif::ProgressBar>,
}

impl RunBar {
    /// How long a command runs before its bar appears.
    const SHOW_AFTER: Duration = Duration::from_secs(1);

    /// A bar labelled `label` for a command that started at `started`.
    pub fn new(label: String, started: Instant) -> Self {
        Self {
            label,
            started,
            on: std::io::stderr().is_terminal(),
            bar: None,
        }
    }
}

impl Progress for RunBar {
    fn update(&mut self, done: u64, total: u64) {
        if !self.on {
            return;
        }
        // The bar exists, hidden, from the first update, so that its estimate of the time left
        // follows the run from its start: made only when it appears, it would take the jump from
        // 0 to `done` as the rate and say "0s left" for seconds.
        let bar = self.bar.get_or_insert_with(|| {
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(total),
                indicatif::ProgressDrawTarget::hidden(),
            );
            let style = indicatif::ProgressStyle::with_template(
                "{prefix} {wide_bar} {percent:>3}% of {human_len} samples, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_prefix(self.label.clone());
            bar
        });
        if bar.is_hidden() && self.started.elapsed() >= Self::SHOW_AFTER {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
        bar.set_position(done);
    }
}

impl Drop for RunBar {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// A progress bar on stderr, drawn only when stderr is a terminal, from one second after the
/// start: over the samples while they are checked, then over the runs; cleared when dropped.
pub struct SweepBar {
    bar: Option<indicatif::ProgressBar>,
    started: Instant,
}

impl SweepBar {
    /// A bar for a sweep that starts now.
    pub fn new() -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::hidden())
        });
        Self {
            bar,
            started: Instant::now(),
        }
    }

    /// Starts a phase of `total` steps, each a `unit` ("samples", "runs").
    pub fn phase(&self, prefix: &str, total: u64, unit: &str) {
        if let Some(bar) = &self.bar {
            let style = indicatif::ProgressStyle::with_template(&format!(
                "{{prefix}} {{wide_bar}} {{percent:>3}}% of {{human_len}} {unit}, {{eta}} left"
            ))
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_prefix(prefix.to_owned());
            bar.set_length(total);
            bar.reset();
        }
    }

    /// A line on stderr, with the bar (if drawn) out of its way.
    pub fn note(&self, text: &str) {
        let write = || crate::output::note(text);
        match &self.bar {
            Some(bar) => bar.suspend(write),
            None => write(),
        }
    }

    /// `done` steps of the phase are done.
    pub fn update(&self, done: u64) {
        if let Some(bar) = &self.bar {
            if bar.is_hidden() && self.started.elapsed() >= Duration::from_secs(1) {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
            bar.set_position(done);
        }
    }
}

impl Drop for SweepBar {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}
