//! The C types: status codes, flags, settings, outputs, and the opaque controller storage.

use ismc_nn::{
    FaultAction, FrictionVelocity, IsmcNn, IsmcNnConfig, IsmcNnOutput, IsmcNnState, NominalModel,
    SVector, SurfaceGains, VelocitySource,
};

use crate::message::MessageBuf;

/// What an entry point returns: every function of this library but `ismc_nn_status_text` (a
/// string) and `ismc_nn_abi_version` returns one of the `ISMC_NN_STATUS_*` values; none panics.
/// A 32-bit integer, not a C enum, whose size would be the compiler's choice.
pub type IsmcNnStatus = i32;

/// Done.
pub const ISMC_NN_STATUS_OK: IsmcNnStatus = 0;
/// A pointer argument is NULL (the only one that may be NULL is `init`'s `message`).
pub const ISMC_NN_STATUS_NULL_POINTER: IsmcNnStatus = 1;
/// A pointer argument is not aligned for its type (the controller storage: to
/// `ISMC_NN3_ALIGN` / `ISMC_NN5_ALIGN` bytes; the structs: to 4 bytes).
pub const ISMC_NN_STATUS_MISALIGNED: IsmcNnStatus = 2;
/// The controller storage does not hold a controller: `init` has not succeeded on it (a
/// zeroed `static` gives this), or it holds one of the other node count.
pub const ISMC_NN_STATUS_NOT_INITIALISED: IsmcNnStatus = 3;
/// The settings cannot make a working controller; `init`'s message names the parameter, its
/// value and what would be right. The storage is left as it was.
pub const ISMC_NN_STATUS_BAD_SETTINGS: IsmcNnStatus = 4;
/// An input of `step` was NaN or infinite: the output holds the safe `u` of the fault action
/// (apply it), the flag `ISMC_NN_FLAG_FAULT_INPUT` is set, and the controller's state did not
/// move but for its count of missed samples.
pub const ISMC_NN_STATUS_NON_FINITE_INPUT: IsmcNnStatus = 5;
/// A value computed in `step` was not finite (e.g. with absurd gains): as
/// `ISMC_NN_STATUS_NON_FINITE_INPUT`, with the flag `ISMC_NN_FLAG_FAULT_NUMERIC`.
pub const ISMC_NN_STATUS_NUMERIC_FAULT: IsmcNnStatus = 6;
/// The controller storage was initialised by another version of this library, whose layout
/// may differ (a byte copy saved by one version and restored by another): it is not used. Init
/// it again; carry learned state across versions with `save` and `restore`.
pub const ISMC_NN_STATUS_OTHER_VERSION: IsmcNnStatus = 7;
/// `save`'s buffer is smaller than `ISMC_NN3_SAVED_SIZE` / `ISMC_NN5_SAVED_SIZE` bytes: nothing
/// was written.
pub const ISMC_NN_STATUS_BUFFER_TOO_SMALL: IsmcNnStatus = 8;
/// `restore`'s bytes are not learned state that `save` wrote for this node count (wrong size,
/// marker, format version or node count, a failed checksum, or a value that is not finite or
/// a negative `km`): the controller was left as it was.
pub const ISMC_NN_STATUS_BAD_SAVED_STATE: IsmcNnStatus = 9;

/// The version of this library's C ABI: the layout of its structs and storage and the meaning
/// of its functions. A storage initialised by a library of another version (or another layout)
/// is refused with `ISMC_NN_STATUS_OTHER_VERSION`; `ismc_nn_abi_version()` returns it, to compare
/// with the header's at start-up.
pub const ISMC_NN_ABI_VERSION: u32 = 2;

/// The statuses, as the library works with them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Status {
    Ok,
    NullPointer,
    Misaligned,
    NotInitialised,
    BadSettings,
    NonFiniteInput,
    NumericFault,
    OtherVersion,
    BufferTooSmall,
    BadSavedState,
}

impl Status {
    /// Its `ISMC_NN_STATUS_*` value.
    pub(crate) fn code(self) -> IsmcNnStatus {
        match self {
            Status::Ok => ISMC_NN_STATUS_OK,
            Status::NullPointer => ISMC_NN_STATUS_NULL_POINTER,
            Status::Misaligned => ISMC_NN_STATUS_MISALIGNED,
            Status::NotInitialised => ISMC_NN_STATUS_NOT_INITIALISED,
            Status::BadSettings => ISMC_NN_STATUS_BAD_SETTINGS,
            Status::NonFiniteInput => ISMC_NN_STATUS_NON_FINITE_INPUT,
            Status::NumericFault => ISMC_NN_STATUS_NUMERIC_FAULT,
            Status::OtherVersion => ISMC_NN_STATUS_OTHER_VERSION,
            Status::BufferTooSmall => ISMC_NN_STATUS_BUFFER_TOO_SMALL,
            Status::BadSavedState => ISMC_NN_STATUS_BAD_SAVED_STATE,
        }
    }

