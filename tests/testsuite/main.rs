//! The end-to-end tests of `usm-cli`: the binary on the shipped scenarios and on bad input,
//! its traces and figures read back, and the libraries it is made of where a test needs them.
//! One test binary (a module per topic), so that the workspace links it once.

mod support;

mod analyze;
mod analyze_loops;
mod blocked_reads;
mod composite;
mod composite_claims;
mod composite_compensation;
mod composite_faults;
mod composite_model_error;
mod composite_trial;
mod composite_weights;
mod concurrent_commits;
mod ctl;
mod damaged_traces;
mod end_to_end;
mod faults;
mod feasibility;
mod fit;
mod fuzz_regressions;
mod golden;
mod io;
mod messages;
mod moves;
mod overwrites;
mod parse;
mod plot;
mod portable;
mod presets;
mod schema;
mod set_elements;
mod slurm;
mod sweep;
mod trace_rows;
