//! Studies of ultrasonic-motor control scenarios, each useful alone from Rust:
//!
//! - [`analysis`]: the linear sampled loop of a scenario's controller (its poles, gain and
//!   phase margins at the plant input, sensitivity peak), from a checked plan;
//! - [`fit`]: the least-squares weights of the jump-basis network of eq. (3)-(5) for a
//!   friction model (Fig. 4), over a range, a sine or the velocities of a run;
//! - [`sweep`]: Monte Carlo and grid studies of a scenario over the spread of its settings,
//!   their shards, their summary and [`sweep::merge`];
//! - [`figures`]: the figures of a trace, a comparison, a fit and a sweep, as data.
//!
//! A study that cannot handle a valid scenario says which key ([`StudyError`]); the caller
//! locates it in the file (`usm_scenario::parse::Source::error_at`).

pub mod analysis;
pub mod figures;
pub mod fit;
pub mod sweep;

/// A scenario that a study cannot handle, though it can run: the key path at fault and what
/// is wrong with it, for the caller to locate in the file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StudyError {
    /// The key path of the setting, e.g. `sensor.delay`.
    pub key: String,
    /// What was found and what was expected.
    pub message: String,
}

impl StudyError {
    /// The error at `key` with `message`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for StudyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "`{}`: {}", self.key, self.message)
    }
}

impl std::error::Error for StudyError {}
