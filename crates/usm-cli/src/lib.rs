//! Scenario files, the runner, metrics and traces behind the `usm-cli` binary.
//! Filled in by the CLI issue.