    /// The status of a value of `ISMC_NN_STATUS_*`, if it is one.
    pub(crate) fn from_code(code: IsmcNnStatus) -> Option<Self> {
        [
            Status::Ok,
            Status::NullPointer,
            Status::Misaligned,
            Status::NotInitialised,
            Status::BadSettings,
            Status::NonFiniteInput,
            Status::NumericFault,
            Status::OtherVersion,
            Status::BufferTooSmall,
            Status::BadSavedState,
        ]
        .into_iter()
        .find(|s| s.code() == code)
    }

    /// What the status means, as a NUL-terminated static string.
    pub(crate) fn text(self) -> &'static str {
        match self {
            Status::Ok => "ok\0",
            Status::NullPointer => "a pointer argument is NULL\0",
            Status::Misaligned => "a pointer argument is not aligned for its type\0",
            Status::NotInitialised => {
                "the controller storage holds no controller: call init first\0"
            }
            Status::BadSettings => "the settings cannot make a working controller\0",
            Status::NonFiniteInput => "an input was NaN or infinite: u is the safe output\0",
            Status::NumericFault => "a computed value was not finite: u is the safe output\0",
            Status::OtherVersion => {
                "the controller storage was initialised by another version of the library: init it again\0"
            }
            Status::BufferTooSmall => {
                "the buffer is too small for the saved state: nothing was written\0"
            }
            Status::BadSavedState => {
                "the bytes are not learned state saved for this node count: nothing was restored\0"
            }
        }
    }
}

/// Flag of the outputs' `flags`: the unlimited `u` was above `u_max` and was lowered to it.
pub const ISMC_NN_FLAG_SATURATED_HIGH: u32 = 1 << 0;
/// Flag: the unlimited `u` was below `u_min` and was raised to it.
pub const ISMC_NN_FLAG_SATURATED_LOW: u32 = 1 << 1;
/// Flag: anti-windup held the error integral (it would have pushed `u` further into the limit).
pub const ISMC_NN_FLAG_INTEGRAL_HELD: u32 = 1 << 2;
/// Flag: anti-windup held `W` and `km` (adapting would have pushed `u` further into the limit).
pub const ISMC_NN_FLAG_ADAPTATION_HELD: u32 = 1 << 3;
/// Flag: `|theta|` was inside the dead zone: `W` and `km` were not adapted.
pub const ISMC_NN_FLAG_DEAD_ZONE: u32 = 1 << 4;
/// Flag: `|x_d'|` was below `rest_velocity`: `W` and `km` were not adapted.
pub const ISMC_NN_FLAG_AT_REST: u32 = 1 << 5;
/// Flag: an input was NaN or infinite: `u` is the safe output.
pub const ISMC_NN_FLAG_FAULT_INPUT: u32 = 1 << 6;
/// Flag: a computed value was not finite: `u` is the safe output.
pub const ISMC_NN_FLAG_FAULT_NUMERIC: u32 = 1 << 7;

/// Value of the settings' `velocity`: the velocity is measured (`step`'s `v`), as in the paper.
pub const ISMC_NN_VELOCITY_MEASURED: u32 = 0;
/// Value of the settings' `velocity`: the velocity is estimated from position by a filtered
/// differentiator of cutoff `cutoff_hz`; `step`'s `v` is ignored.
pub const ISMC_NN_VELOCITY_ESTIMATED: u32 = 1;
/// Value of the settings' `friction_velocity`: the friction compensation and eq. (20) use the
/// feedback velocity, as in the paper.
pub const ISMC_NN_FRICTION_FEEDBACK: u32 = 0;
/// Value of the settings' `friction_velocity`: they use the reference velocity `x_d'`.
pub const ISMC_NN_FRICTION_REFERENCE: u32 = 1;
/// Value of the settings' `fault`: on a fault, output `u = 0` (clamped into the limits).
pub const ISMC_NN_FAULT_ZERO: u32 = 0;
/// Value of the settings' `fault`: on a fault, hold the last good `u`.
pub const ISMC_NN_FAULT_HOLD: u32 = 1;

/// The most bytes of `init`'s `message` the library writes to (however large `message_size`).
pub const ISMC_NN_MAX_MESSAGE_BYTES: usize = 1024;
pub(crate) const MAX_MESSAGE_BYTES: usize = ISMC_NN_MAX_MESSAGE_BYTES;

/// Bytes of the learned state of a 3-node controller as `ismc_nn3_save` writes it.
pub const ISMC_NN3_SAVED_SIZE: usize = 32;
/// Bytes of the learned state of a 5-node controller as `ismc_nn5_save` writes it.
pub const ISMC_NN5_SAVED_SIZE: usize = 40;

