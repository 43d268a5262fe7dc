//! The entry points: `ismc_nn3_*` for 3 nodes, `ismc_nn5_*` for 5, `ismc_nn_status_text`.
//!
//! Each one checks its pointers before it reads or writes through them, and returns an
//! `ISMC_NN_STATUS_*` value ([`IsmcNnStatus`]); the work is done by the generic functions below, on references.
#![allow(unsafe_code)]

use core::ffi::c_char;

use ismc_nn::{Controller, IsmcNnConfig, Measurement, Reference};

use crate::message::MessageBuf;
use crate::types::*;

/// `Ok(())` when `p` is non-null and aligned for `T`.
fn check<T>(p: *const T) -> Result<(), Status> {
    if p.is_null() {
        Err(Status::NullPointer)
    } else if !p.is_aligned() {
        Err(Status::Misaligned)
    } else {
        Ok(())
    }
}

/// The controller in `storage`, after checking the pointer and the marker.
///
/// # Safety
/// `storage`, if non-null and aligned, points to `size_of::<S>()` bytes that the caller owns
/// (readable and writable) and that nothing else accesses during the call.
unsafe fn inner<'a, S, const N: usize>(storage: *mut S) -> Result<&'a mut Inner<N>, Status> {
    let p = storage.cast::<Inner<N>>();
    check(p.cast_const())?;
    // The marker is a u32 at offset 0 (Inner is repr(C)): read it alone, before anything else
    // of the storage is looked at.
    // SAFETY: p is non-null, aligned for Inner (so for u32), and points to the caller's storage.
    unsafe { check_marker(p.cast::<u32>(), N) }?;
    // SAFETY: the marker is written only by `init`, after it has written a whole Inner<N>.
    Ok(unsafe { &mut *p })
}

/// The controller in `storage`, only to read it: as [`inner`], without a mutable reference
/// (`state` takes a `const` pointer, which may point to read-only memory).
///
/// # Safety
/// `storage`, if non-null and aligned, points to `size_of::<S>()` readable bytes that nothing
/// writes during the call.
unsafe fn inner_ref<'a, S, const N: usize>(storage: *const S) -> Result<&'a Inner<N>, Status> {
    let p = storage.cast::<Inner<N>>();
    check(p)?;
    // SAFETY: as in `inner`: non-null, aligned, the caller's storage; the marker read alone.
    unsafe { check_marker(p.cast::<u32>(), N) }?;
    // SAFETY: the marker is written only by `init`, after it has written a whole Inner<N>.
    Ok(unsafe { &*p })
}

/// Checks the two marker words at `words` of a storage of `n` nodes: the first says a
/// controller of `n` nodes is there, the second which layout it was written with.
///
/// # Safety
/// `words` is non-null, aligned for u32, and points to at least two readable u32 of the
/// caller's storage.
unsafe fn check_marker(words: *const u32, n: usize) -> Result<(), Status> {
    // SAFETY: as this function's contract; each word read alone, before anything else.
    let marker = unsafe { words.read() };
    if marker != magic(n) {
        return Err(Status::NotInitialised);
    }
    // SAFETY: as above: the second word.
    if unsafe { words.add(1).read() } != layout(n) {
        return Err(Status::OtherVersion);
    }
    Ok(())
}

fn status_of(code: Result<Status, Status>) -> Status {
    match code {
        Ok(s) | Err(s) => s,
    }
}

/// # Safety
/// As the entry points' documentation says.
unsafe fn default_settings<S: Settings<N>, const N: usize>(
    settings: *mut S,
    config: IsmcNnConfig<f32, N>,
) -> Status {
    if let Err(s) = check(settings.cast_const()) {
        return s;
    }
    // SAFETY: checked non-null and aligned; the caller owns the struct it points to.
    unsafe { settings.write(S::from_config(&config)) };
    Status::Ok
}

