//! The firmware's loop (3 nodes, f32) run on the host, printing the firmware's result line.
//!
//! Built in this project's own workspace, where nothing turns on `std` in `ismc-nn` or
//! nalgebra, the controller's `exp` is the `libm` crate's `expf`, as on the chip; so this line
//! and the firmware's under QEMU must be identical (`tests/workspace/firmware.rs` checks it):
//!
//! ```sh
//! cargo run --release --example host --target x86_64-unknown-linux-gnu
//! ```
//!
//! The number of samples is the first argument (default [`m4_demo::DEFAULT_STEPS`]).

use std::process::ExitCode;

fn main() -> ExitCode {
    let steps = match std::env::args().nth(1).map(|a| a.parse::<u32>()) {
        None => m4_demo::DEFAULT_STEPS,
        Some(Ok(n)) => n,
        Some(Err(e)) => {
            eprintln!("error: the number of samples must be a decimal u32: {e}");
            return ExitCode::from(2);
        }
    };
    match m4_demo::run_ismc_nn(&m4_demo::paper_config::<f32>(), steps) {
        Ok(outcome) => {
            let mut line = String::new();
            match m4_demo::write_outcome(&mut line, &outcome) {
                Ok(()) => {
                    println!("{line}");
                    ExitCode::SUCCESS
                }
                Err(_) => {
                    eprintln!("error: the result line cannot be formatted");
                    ExitCode::FAILURE
                }
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