/// Bytes of the storage of a 3-node controller, `IsmcNn3`.
pub const ISMC_NN3_SIZE: usize = 328;
/// Alignment (bytes) of the storage of a 3-node controller.
pub const ISMC_NN3_ALIGN: usize = 4;
/// Bytes of the storage of a 5-node controller, `IsmcNn5`.
pub const ISMC_NN5_SIZE: usize = 376;
/// Alignment (bytes) of the storage of a 5-node controller.
pub const ISMC_NN5_ALIGN: usize = 4;
/// `ISMC_NN3_SIZE / 4`: the 32-bit words of `IsmcNn3`.
pub const ISMC_NN3_WORDS: usize = 82;
/// `ISMC_NN5_SIZE / 4`: the 32-bit words of `IsmcNn5`.
pub const ISMC_NN5_WORDS: usize = 94;

/// The storage of a 3-node controller: opaque, `ISMC_NN3_SIZE` bytes aligned to
/// `ISMC_NN3_ALIGN`. Declare one (a `static` is zeroed, which reads as not initialised; an
/// automatic one holds what the stack held, which the library cannot tell from a controller
/// with certainty: init it before any other call) and pass its address to `ismc_nn3_init`;
/// nothing else may write to it. One controller per
/// storage, stepped from one context at a time. A byte copy of an initialised storage
/// (`memcpy`, or `=` between two `IsmcNn3`) is a second controller in the same state,
/// independent of the first, for this same library only: a storage written by another version
/// is refused (`ISMC_NN_STATUS_OTHER_VERSION`); to keep learned state across versions, use
/// `ismc_nn3_save` and `ismc_nn3_restore`. `init` again replaces the controller; `reset`
/// restarts it with the same settings.
#[repr(C)]
pub struct IsmcNn3 {
    /// Opaque: only the library reads or writes it.
    pub opaque: [u32; ISMC_NN3_WORDS],
}

/// The storage of a 5-node controller: opaque, `ISMC_NN5_SIZE` bytes aligned to
/// `ISMC_NN5_ALIGN`, as `IsmcNn3`.
#[repr(C)]
pub struct IsmcNn5 {
    /// Opaque: only the library reads or writes it.
    pub opaque: [u32; ISMC_NN5_WORDS],
}

/// What the storage holds after a successful init: a marker, the layout it was written with,
/// the built controller, its state.
#[repr(C)]
pub(crate) struct Inner<const N: usize> {
    /// `magic` of `N` once init has succeeded.
    pub(crate) magic: u32,
    /// [`layout`] of `N` of the library that wrote it.
    pub(crate) layout: u32,
    pub(crate) controller: IsmcNn<f32, N>,
    pub(crate) state: IsmcNnState<f32, N>,
}

/// The marker of an initialised storage of `N` nodes: "ISM" and the node count.
pub(crate) const fn magic(n: usize) -> u32 {
    0x4953_4d00 | (n as u32 & 0xff)
}

/// FNV-1a's 32-bit offset basis: the hash of no bytes.
pub(crate) const FNV1A32_BASIS: u32 = 0x811c_9dc5;

/// One byte of FNV-1a, 32 bits: `(hash ^ byte) * 16777619`.
pub(crate) const fn fnv1a32_byte(hash: u32, byte: u8) -> u32 {
    (hash ^ byte as u32).wrapping_mul(0x0100_0193)
}

/// FNV-1a over `bytes`, 32 bits, continuing from `hash`.
pub(crate) const fn fnv1a32(mut hash: u32, bytes: &[u8]) -> u32 {
    let mut i = 0;
    while i < bytes.len() {
        hash = fnv1a32_byte(hash, bytes[i]);
        i += 1;
    }
    hash
}

/// The second word of an initialised storage of `N` nodes: a hash of the ABI version, the
/// library's version and the sizes and alignments of what the storage holds, so that a storage
/// written by another version (whose layout may differ) is refused, not used.
pub(crate) const fn layout(n: usize) -> u32 {
    let mut h = fnv1a32(FNV1A32_BASIS, &ISMC_NN_ABI_VERSION.to_le_bytes());
    h = fnv1a32(h, env!("CARGO_PKG_VERSION").as_bytes());
    let sizes = [
        n,
        core::mem::size_of::<IsmcNn<f32, 3>>(),
        core::mem::size_of::<IsmcNnState<f32, 3>>(),
        core::mem::size_of::<IsmcNn<f32, 5>>(),
        core::mem::size_of::<IsmcNnState<f32, 5>>(),
        core::mem::align_of::<IsmcNn<f32, 3>>(),
    ];
    let mut i = 0;
    while i < sizes.len() {
        h = fnv1a32(h, &(sizes[i] as u64).to_le_bytes());
        i += 1;
    }
    h
}

/// Bytes of `IsmcNn3Settings`: 31 four-byte fields and the four one-byte switches, no padding.
/// C checks its compiler agrees: `_Static_assert(sizeof(IsmcNn3Settings) ==
/// ISMC_NN3_SETTINGS_SIZE, "ismc_nn.h")`; likewise for each struct below.
pub const ISMC_NN3_SETTINGS_SIZE: usize = 128;
/// Bytes of `IsmcNn5Settings`: 37 four-byte fields and the four switches.
pub const ISMC_NN5_SETTINGS_SIZE: usize = 152;
/// Bytes of `IsmcNn3Output`.
pub const ISMC_NN3_OUTPUT_SIZE: usize = 72;
/// Bytes of `IsmcNn5Output`.
pub const ISMC_NN5_OUTPUT_SIZE: usize = 80;
/// Bytes of `IsmcNn3State`: 8 four-byte fields, `started` and 3 bytes of padding at the end.
pub const ISMC_NN3_STATE_SIZE: usize = 36;
/// Bytes of `IsmcNn5State`.
pub const ISMC_NN5_STATE_SIZE: usize = 44;