/// # Safety
/// As the entry points' documentation says.
unsafe fn init<St, S: Settings<N>, const N: usize>(
    storage: *mut St,
    settings: *const S,
    message: *mut c_char,
    message_size: usize,
) -> Status {
    let mut empty = [0u8; 1];
    // At most MAX_MESSAGE_BYTES are used: a slice is never made of more than isize::MAX bytes
    // (SIZE_MAX as the size would be undefined behaviour), and no message needs more.
    let used = message_size.min(MAX_MESSAGE_BYTES);
    let buffer: &mut [u8] = if message.is_null() || used == 0 {
        &mut empty
    } else {
        // SAFETY: the caller gives `message_size` writable bytes at `message`, of which the
        // first `used` are taken (u8 has no alignment requirement).
        unsafe { core::slice::from_raw_parts_mut(message.cast::<u8>(), used) }
    };
    let mut text = MessageBuf::new(buffer);
    let status = (|| {
        let p = storage.cast::<Inner<N>>();
        check(p.cast_const())?;
        check(settings)?;
        // SAFETY: checked non-null and aligned; the caller's settings struct, only read.
        let settings = unsafe { &*settings };
        let config = settings.to_config(&mut text).ok_or(Status::BadSettings)?;
        let controller = config.build().map_err(|e| {
            text.config_error(&e);
            Status::BadSettings
        })?;
        let state = controller.initial_state();
        // SAFETY: checked non-null and aligned for Inner<N>; the storage is the caller's and
        // of size_of::<Inner<N>>() bytes (the header's ISMC_NN*_SIZE).
        unsafe {
            p.write(Inner {
                magic: magic(N),
                layout: layout(N),
                controller,
                state,
            })
        };
        text.text("ok");
        Ok(Status::Ok)
    })();
    let status = status_of(status);
    if status != Status::Ok && status != Status::BadSettings {
        let s = status.text();
        text.text(s.get(..s.len().saturating_sub(1)).unwrap_or(""));
    }
    text.terminate();
    status
}

/// # Safety
/// As the entry points' documentation says.
#[allow(clippy::too_many_arguments)]
unsafe fn step<St, O: Output<N>, const N: usize>(
    storage: *mut St,
    x_d: f32,
    v_d: f32,
    a_d: f32,
    x: f32,
    v: f32,
    out: *mut O,
) -> Status {
    if let Err(s) = check(out.cast_const()) {
        return s;
    }
    // SAFETY: the caller's storage (see `inner`).
    let inner = match unsafe { inner::<St, N>(storage) } {
        Ok(inner) => inner,
        Err(s) => return s,
    };
    let reference = Reference {
        x: x_d,
        v: v_d,
        a: a_d,
    };
    let output = inner
        .controller
        .step(&mut inner.state, &reference, &Measurement::full(x, v));
    // SAFETY: checked non-null and aligned; the caller's output struct, only written.
    unsafe { out.write(O::from_output(&output)) };
    if output.flags.contains(ismc_nn::Flags::FAULT_INPUT) {
        Status::NonFiniteInput
    } else if output.flags.contains(ismc_nn::Flags::FAULT_NUMERIC) {
        Status::NumericFault
    } else {
        Status::Ok
    }
}

/// # Safety
/// As the entry points' documentation says.
unsafe fn reset<St, const N: usize>(storage: *mut St) -> Status {
    // SAFETY: the caller's storage (see `inner`).
    match unsafe { inner::<St, N>(storage) } {
        Ok(inner) => {
            inner.controller.reset(&mut inner.state);
            Status::Ok
        }
        Err(s) => s,
    }
}

/// # Safety
/// As the entry points' documentation says.
unsafe fn state<St, V: StateView<N>, const N: usize>(storage: *const St, out: *mut V) -> Status {
    if let Err(s) = check(out.cast_const()) {
        return s;
    }
    // SAFETY: the caller's storage (see `inner_ref`); only read here.
    match unsafe { inner_ref::<St, N>(storage) } {
        Ok(inner) => {
            // SAFETY: checked non-null and aligned; the caller's struct, only written.
            unsafe { out.write(V::from_state(&inner.state)) };
            Status::Ok
        }
        Err(s) => s,
    }
}

/// # Safety
/// As the entry points' documentation says.
unsafe fn save<St, const N: usize>(storage: *const St, out: *mut u8, size: usize) -> Status {
    if out.is_null() {
        return Status::NullPointer;
    }
    if size < crate::saved::saved_size(N) {
        return Status::BufferTooSmall;
    }
    // SAFETY: the caller's storage (see `inner_ref`); only read here.
    match unsafe { inner_ref::<St, N>(storage) } {
        Ok(inner) => {
            // SAFETY: the caller gives `size` writable bytes at `out`, of which the first
            // saved_size(N) (checked above) are taken.
            let out = unsafe { core::slice::from_raw_parts_mut(out, crate::saved::saved_size(N)) };
            match crate::saved::save(&inner.state, out) {
                Ok(_) => Status::Ok,
                Err(s) => s,
            }
        }
        Err(s) => s,
    }
}

/// # Safety
/// As the entry points' documentation says.
unsafe fn restore<St, const N: usize>(storage: *mut St, bytes: *const u8, size: usize) -> Status {
    if bytes.is_null() {
        return Status::NullPointer;
    }
    if size != crate::saved::saved_size(N) {
        return Status::BadSavedState;
    }
    // SAFETY: the caller's storage (see `inner`).
    match unsafe { inner::<St, N>(storage) } {
        Ok(inner) => {
            // SAFETY: the caller gives `size` readable bytes at `bytes` (checked to be
            // saved_size(N), a few dozen).
            let bytes = unsafe { core::slice::from_raw_parts(bytes, size) };
            match crate::saved::restore(bytes, &mut inner.state) {
                Ok(()) => Status::Ok,
                Err(s) => s,
            }
        }
        Err(s) => s,
    }
}

