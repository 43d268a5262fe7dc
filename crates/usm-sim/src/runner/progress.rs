//! How far a run has come, told from inside its sample loop.

/// Told how far a run has come, from inside its sample loop: the library's side of a progress
/// display, which knows nothing of terminals (the binary draws a bar on one). `()` observes
/// nothing.
pub trait Progress {
    /// `done` of the run's `total` controller samples have been simulated. Called before the
    /// first sample (`done = 0`) and then every [`PROGRESS_EVERY`] samples, so it may be slow
    /// compared with a sample; not called at the end (the run's result says it ended).
    fn update(&mut self, done: u64, total: u64);
}

impl Progress for () {
    fn update(&mut self, _done: u64, _total: u64) {}
}

/// Samples between two calls of [`Progress::update`] (a power of two, so that the loop's check
/// is one mask): 4096, some 2 ms of a typical run.
pub const PROGRESS_EVERY: u64 = 1 << 12;
