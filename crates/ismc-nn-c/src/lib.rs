//! The ISMC-NN controller of crate `ismc-nn` for C firmware: a C ABI in `f32`, with 3 nodes
//! (the paper's, symbols `ismc_nn3_*`) or 5 nodes (symbols `ismc_nn5_*`), built as a static
//! library for `thumbv7em-none-eabihf` (Cortex-M4F) and for the host, with the header
//! `include/ismc_nn.h` generated from this crate by cbindgen.
//!
//! The C side:
//!
//! ```c
//! #include "ismc_nn.h"
//!
//! static IsmcNn3 controller;            /* ISMC_NN3_SIZE bytes, no heap */
//!
//! void control_init(void) {
//!     IsmcNn3Settings s;
//!     char message[128];
//!     ismc_nn3_default_settings(&s);    /* the paper's gains, eq. (26), L = diag(100, 200, 200) */
//!     s.has_u_min = 1; s.u_min = -10.0f;
//!     s.has_u_max = 1; s.u_max = 10.0f;
//!     if (ismc_nn3_init(&controller, &s, message, sizeof message) != ISMC_NN_STATUS_OK) {
//!         /* message: e.g. "`k1` = -1: must be > 0" */
//!     }
//! }
//!
//! void control_tick(float x_d, float v_d, float a_d, float x, float v) {  /* every Ts */
//!     IsmcNn3Output out;
//!     IsmcNnStatus status = ismc_nn3_step(&controller, x_d, v_d, a_d, x, v, &out);
//!     if (status == ISMC_NN_STATUS_OK || status == ISMC_NN_STATUS_NON_FINITE_INPUT ||
//!         status == ISMC_NN_STATUS_NUMERIC_FAULT)
//!         drive_volts(out.u);           /* always finite, inside the limits */
//!     else
//!         drive_volts(0.0f);            /* no controller: `out` was not written */
//! }
//! ```
//!
//! - **Settings** are a plain struct ([`IsmcNn3Settings`], [`IsmcNn5Settings`]) with the fields
//!   of [`ismc_nn::IsmcNnConfig`] in the same units; `ismc_nn3_default_settings` fills in the
//!   paper's. `ismc_nn3_init` validates them with the crate's own validation
//!   ([`ismc_nn::IsmcNnConfig::build`]) and, on a bad value, returns
//!   `ISMC_NN_STATUS_BAD_SETTINGS` with a message naming the parameter.
//! - **The controller** ([`IsmcNn3`], [`IsmcNn5`]) is opaque storage of [`ISMC_NN3_SIZE`]
//!   (resp. [`ISMC_NN5_SIZE`]) bytes, aligned to [`ISMC_NN3_ALIGN`]: C declares it (a `static`
//!   usually), init builds the controller in it; nothing is allocated.
//! - **A step** (`ismc_nn3_step`) takes the reference and the measurement as numbers and fills
//!   an output struct with `u` and its parts (eq. (22)), `sigma1`, `theta`, `km`, `W`, `F_NN`
//!   and the flags.
//! - **Learned state** (`W`, `km`, `z`) is saved with `ismc_nn3_save` into
//!   [`ISMC_NN3_SAVED_SIZE`] bytes of a versioned, checked format, and restored into an
//!   initialised controller with `ismc_nn3_restore`, across versions of the library. A byte copy
//!   of the storage is a second controller for the same library only: its second marker word
//!   holds a hash of the ABI version ([`ISMC_NN_ABI_VERSION`]) and the layout, and a storage
//!   written by another version is refused (`ISMC_NN_STATUS_OTHER_VERSION`).
//! - **Sizes**: every struct's size is a constant of the header (`ISMC_NN3_SETTINGS_SIZE`, ...),
//!   for C to check at compile time against the compiler's own layout:
//!   `_Static_assert(sizeof(IsmcNn3Settings) == ISMC_NN3_SETTINGS_SIZE, "ismc_nn.h");` (C11;
//!   `static_assert` in C++). The statuses are `int32_t` (`IsmcNnStatus`), not a C enum.
//!
//! No panic crosses the boundary: every entry point checks its pointers (null, misaligned) and
//! returns an [`IsmcNnStatus`]; the step is the crate's, which never panics and never returns a
//! non-finite `u` (a non-finite input gives the safe output and a status saying so). On
//! `thumbv7em-none-eabihf` the library is `no_std` with its own panic handler, which no entry
//! point can reach (the linked firmware does not even contain it: `make no-panic` in
//! `firmware/c-demo`); the target's panic strategy is `abort`. On the host it links `std`, and a panic
//! (none is reachable) that reached an `extern "C"` function would abort the process, never
//! unwind into C.
#![cfg_attr(target_os = "none", no_std)]

mod ffi;
mod message;
mod saved;
mod types;

pub use ffi::*;
pub use types::*;

/// On the bare-metal target the library brings its own panic handler, and no entry point can
/// reach it: `make no-panic` in `firmware/c-demo` links a firmware that keeps every entry point
/// of the header (and, with `--gc-sections`, exactly the code they can reach) and fails if this
/// handler or any of `core::panicking` is left in it (CI runs it). What makes that hold: the
/// pointers are checked before use, array indices are constants or `get`, the step is
/// `Controller::step`, which never panics, and the messages are written without `core::fmt`
/// (whose dynamic dispatch could not be followed). Should it ever be reached, the core stops
/// here rather than run on with a broken controller.
#[cfg(all(target_os = "none", not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
