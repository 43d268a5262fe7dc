//! Scenario files, the runner, metrics and traces behind the `usm-cli` binary.

pub mod metrics;
pub mod trace;
