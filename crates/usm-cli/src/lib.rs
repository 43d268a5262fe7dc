//! Scenario files, the runner, metrics and traces behind the `usm-cli` binary.

pub mod analysis;
pub mod composite_section;
pub mod fit;
pub mod metrics;
pub mod parse;
pub mod plot;
pub mod preset;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod schema;
pub mod sweep;
pub mod trace;
pub mod warnings;