// The storage holds the controller exactly, on every target this is built for: the header's
// constants are checked at compile time.
const _: () = {
    assert!(core::mem::size_of::<IsmcNn3Settings>() == ISMC_NN3_SETTINGS_SIZE);
    assert!(core::mem::size_of::<IsmcNn5Settings>() == ISMC_NN5_SETTINGS_SIZE);
    assert!(core::mem::size_of::<IsmcNn3Output>() == ISMC_NN3_OUTPUT_SIZE);
    assert!(core::mem::size_of::<IsmcNn5Output>() == ISMC_NN5_OUTPUT_SIZE);
    assert!(core::mem::size_of::<IsmcNn3State>() == ISMC_NN3_STATE_SIZE);
    assert!(core::mem::size_of::<IsmcNn5State>() == ISMC_NN5_STATE_SIZE);
    assert!(layout(3) != 0 && layout(5) != 0 && layout(3) != layout(5));
    assert!(crate::saved::saved_size(3) == ISMC_NN3_SAVED_SIZE);
    assert!(crate::saved::saved_size(5) == ISMC_NN5_SAVED_SIZE);
    assert!(core::mem::size_of::<Inner<3>>() == ISMC_NN3_SIZE);
    assert!(core::mem::align_of::<Inner<3>>() == ISMC_NN3_ALIGN);
    assert!(core::mem::size_of::<IsmcNn3>() == ISMC_NN3_SIZE);
    assert!(core::mem::align_of::<IsmcNn3>() >= ISMC_NN3_ALIGN);
    assert!(core::mem::size_of::<Inner<5>>() == ISMC_NN5_SIZE);
    assert!(core::mem::align_of::<Inner<5>>() == ISMC_NN5_ALIGN);
    assert!(core::mem::size_of::<IsmcNn5>() == ISMC_NN5_SIZE);
    assert!(core::mem::align_of::<IsmcNn5>() >= ISMC_NN5_ALIGN);
};

/// Settings of a 3-node controller: the fields of `IsmcNnConfig` in the same units, the
/// options as a `has_*` switch (0 off, 1 on) beside the value, the choices as the
/// `ISMC_NN_VELOCITY_*`, `ISMC_NN_FRICTION_*`, `ISMC_NN_FAULT_*` values.
/// `ismc_nn3_default_settings` fills in the paper's (IV-B); `ismc_nn3_init` validates them.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsmcNn3Settings {
    /// Sample time `Ts` (s), > 0. Default 1e-4.
    pub ts: f32,
    /// `k1` of eq. (8) (dimensionless), > 0. Paper: 10.
    pub k1: f32,
    /// `k2` of eq. (8) (1/s), > 0. Paper: 2000.
    pub k2: f32,
    /// `xi1` of eq. (12) (1/s), > 0. Paper: 800.
    pub xi1: f32,
    /// `xi2` of eq. (22) (1/s), > 0. Paper: 700.
    pub xi2: f32,
    /// The nominal model's velocity coefficient `a1` of eq. (1) (1/s). Eq. (26): 202.
    pub a1: f32,
    /// The nominal model's position coefficient `a0` (1/s^2). Eq. (26): 248.4.
    pub a0: f32,
    /// The nominal model's input gain `b0` (mm/(V s^2)), non-zero. Eq. (26): 4940.
    pub b0: f32,
    /// Velocity scale `v_s` of the jump basis, eq. (3) (mm/s), > 0. Default 1.
    pub v_s: f32,
    /// Adaptation rates `L = diag(l)` of eq. (20) (1/s^2), each >= 0. Paper: 100, 200, 200.
    pub l: [f32; 3],
    /// Leakage `Lambda = diag(lambda)` of eq. (25) (1/s), each >= 0, `ts * lambda <= 1`.
    /// Default 0.
    pub lambda: [f32; 3],
    /// Adaptation rate `gamma` of the robust gain, eq. (21) (1/s^2), > 0. Paper: 0.1.
    pub gamma: f32,
    /// Initial weights `W(0)` (mm/s^2). Default 0.
    pub w0: [f32; 3],
    /// Initial robust gain `km(0)` (mm/s^2), >= 0. Default 0.
    pub km0: f32,
    /// Upper bound of `km` (mm/s^2), > 0, when `has_km_max` is 1.
    pub km_max: f32,
    /// Leakage of `km` (1/s), >= 0, `ts * km_leak <= 1`. Default 0.
    pub km_leak: f32,
    /// Boundary layer width `phi` (mm/s), > 0, when `has_boundary_layer` is 1.
    pub boundary_layer: f32,
    /// Adaptation dead zone on `|theta|` (mm/s), >= 0. Default 0.
    pub dead_zone: f32,
    /// No adaptation while `|x_d'|` is below this (mm/s), >= 0. Default 0.
    pub rest_velocity: f32,
    /// Lower output limit (V), when `has_u_min` is 1.
    pub u_min: f32,
    /// Upper output limit (V), > `u_min`, when `has_u_max` is 1.
    pub u_max: f32,
    /// `ISMC_NN_VELOCITY_MEASURED` (default) or `ISMC_NN_VELOCITY_ESTIMATED`.
    pub velocity: u32,
    /// Cutoff of the velocity estimator's low-pass (Hz), in (0, 1/(2 ts)), when `velocity` is
    /// `ISMC_NN_VELOCITY_ESTIMATED`.
    pub cutoff_hz: f32,
    /// `ISMC_NN_FRICTION_FEEDBACK` (default) or `ISMC_NN_FRICTION_REFERENCE`.
    pub friction_velocity: u32,
    /// `ISMC_NN_FAULT_ZERO` (default) or `ISMC_NN_FAULT_HOLD`.
    pub fault: u32,
    // The four switches together, after the 4-byte fields: no padding anywhere in the struct.
    /// 1: `km` is projected onto `[0, km_max]`; 0: unbounded (eq. (21)). Default 0.
    pub has_km_max: u8,
    /// 1: the robust term uses `sat(theta / boundary_layer)`; 0: `sign(theta)`. Default 0.
    pub has_boundary_layer: u8,
    /// 1: `u` is limited below by `u_min`; 0: no lower limit. Default 0.
    pub has_u_min: u8,
    /// 1: `u` is limited above by `u_max`; 0: no upper limit. Default 0.
    pub has_u_max: u8,
}

