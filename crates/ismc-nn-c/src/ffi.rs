//! The entry points: `ismc_nn3_*` for 3 nodes, `ismc_nn5_*` for 5, `ismc_nn_status_text`.
//!
//! Each one checks its pointers before it reads or writes through them, and returns an
//! [`IsmcNnStatus`]; the work is done by the generic functions below, on references.
#![allow(unsafe_code)]

use core::ffi::c_char;

use ismc_nn::{Controller, IsmcNnConfig, Measurement, Reference};

use crate::message::MessageBuf;
use crate::types::*;

/// `Ok(())` when `p` is non-null and aligned for `T`.
fn check<T>(p: *const T) -> Result<(), IsmcNnStatus> {
    if p.is_null() {
        Err(IsmcNnStatus::NullPointer)
    } else if !p.is_aligned() {
        Err(IsmcNnStatus::Misaligned)
    } else {
        Ok(())
    }
}

/// The controller in `storage`, after checking the pointer and the marker.
///
/// # Safety
/// `storage`, if non-null and aligned, points to `size_of::<S>()` bytes that the caller owns
/// (readable and writable) and that nothing else accesses during the call.
unsafe fn inner<'a, S, const N: usize>(storage: *mut S) -> Result<&'a mut Inner<N>, IsmcNnStatus> {
    let p = storage.cast::<Inner<N>>();
    check(p.cast_const())?;
    // The marker is a u32 at offset 0 (Inner is repr(C)): read it alone, before anything else
    // of the storage is looked at.
    // SAFETY: p is non-null, aligned for Inner (so for u32), and points to the caller's storage.
    let marker = unsafe { p.cast::<u32>().read() };
    if marker != magic(N) {
        return Err(IsmcNnStatus::NotInitialised);
    }
    // SAFETY: the marker is written only by `init`, after it has written a whole Inner<N>.
    Ok(unsafe { &mut *p })
}

/// The controller in `storage`, only to read it: as [`inner`], without a mutable reference
/// (`state` takes a `const` pointer, which may point to read-only memory).
///
/// # Safety
/// `storage`, if non-null and aligned, points to `size_of::<S>()` readable bytes that nothing
/// writes during the call.
unsafe fn inner_ref<'a, S, const N: usize>(
    storage: *const S,
) -> Result<&'a Inner<N>, IsmcNnStatus> {
    let p = storage.cast::<Inner<N>>();
    check(p)?;
    // SAFETY: as in `inner`: non-null, aligned, the caller's storage; the marker read alone.
    let marker = unsafe { p.cast::<u32>().read() };
    if marker != magic(N) {
        return Err(IsmcNnStatus::NotInitialised);
    }
    // SAFETY: the marker is written only by `init`, after it has written a whole Inner<N>.
    Ok(unsafe { &*p })
}

fn status_of(code: Result<IsmcNnStatus, IsmcNnStatus>) -> IsmcNnStatus {
    match code {
        Ok(s) | Err(s) => s,
    }
}

/// # Safety
/// As the entry points' documentation says.
unsafe fn default_settings<S: Settings<N>, const N: usize>(
    settings: *mut S,
    config: IsmcNnConfig<f32, N>,
) -> IsmcNnStatus {
    if let Err(s) = check(settings.cast_const()) {
        return s;
    }
    // SAFETY: checked non-null and aligned; the caller owns the struct it points to.
    unsafe { settings.write(S::from_config(&config)) };
    IsmcNnStatus::Ok
}

/// # Safety
/// As the entry points' documentation says.
unsafe fn init<St, S: Settings<N>, const N: usize>(
    storage: *mut St,
    settings: *const S,
    message: *mut c_char,
    message_size: usize,
) -> IsmcNnStatus {
    let mut empty = [0u8; 1];
    let buffer: &mut [u8] = if message.is_null() || message_size == 0 {
        &mut empty
    } else {
        // SAFETY: the caller gives `message_size` writable bytes at `message` (u8 has no
        // alignment requirement).
        unsafe { core::slice::from_raw_parts_mut(message.cast::<u8>(), message_size) }
    };
    let mut text = MessageBuf::new(buffer);
    let status = (|| {
        let p = storage.cast::<Inner<N>>();
        check(p.cast_const())?;
        check(settings)?;
        // SAFETY: checked non-null and aligned; the caller's settings struct, only read.
        let settings = unsafe { &*settings };
        let config = settings
            .to_config(&mut text)
            .ok_or(IsmcNnStatus::BadSettings)?;
        let controller = config.build().map_err(|e| {
            text.config_error(&e);
            IsmcNnStatus::BadSettings
        })?;
        let state = controller.initial_state();
        // SAFETY: checked non-null and aligned for Inner<N>; the storage is the caller's and
        // of size_of::<Inner<N>>() bytes (the header's ISMC_NN*_SIZE).
        unsafe {
            p.write(Inner {
                magic: magic(N),
                controller,
                state,
            })
        };
        text.text("ok");
        Ok(IsmcNnStatus::Ok)
    })();
    let status = status_of(status);
    if status != IsmcNnStatus::Ok && status != IsmcNnStatus::BadSettings {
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
) -> IsmcNnStatus {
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
        IsmcNnStatus::NonFiniteInput
    } else if output.flags.contains(ismc_nn::Flags::FAULT_NUMERIC) {
        IsmcNnStatus::NumericFault
    } else {
        IsmcNnStatus::Ok
    }
}