/// Fills `settings` with the paper's controller (IV-B): `k1 = 10, k2 = 2000, xi1 = 800,
/// xi2 = 700`, the nominal model of eq. (26) (`a1 = 202, a0 = 248.4, b0 = 4940`),
/// `L = diag(100, 200, 200)`, `gamma = 0.1`, `W(0) = 0`, `km(0) = 0`, `ts = 1e-4` s, and every
/// practical extension off (no output limits, no `km` bound, `sign(theta)`, measured velocity).
///
/// Returns `ISMC_NN_STATUS_NULL_POINTER` or `ISMC_NN_STATUS_MISALIGNED` for a bad pointer.
///
/// # Safety
/// `settings` is NULL or points to an `IsmcNn3Settings` the caller may write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn3_default_settings(settings: *mut IsmcNn3Settings) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { default_settings(settings, IsmcNnConfig::<f32, 3>::paper()) }.code()
}

/// Builds a 3-node controller from `settings` in `controller`, ready for its first step.
///
/// The settings are validated as `IsmcNnConfig::build` of crate `ismc-nn` does; on the first
/// bad one this returns `ISMC_NN_STATUS_BAD_SETTINGS`, leaves `controller` as it was, and
/// writes into `message` what is wrong, e.g. "`k1` = -1: must be > 0" or
/// "`l[2]` = NaN: must be a finite number". `message` (may be NULL) receives at most
/// `message_size` bytes, NUL-terminated (cut to fit; 128 bytes hold every message; nothing is
/// written for a size of 0); "ok" on success, the status's text on a bad pointer. The messages
/// are ASCII: a cut one is still a valid string in any encoding.
///
/// Returns `ISMC_NN_STATUS_NULL_POINTER` / `ISMC_NN_STATUS_MISALIGNED` for a bad `controller`
/// or `settings`.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn3` the caller owns; `settings` is NULL or points
/// to an `IsmcNn3Settings`; `message` is NULL or points to `message_size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn3_init(
    controller: *mut IsmcNn3,
    settings: *const IsmcNn3Settings,
    message: *mut c_char,
    message_size: usize,
) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { init::<_, _, 3>(controller, settings, message, message_size) }.code()
}

/// One sample: the reference `x_d` (mm), `x_d'` (mm/s), `x_d''` (mm/s^2) and the measured
/// position `x` (mm) and velocity `v` (mm/s) at `t_k` (`v` is ignored when the velocity is
/// estimated); writes `u_k` and its parts into `out`. Apply `out->u` over `[t_k, t_k + Ts)`.
///
/// Returns `ISMC_NN_STATUS_OK`; `ISMC_NN_STATUS_NON_FINITE_INPUT` or
/// `ISMC_NN_STATUS_NUMERIC_FAULT` after a step that output the safe value (`out` is written:
/// apply its `u`); `ISMC_NN_STATUS_NULL_POINTER`, `ISMC_NN_STATUS_MISALIGNED` or
/// `ISMC_NN_STATUS_NOT_INITIALISED` without a step (`out` is not written).
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn3` the caller owns, not used by another call
/// during this one; `out` is NULL or points to an `IsmcNn3Output` the caller may write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn3_step(
    controller: *mut IsmcNn3,
    x_d: f32,
    v_d: f32,
    a_d: f32,
    x: f32,
    v: f32,
    out: *mut IsmcNn3Output,
) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { step::<_, _, 3>(controller, x_d, v_d, a_d, x, v, out) }.code()
}

/// Puts the controller back to its state before the first sample (`W(0)`, `km(0)`, no
/// integral), keeping its settings.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn3` the caller owns.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn3_reset(controller: *mut IsmcNn3) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { reset::<_, 3>(controller) }.code()
}

/// Copies what the controller remembers (the weights `W` the next step uses, `km`, the error
/// integral, ...) into `out`.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn3` the caller owns; `out` is NULL or points to an
/// `IsmcNn3State` the caller may write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn3_state(
    controller: *const IsmcNn3,
    out: *mut IsmcNn3State,
) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { state::<_, _, 3>(controller, out) }.code()
}