/// Settings of a 5-node controller: as `IsmcNn3Settings` with 5 entries in `l`, `lambda`,
/// `w0`. `ismc_nn5_default_settings` fills in the paper's with `L = diag(100, 200, 200, 200,
/// 200)` (the two added nodes at the rate of the other higher ones).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsmcNn5Settings {
    /// Sample time `Ts` (s), > 0. Default 1e-4.
    pub ts: f32,
    /// `k1` of eq. (8) (dimensionless), > 0. Paper: 10.
    pub k1: f32,
    /// `k2` of eq. (8) (1/s), > 0. Paper: 2000.
    pub k2: f32,
    /// `xi1` of eq. (12) (1/s), > 0. Paper: 800.
    pub xi1: f32,
    /// `xi2` of eq. (22) (1/s), > 0. Paper: 700.
    pub xi2: f32,
    /// The nominal model's velocity coefficient `a1` of eq. (1) (1/s). Eq. (26): 202.
    pub a1: f32,
    /// The nominal model's position coefficient `a0` (1/s^2). Eq. (26): 248.4.
    pub a0: f32,
    /// The nominal model's input gain `b0` (mm/(V s^2)), non-zero. Eq. (26): 4940.
    pub b0: f32,
    /// Velocity scale `v_s` of the jump basis, eq. (3) (mm/s), > 0. Default 1.
    pub v_s: f32,
    /// Adaptation rates `L = diag(l)` of eq. (20) (1/s^2), each >= 0. Default 100, 200, 200,
    /// 200, 200.
    pub l: [f32; 5],
    /// Leakage `Lambda = diag(lambda)` of eq. (25) (1/s), each >= 0, `ts * lambda <= 1`.
    /// Default 0.
    pub lambda: [f32; 5],
    /// Adaptation rate `gamma` of the robust gain, eq. (21) (1/s^2), > 0. Paper: 0.1.
    pub gamma: f32,
    /// Initial weights `W(0)` (mm/s^2). Default 0.
    pub w0: [f32; 5],
    /// Initial robust gain `km(0)` (mm/s^2), >= 0. Default 0.
    pub km0: f32,
    /// Upper bound of `km` (mm/s^2), > 0, when `has_km_max` is 1.
    pub km_max: f32,
    /// Leakage of `km` (1/s), >= 0, `ts * km_leak <= 1`. Default 0.
    pub km_leak: f32,
    /// Boundary layer width `phi` (mm/s), > 0, when `has_boundary_layer` is 1.
    pub boundary_layer: f32,
    /// Adaptation dead zone on `|theta|` (mm/s), >= 0. Default 0.
    pub dead_zone: f32,
    /// No adaptation while `|x_d'|` is below this (mm/s), >= 0. Default 0.
    pub rest_velocity: f32,
    /// Lower output limit (V), when `has_u_min` is 1.
    pub u_min: f32,
    /// Upper output limit (V), > `u_min`, when `has_u_max` is 1.
    pub u_max: f32,
    /// `ISMC_NN_VELOCITY_MEASURED` (default) or `ISMC_NN_VELOCITY_ESTIMATED`.
    pub velocity: u32,
    /// Cutoff of the velocity estimator's low-pass (Hz), in (0, 1/(2 ts)), when `velocity` is
    /// `ISMC_NN_VELOCITY_ESTIMATED`.
    pub cutoff_hz: f32,
    /// `ISMC_NN_FRICTION_FEEDBACK` (default) or `ISMC_NN_FRICTION_REFERENCE`.
    pub friction_velocity: u32,
    /// `ISMC_NN_FAULT_ZERO` (default) or `ISMC_NN_FAULT_HOLD`.
    pub fault: u32,
    // The four switches together, after the 4-byte fields: no padding anywhere in the struct.
    /// 1: `km` is projected onto `[0, km_max]`; 0: unbounded (eq. (21)). Default 0.
    pub has_km_max: u8,
    /// 1: the robust term uses `sat(theta / boundary_layer)`; 0: `sign(theta)`. Default 0.
    pub has_boundary_layer: u8,
    /// 1: `u` is limited below by `u_min`; 0: no lower limit. Default 0.
    pub has_u_min: u8,
    /// 1: `u` is limited above by `u_max`; 0: no upper limit. Default 0.
    pub has_u_max: u8,
}

