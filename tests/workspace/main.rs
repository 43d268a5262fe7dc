//! The workspace-level tests: the paper's results on the closed loop, the flat loop the
//! benches measure the runner against, and the firmware's loop on the host (and under QEMU).

mod bare_loop;
mod closed_loop;
mod firmware;