/// # Safety
/// As the entry points' documentation says.
unsafe fn reset<St, const N: usize>(storage: *mut St) -> IsmcNnStatus {
    // SAFETY: the caller's storage (see `inner`).
    match unsafe { inner::<St, N>(storage) } {
        Ok(inner) => {
            inner.controller.reset(&mut inner.state);
            IsmcNnStatus::Ok
        }
        Err(s) => s,
    }
}

/// # Safety
/// As the entry points' documentation says.
unsafe fn state<St, V: StateView<N>, const N: usize>(
    storage: *const St,
    out: *mut V,
) -> IsmcNnStatus {
    if let Err(s) = check(out.cast_const()) {
        return s;
    }
    // SAFETY: the caller's storage (see `inner_ref`); only read here.
    match unsafe { inner_ref::<St, N>(storage) } {
        Ok(inner) => {
            // SAFETY: checked non-null and aligned; the caller's struct, only written.
            unsafe { out.write(V::from_state(&inner.state)) };
            IsmcNnStatus::Ok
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
    unsafe { default_settings(settings, IsmcNnConfig::<f32, 3>::paper()) }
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
    unsafe { init::<_, _, 3>(controller, settings, message, message_size) }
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
    unsafe { step::<_, _, 3>(controller, x_d, v_d, a_d, x, v, out) }
}

/// Puts the controller back to its state before the first sample (`W(0)`, `km(0)`, no
/// integral), keeping its settings.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn3` the caller owns.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn3_reset(controller: *mut IsmcNn3) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { reset::<_, 3>(controller) }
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
    unsafe { state::<_, _, 3>(controller, out) }
}

/// Fills `settings` with the paper's controller (IV-B) with 5 nodes: as
/// `ismc_nn3_default_settings`, with `L = diag(100, 200, 200, 200, 200)`.
///
/// # Safety
/// `settings` is NULL or points to an `IsmcNn5Settings` the caller may write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn5_default_settings(settings: *mut IsmcNn5Settings) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { default_settings(settings, five_node_defaults()) }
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
    unsafe { init::<_, _, 5>(controller, settings, message, message_size) }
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
    unsafe { step::<_, _, 5>(controller, x_d, v_d, a_d, x, v, out) }
}

/// Puts a 5-node controller back to its state before the first sample: as `ismc_nn3_reset`.
///
/// # Safety
/// `controller` is NULL or points to an `IsmcNn5` the caller owns.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ismc_nn5_reset(controller: *mut IsmcNn5) -> IsmcNnStatus {
    // SAFETY: as this function's contract.
    unsafe { reset::<_, 5>(controller) }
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
    unsafe { state::<_, _, 5>(controller, out) }
}

/// What a status code means, as a static NUL-terminated string ("unknown status" for a value
/// that is none of `IsmcNnStatus`). Unsigned, as C compilers make an enum without negative
/// values: an `IsmcNnStatus` passes without a signedness conversion (clang's `-Wconversion`).
#[unsafe(no_mangle)]
pub extern "C" fn ismc_nn_status_text(status: u32) -> *const c_char {
    let text: &'static str = match status {
        0 => IsmcNnStatus::Ok.text(),
        1 => IsmcNnStatus::NullPointer.text(),
        2 => IsmcNnStatus::Misaligned.text(),
        3 => IsmcNnStatus::NotInitialised.text(),
        4 => IsmcNnStatus::BadSettings.text(),
        5 => IsmcNnStatus::NonFiniteInput.text(),
        6 => IsmcNnStatus::NumericFault.text(),
        _ => "unknown status\0",
    };
    text.as_ptr().cast()
}