/// One step of a 3-node controller: `u` and what it was made of at this sample (the
/// `IsmcNnOutput` of crate `ismc-nn`). On a fault `u` is the safe output, the terms, `e`,
/// `e_dot`, `v`, the sliding variables and `f_nn` are 0, and `w`, `km` are the unchanged state.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IsmcNn3Output {
    /// The control to apply over `[t_k, t_k + Ts)` (V), inside the limits. Always finite.
    pub u: f32,
    /// The law's `u` before the limits (V), eq. (22).
    pub u_unlimited: f32,
    /// Model term of eq. (22), `(a1 x' + a0 x + x_d'') / b0` (V).
    pub u_model: f32,
    /// Network term, `-W.Phi sign(v) / b0` (V): the friction compensation.
    pub u_nn: f32,
    /// Robust term, `-km sign(theta) / b0` (V).
    pub u_robust: f32,
    /// Surface term, `-(sigma1 + k2 e' - sigma2d' + xi2 theta) / (b0 k1)` (V).
    pub u_surface: f32,
    /// Tracking error `e = x - x_d` of eq. (7) (mm).
    pub e: f32,
    /// Its rate `e' = v - x_d'` (mm/s).
    pub e_dot: f32,
    /// The feedback velocity used, measured or estimated (mm/s).
    pub v: f32,
    /// The integral sliding variable `sigma1` of eq. (8) (mm).
    pub sigma1: f32,
    /// `sigma2 = sigma1'` of eq. (10) (mm/s).
    pub sigma2: f32,
    /// The backstepping error `theta = sigma2 - sigma2d` (mm/s).
    pub theta: f32,
    /// The robust gain `km_k` used (mm/s^2).
    pub km: f32,
    /// The weights `W_k` used (mm/s^2).
    pub w: [f32; 3],
    /// The network output `F_NN = W_k . Phi` of eq. (19) (mm/s^2), without sign.
    pub f_nn: f32,
    /// What happened: `ISMC_NN_FLAG_*` bits.
    pub flags: u32,
}

/// One step of a 5-node controller: as `IsmcNn3Output` with 5 weights.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IsmcNn5Output {
    /// The control to apply over `[t_k, t_k + Ts)` (V), inside the limits. Always finite.
    pub u: f32,
    /// The law's `u` before the limits (V), eq. (22).
    pub u_unlimited: f32,
    /// Model term of eq. (22), `(a1 x' + a0 x + x_d'') / b0` (V).
    pub u_model: f32,
    /// Network term, `-W.Phi sign(v) / b0` (V): the friction compensation.
    pub u_nn: f32,
    /// Robust term, `-km sign(theta) / b0` (V).
    pub u_robust: f32,
    /// Surface term, `-(sigma1 + k2 e' - sigma2d' + xi2 theta) / (b0 k1)` (V).
    pub u_surface: f32,
    /// Tracking error `e = x - x_d` of eq. (7) (mm).
    pub e: f32,
    /// Its rate `e' = v - x_d'` (mm/s).
    pub e_dot: f32,
    /// The feedback velocity used, measured or estimated (mm/s).
    pub v: f32,
    /// The integral sliding variable `sigma1` of eq. (8) (mm).
    pub sigma1: f32,
    /// `sigma2 = sigma1'` of eq. (10) (mm/s).
    pub sigma2: f32,
    /// The backstepping error `theta = sigma2 - sigma2d` (mm/s).
    pub theta: f32,
    /// The robust gain `km_k` used (mm/s^2).
    pub km: f32,
    /// The weights `W_k` used (mm/s^2).
    pub w: [f32; 5],
    /// The network output `F_NN = W_k . Phi` of eq. (19) (mm/s^2), without sign.
    pub f_nn: f32,
    /// What happened: `ISMC_NN_FLAG_*` bits.
    pub flags: u32,
}

