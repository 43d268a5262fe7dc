//! Workspace-level tests (`tests/`) and benches (`benches/`) for the ISMC-NN controller
//! (`ismc-nn`) and the ultrasonic-motor simulator (`usm-plant`).
//!
//! Its one module, [`bare_loop`], is the paper scenario written as one flat function: the floor
//! that `cargo bench` measures the runner against.

pub mod bare_loop;
