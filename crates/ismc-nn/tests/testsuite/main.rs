//! The integration tests of `ismc-nn`, one test binary with a module per topic.

mod common;

mod composite;
mod composite_compensation;
mod composite_model_error;
mod equations;
mod fig4;
mod footprint;
mod invariants;
mod missed;
mod pid;
mod pid_windup;
mod practical;
mod precision;
mod properties;
mod serde;
mod validation;