/// What a 3-node controller remembers between samples (a copy, for inspection or saving the
/// learned weights).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IsmcNn3State {
    /// The error integral `z` up to the last sample (mm s).
    pub z: f32,
    /// The error at the last sample (mm).
    pub e_prev: f32,
    /// The weights `W` the next step uses (mm/s^2).
    pub w: [f32; 3],
    /// The robust gain `km` the next step uses (mm/s^2).
    pub km: f32,
    /// The last good output (V).
    pub u_prev: f32,
    /// Faulted samples since the last good one.
    pub missed: u32,
    /// 1 once a sample has been taken, else 0.
    pub started: u8,
}

/// What a 5-node controller remembers between samples: as `IsmcNn3State` with 5 weights.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IsmcNn5State {
    /// The error integral `z` up to the last sample (mm s).
    pub z: f32,
    /// The error at the last sample (mm).
    pub e_prev: f32,
    /// The weights `W` the next step uses (mm/s^2).
    pub w: [f32; 5],
    /// The robust gain `km` the next step uses (mm/s^2).
    pub km: f32,
    /// The last good output (V).
    pub u_prev: f32,
    /// Faulted samples since the last good one.
    pub missed: u32,
    /// 1 once a sample has been taken, else 0.
    pub started: u8,
}

/// The settings types of both node counts, converted to and from `IsmcNnConfig`.
pub(crate) trait Settings<const N: usize>: Sized {
    /// The settings of `config` (whose model must be set).
    fn from_config(config: &IsmcNnConfig<f32, N>) -> Self;
    /// The `IsmcNnConfig` these settings say, or a message (into `message`) on a switch or
    /// choice that is neither of its values. The numbers are validated by `build()`.
    fn to_config(&self, message: &mut MessageBuf<'_>) -> Option<IsmcNnConfig<f32, N>>;
}

/// The output and state types of both node counts.
pub(crate) trait Output<const N: usize> {
    fn from_output(out: &IsmcNnOutput<f32, N>) -> Self;
}

pub(crate) trait StateView<const N: usize> {
    fn from_state(state: &IsmcNnState<f32, N>) -> Self;
}

/// `Some(value)` when the switch is 1, `None` when it is 0, else a message naming the switch.
#[inline(never)]
fn switch(name: &str, on: u8, value: f32, message: &mut MessageBuf<'_>) -> Result<Option<f32>, ()> {
    match on {
        0 => Ok(None),
        1 => Ok(Some(value)),
        _ => {
            message.text("`");
            message.text(name);
            message.text("` = ");
            message.unsigned(u32::from(on));
            message.text(": must be 0 (off) or 1 (on)");
            Err(())
        }
    }
}

/// A choice among the named constants, or a message naming the field and its values.
#[inline(never)]
fn choice(
    name: &str,
    value: u32,
    names: [&str; 2],
    message: &mut MessageBuf<'_>,
) -> Result<u32, ()> {
    if value <= 1 {
        Ok(value)
    } else {
        message.text("`");
        message.text(name);
        message.text("` = ");
        message.unsigned(value);
        message.text(": must be 0 (");
        message.text(names[0]);
        message.text(") or 1 (");
        message.text(names[1]);
        message.text(")");
        Err(())
    }
}

macro_rules! impl_node_count {
    ($n:literal, $settings:ident, $output:ident, $state:ident) => {
        impl Settings<$n> for $settings {
            fn from_config(c: &IsmcNnConfig<f32, $n>) -> Self {
                let model = c.model.unwrap_or(NominalModel::paper());
                Self {
                    ts: c.ts,
                    k1: c.k1,
                    k2: c.k2,
                    xi1: c.xi1,
                    xi2: c.xi2,
                    a1: model.a1,
                    a0: model.a0,
                    b0: model.b0,
                    v_s: c.v_s,
                    l: c.l.into(),
                    lambda: c.lambda.into(),
                    gamma: c.gamma,
                    w0: c.w0.into(),
                    km0: c.km0,
                    has_km_max: u8::from(c.km_max.is_some()),
                    km_max: c.km_max.unwrap_or(0.0),
                    km_leak: c.km_leak,
                    has_boundary_layer: u8::from(c.boundary_layer.is_some()),
                    boundary_layer: c.boundary_layer.unwrap_or(0.0),
                    dead_zone: c.dead_zone,
                    rest_velocity: c.rest_velocity,
                    has_u_min: u8::from(c.u_min.is_some()),
                    u_min: c.u_min.unwrap_or(0.0),
                    has_u_max: u8::from(c.u_max.is_some()),
                    u_max: c.u_max.unwrap_or(0.0),
                    velocity: match c.velocity {
                        VelocitySource::Measured => ISMC_NN_VELOCITY_MEASURED,
                        VelocitySource::Estimated { .. } => ISMC_NN_VELOCITY_ESTIMATED,
                    },
                    cutoff_hz: match c.velocity {
                        VelocitySource::Measured => 0.0,
                        VelocitySource::Estimated { cutoff_hz } => cutoff_hz,
                    },
                    friction_velocity: match c.friction_velocity {
                        FrictionVelocity::Feedback => ISMC_NN_FRICTION_FEEDBACK,
                        FrictionVelocity::Reference => ISMC_NN_FRICTION_REFERENCE,
                    },
                    fault: match c.fault {
                        FaultAction::Zero => ISMC_NN_FAULT_ZERO,
                        FaultAction::Hold => ISMC_NN_FAULT_HOLD,
                    },
                }
            }

            fn to_config(&self, m: &mut MessageBuf<'_>) -> Option<IsmcNnConfig<f32, $n>> {
                let gains = SurfaceGains {
                    k1: self.k1,
                    k2: self.k2,
                    xi1: self.xi1,
                    xi2: self.xi2,
                };
                let model = NominalModel {
                    a1: self.a1,
                    a0: self.a0,
                    b0: self.b0,
                };
                let mut c = IsmcNnConfig::new(gains, model, SVector::from(self.l), self.gamma);
                c.ts = self.ts;
                c.v_s = self.v_s;
                c.lambda = SVector::from(self.lambda);
                c.w0 = SVector::from(self.w0);
                c.km0 = self.km0;
                c.km_max = switch("has_km_max", self.has_km_max, self.km_max, m).ok()?;
                c.km_leak = self.km_leak;
                c.boundary_layer = switch(
                    "has_boundary_layer",
                    self.has_boundary_layer,
                    self.boundary_layer,
                    m,
                )
                .ok()?;
                c.dead_zone = self.dead_zone;
                c.rest_velocity = self.rest_velocity;
                c.u_min = switch("has_u_min", self.has_u_min, self.u_min, m).ok()?;
                c.u_max = switch("has_u_max", self.has_u_max, self.u_max, m).ok()?;
                let velocity = choice(
                    "velocity",
                    self.velocity,
                    ["ISMC_NN_VELOCITY_MEASURED", "ISMC_NN_VELOCITY_ESTIMATED"],
                    m,
                )
                .ok()?;
                c.velocity = if velocity == ISMC_NN_VELOCITY_MEASURED {
                    VelocitySource::Measured
                } else {
                    VelocitySource::Estimated {
                        cutoff_hz: self.cutoff_hz,
                    }
                };
                let friction = choice(
                    "friction_velocity",
                    self.friction_velocity,
                    ["ISMC_NN_FRICTION_FEEDBACK", "ISMC_NN_FRICTION_REFERENCE"],
                    m,
                )
                .ok()?;
                c.friction_velocity = if friction == ISMC_NN_FRICTION_FEEDBACK {
                    FrictionVelocity::Feedback
                } else {
                    FrictionVelocity::Reference
                };
                let fault = choice(
                    "fault",
                    self.fault,
                    ["ISMC_NN_FAULT_ZERO", "ISMC_NN_FAULT_HOLD"],
                    m,
                )
                .ok()?;
                c.fault = if fault == ISMC_NN_FAULT_ZERO {
                    FaultAction::Zero
                } else {
                    FaultAction::Hold
                };
                Some(c)
            }
        }

        impl Output<$n> for $output {
            fn from_output(o: &IsmcNnOutput<f32, $n>) -> Self {
                Self {
                    u: o.u,
                    u_unlimited: o.u_unlimited,
                    u_model: o.terms.model,
                    u_nn: o.terms.nn,
                    u_robust: o.terms.robust,
                    u_surface: o.terms.surface,
                    e: o.e,
                    e_dot: o.e_dot,
                    v: o.v,
                    sigma1: o.sliding.sigma1,
                    sigma2: o.sliding.sigma2,
                    theta: o.sliding.theta,
                    km: o.km,
                    w: o.w.into(),
                    f_nn: o.f_nn,
                    flags: u32::from(o.flags.bits()),
                }
            }
        }

        impl StateView<$n> for $state {
            fn from_state(s: &IsmcNnState<f32, $n>) -> Self {
                Self {
                    z: s.z,
                    e_prev: s.e_prev,
                    w: s.w.into(),
                    km: s.km,
                    u_prev: s.u_prev,
                    missed: s.missed,
                    started: u8::from(s.started),
                }
            }
        }
    };
}

impl_node_count!(3, IsmcNn3Settings, IsmcNn3Output, IsmcNn3State);
impl_node_count!(5, IsmcNn5Settings, IsmcNn5Output, IsmcNn5State);

/// The 5-node settings of `ismc_nn5_default_settings`: the paper's, `L = diag(100, 200, 200,
/// 200, 200)`.
pub(crate) fn five_node_defaults() -> IsmcNnConfig<f32, 5> {
    IsmcNnConfig::new(
        SurfaceGains::paper(),
        NominalModel::paper(),
        SVector::from([100.0, 200.0, 200.0, 200.0, 200.0]),
        0.1,
    )
}