/// Writes the controller's learned state (`W`, `km`, the error integral `z`) into `out`:
/// `ISMC_NN3_SAVED_SIZE` bytes of a versioned, checked format that `ismc_nn3_restore` of this
/// or a later version of the library reads back (a byte copy of the storage is refused by
/// another version). Returns `ISMC_NN_STATUS_BUFFER_TOO_SMALL` (nothing written) when `size` is
/// below `ISMC_NN3_SAVED_SIZE`.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn3` the caller owns; `out` is NULL or points to
/// `size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn3_save(
    controller: *const IsmcNn3,
    out: *mut u8,
    size: usize,
) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { save::<_, 3>(controller, out, size) }.code()
}

/// Restores learned state that `ismc_nn3_save` wrote (`size` must be `ISMC_NN3_SAVED_SIZE`) into
/// an initialised controller: its `W`, `km` and error integral, its settings kept. Bytes that are
/// not such state (another size, node count or format, a failed checksum, a value that is not
/// finite, a negative `km`) give `ISMC_NN_STATUS_BAD_SAVED_STATE` and leave the controller as it
/// was.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn3` the caller owns; `bytes` is NULL or points to
/// `size` readable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn3_restore(
    controller: *mut IsmcNn3,
    bytes: *const u8,
    size: usize,
) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { restore::<_, 3>(controller, bytes, size) }.code()
}

/// Fills `settings` with the paper's controller (IV-B) with 5 nodes: as
/// `ismc_nn3_default_settings`, with `L = diag(100, 200, 200, 200, 200)`.
///
/// # Safety
/// `settings` is NULL or points to an `IsmcNn5Settings` the caller may write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn5_default_settings(settings: *mut IsmcNn5Settings) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { default_settings(settings, five_node_defaults()) }.code()
}

/// Builds a 5-node controller from `settings` in `controller`: as `ismc_nn3_init`.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn5` the caller owns; `settings` is NULL or points
/// to an `IsmcNn5Settings`; `message` is NULL or points to `message_size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn5_init(
    controller: *mut IsmcNn5,
    settings: *const IsmcNn5Settings,
    message: *mut c_char,
    message_size: usize,
) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { init::<_, _, 5>(controller, settings, message, message_size) }.code()
}

/// One sample of a 5-node controller: as `ismc_nn3_step`.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn5` the caller owns, not used by another call
/// during this one; `out` is NULL or points to an `IsmcNn5Output` the caller may write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn5_step(
    controller: *mut IsmcNn5,
    x_d: f32,
    v_d: f32,
    a_d: f32,
    x: f32,
    v: f32,
    out: *mut IsmcNn5Output,
) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { step::<_, _, 5>(controller, x_d, v_d, a_d, x, v, out) }.code()
}

/// Puts a 5-node controller back to its state before the first sample: as `ismc_nn3_reset`.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn5` the caller owns.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn5_reset(controller: *mut IsmcNn5) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { reset::<_, 5>(controller) }.code()
}

/// Copies what a 5-node controller remembers into `out`: as `ismc_nn3_state`.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn5` the caller owns; `out` is NULL or points to an
/// `IsmcNn5State` the caller may write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn5_state(
    controller: *const IsmcNn5,
    out: *mut IsmcNn5State,
) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { state::<_, _, 5>(controller, out) }.code()
}

/// Writes a 5-node controller's learned state into `out` (`ISMC_NN5_SAVED_SIZE` bytes): as
/// `ismc_nn3_save`.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn5` the caller owns; `out` is NULL or points to
/// `size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn5_save(
    controller: *const IsmcNn5,
    out: *mut u8,
    size: usize,
) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { save::<_, 5>(controller, out, size) }.code()
}

/// Restores a 5-node controller's learned state from `ismc_nn5_save`'s bytes: as
/// `ismc_nn3_restore`.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn5` the caller owns; `bytes` is NULL or points to
/// `size` readable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn5_restore(
    controller: *mut IsmcNn5,
    bytes: *const u8,
    size: usize,
) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { restore::<_, 5>(controller, bytes, size) }.code()
}

/// What a status code means, as a static NUL-terminated string ("unknown status" for a value
/// that is none of the `ISMC_NN_STATUS_*`).
#[unsafe(no_mangle)]
pub extern "C" fn ismc_nn_status_text(status: IsmcNnStatus) -> *const c_char {
    let text: &'static str = Status::from_code(status).map_or("unknown status\0", Status::text);
    text.as_ptr().cast()
}

/// The C ABI version of the library linked, `ISMC_NN_ABI_VERSION` of its header: compare it with
/// the header's at start-up (a library and header of different versions disagree on the
/// structs' layout).
#[unsafe(no_mangle)]
pub extern "C" fn ismc_nn_abi_version() -> u32 {
    ISMC_NN_ABI_VERSION
}
