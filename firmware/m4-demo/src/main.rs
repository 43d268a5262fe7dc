//! The firmware: runs the closed loop of the library (ISMC-NN and the on-chip plant, in `f32` on
//! the FPU) for `M4_DEMO_STEPS` samples, prints one `result:` line by semihosting and exits
//! through semihosting, with success, or with failure on any error.
//!
//! Features: none, the paper's 3 nodes; `nodes5`, 5 nodes; `plant-only`, the plant and the
//! reference without the controller (for measuring the controller's share).
#![no_std]
#![no_main]

use cortex_m_rt::{ExceptionFrame, entry, exception};
use cortex_m_semihosting::{debug, hprintln};
use m4_demo::cfmt::LineBuf;
use panic_semihosting as _;

/// The number of samples, from the build-time variable `M4_DEMO_STEPS` (cargo rebuilds when it
/// changes), or [`m4_demo::DEFAULT_STEPS`].
const STEPS: u32 = match option_env!("M4_DEMO_STEPS") {
    Some(s) => parse_steps(s),
    None => m4_demo::DEFAULT_STEPS,
};

/// A decimal `u32`, at compile time: a bad `M4_DEMO_STEPS` fails the build with this message.
const fn parse_steps(s: &str) -> u32 {
    let b = s.as_bytes();
    assert!(
        !b.is_empty(),
        "M4_DEMO_STEPS must be a decimal number of samples"
    );
    let mut n: u32 = 0;
    let mut i = 0;
    while i < b.len() {
        assert!(
            b[i].is_ascii_digit(),
            "M4_DEMO_STEPS must be a decimal number of samples"
        );
        n = match n.checked_mul(10) {
            Some(m) => match m.checked_add((b[i] - b'0') as u32) {
                Some(m) => m,
                None => panic!("M4_DEMO_STEPS must fit in a u32"),
            },
            None => panic!("M4_DEMO_STEPS must fit in a u32"),
        };
        i += 1;
    }
    n
}

/// Prints `msg` and exits QEMU with failure.
fn fail(msg: &dyn core::fmt::Display) -> ! {
    hprintln!("error: {}", msg);
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

#[entry]
fn main() -> ! {
    check_fpu();
    let mut line = LineBuf::<512>::new();
    let written = {
        #[cfg(feature = "plant-only")]
        let outcome = m4_demo::run_plant_only::<f32>(STEPS);
        #[cfg(all(not(feature = "plant-only"), not(feature = "nodes5")))]
        let outcome = m4_demo::run_ismc_nn(&m4_demo::paper_config::<f32>(), STEPS);
        #[cfg(all(not(feature = "plant-only"), feature = "nodes5"))]
        let outcome = m4_demo::run_ismc_nn(&m4_demo::five_node_config::<f32>(), STEPS);
        match outcome {
            Ok(outcome) => m4_demo::write_outcome(&mut line, &outcome),
            Err(e) => fail(&e),
        }
    };
    if written.is_err() {
        fail(&"the result line does not fit its buffer");
    }
    hprintln!("{}", line.as_str());
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// Fails unless the FPU is on: CPACR must give full access to CP10 and CP11 (cortex-m-rt sets it
/// in the reset handler for `eabihf` targets; the library's `f32` code is `vadd.f32`,
/// `vmul.f32`, ... and would fault without it).
fn check_fpu() {
    let Some(peripherals) = cortex_m::Peripherals::take() else {
        fail(&"the core peripherals are already taken");
    };
    // CPACR, the Coprocessor Access Control Register: bits 20-23 are CP10 and CP11.
    let cpacr = peripherals.SCB.cpacr.read();
    if (cpacr >> 20) & 0xF != 0xF {
        fail(&"the FPU is off (CPACR.CP10/CP11 not full access)");
    }
}

#[exception]
#[allow(unsafe_code)]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    hprintln!("error: hard fault at pc = {:#010x}", ef.pc());
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}
