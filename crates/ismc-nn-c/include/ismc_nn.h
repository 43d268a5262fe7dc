/*
 * The ISMC-NN controller for C firmware: integral sliding mode control with jump-basis
 * neural-network friction compensation, in float, with 3 nodes (ismc_nn3_*) or 5 nodes
 * (ismc_nn5_*). Link the static library libismc_nn_c.a (cargo build -p ismc-nn-c --release
 * [--target thumbv7em-none-eabihf]). No allocation: the controller lives in caller storage.
 * Units: mm, s, V. Equation numbers are the paper's; see docs/design.md.
 *
 * Check at compile time that your compiler lays the structs out as the library does (C11;
 * static_assert in C++), and at start-up that the library linked is this header's:
 *   _Static_assert(sizeof(IsmcNn3Settings) == ISMC_NN3_SETTINGS_SIZE, "ismc_nn.h");
 *   _Static_assert(sizeof(IsmcNn3Output) == ISMC_NN3_OUTPUT_SIZE, "ismc_nn.h");
 *   _Static_assert(sizeof(IsmcNn3State) == ISMC_NN3_STATE_SIZE, "ismc_nn.h");
 *   _Static_assert(sizeof(IsmcNnStatus) == 4, "ismc_nn.h");
 *   if (ismc_nn_abi_version() != ISMC_NN_ABI_VERSION) { ... }
 */

#ifndef ISMC_NN_H
#define ISMC_NN_H

/* Generated from crates/ismc-nn-c by cbindgen (cbindgen.toml): do not edit. */

#include <stdint.h>
#include <stddef.h>

/**
 * The version of this library's C ABI: the layout of its structs and storage and the meaning
 * of its functions. A storage initialised by a library of another version (or another layout)
 * is refused with `ISMC_NN_STATUS_OTHER_VERSION`; `ismc_nn_abi_version()` returns it, to compare
 * with the header's at start-up.
 */
#define ISMC_NN_ABI_VERSION 2

/**
 * Flag of the outputs' `flags`: the unlimited `u` was above `u_max` and was lowered to it.
 */
#define ISMC_NN_FLAG_SATURATED_HIGH (1 << 0)

/**
 * Flag: the unlimited `u` was below `u_min` and was raised to it.
 */
#define ISMC_NN_FLAG_SATURATED_LOW (1 << 1)

/**
 * Flag: anti-windup held the error integral (it would have pushed `u` further into the limit).
 */
#define ISMC_NN_FLAG_INTEGRAL_HELD (1 << 2)

/**
 * Flag: anti-windup held `W` and `km` (adapting would have pushed `u` further into the limit).
 */
#define ISMC_NN_FLAG_ADAPTATION_HELD (1 << 3)

/**
 * Flag: `|theta|` was inside the dead zone: `W` and `km` were not adapted.
 */
#define ISMC_NN_FLAG_DEAD_ZONE (1 << 4)

/**
 * Flag: `|x_d'|` was below `rest_velocity`: `W` and `km` were not adapted.
 */
#define ISMC_NN_FLAG_AT_REST (1 << 5)

/**
 * Flag: an input was NaN or infinite: `u` is the safe output.
 */
#define ISMC_NN_FLAG_FAULT_INPUT (1 << 6)

/**
 * Flag: a computed value was not finite: `u` is the safe output.
 */
#define ISMC_NN_FLAG_FAULT_NUMERIC (1 << 7)

/**
 * Value of the settings' `velocity`: the velocity is measured (`step`'s `v`), as in the paper.
 */
#define ISMC_NN_VELOCITY_MEASURED 0

/**
 * Value of the settings' `velocity`: the velocity is estimated from position by a filtered
 * differentiator of cutoff `cutoff_hz`; `step`'s `v` is ignored.
 */
#define ISMC_NN_VELOCITY_ESTIMATED 1

/**
 * Value of the settings' `friction_velocity`: the friction compensation and eq. (20) use the
 * feedback velocity, as in the paper.
 */
#define ISMC_NN_FRICTION_FEEDBACK 0

/**
 * Value of the settings' `friction_velocity`: they use the reference velocity `x_d'`.
 */
#define ISMC_NN_FRICTION_REFERENCE 1

/**
 * Value of the settings' `fault`: on a fault, output `u = 0` (clamped into the limits).
 */
#define ISMC_NN_FAULT_ZERO 0

/**
 * Value of the settings' `fault`: on a fault, hold the last good `u`.
 */
#define ISMC_NN_FAULT_HOLD 1

/**
 * The most bytes of `init`'s `message` the library writes to (however large `message_size`).
 */
#define ISMC_NN_MAX_MESSAGE_BYTES 1024

/**
 * Bytes of the learned state of a 3-node controller as `ismc_nn3_save` writes it.
 */
#define ISMC_NN3_SAVED_SIZE 32

/**
 * Bytes of the learned state of a 5-node controller as `ismc_nn5_save` writes it.
 */
#define ISMC_NN5_SAVED_SIZE 40

/**
 * Bytes of the storage of a 3-node controller, `IsmcNn3`.
 */
#define ISMC_NN3_SIZE 328

/**
 * Alignment (bytes) of the storage of a 3-node controller.
 */
#define ISMC_NN3_ALIGN 4

/**
 * Bytes of the storage of a 5-node controller, `IsmcNn5`.
 */
#define ISMC_NN5_SIZE 376

/**
 * Alignment (bytes) of the storage of a 5-node controller.
 */
#define ISMC_NN5_ALIGN 4

/**
 * `ISMC_NN3_SIZE / 4`: the 32-bit words of `IsmcNn3`.
 */
#define ISMC_NN3_WORDS 82

/**
 * `ISMC_NN5_SIZE / 4`: the 32-bit words of `IsmcNn5`.
 */
#define ISMC_NN5_WORDS 94

/**
 * Bytes of `IsmcNn3Settings`: 31 four-byte fields and the four one-byte switches, no padding.
 * C checks its compiler agrees: `_Static_assert(sizeof(IsmcNn3Settings) ==
 * ISMC_NN3_SETTINGS_SIZE, "ismc_nn.h")`; likewise for each struct below.
 */
#define ISMC_NN3_SETTINGS_SIZE 128

/**
 * Bytes of `IsmcNn5Settings`: 37 four-byte fields and the four switches.
 */
#define ISMC_NN5_SETTINGS_SIZE 152

/**
 * Bytes of `IsmcNn3Output`.
 */
#define ISMC_NN3_OUTPUT_SIZE 72

/**
 * Bytes of `IsmcNn5Output`.
 */
#define ISMC_NN5_OUTPUT_SIZE 80

/**
 * Bytes of `IsmcNn3State`: 8 four-byte fields, `started` and 3 bytes of padding at the end.
 */
#define ISMC_NN3_STATE_SIZE 36

/**
 * Bytes of `IsmcNn5State`.
 */
#define ISMC_NN5_STATE_SIZE 44

/**
 * What an entry point returns: every function of this library but `ismc_nn_status_text` (a
 * string) and `ismc_nn_abi_version` returns one of the `ISMC_NN_STATUS_*` values; none panics.
 * A 32-bit integer, not a C enum, whose size would be the compiler's choice.
 */
typedef int32_t IsmcNnStatus;

/**
 * Settings of a 3-node controller: the fields of `IsmcNnConfig` in the same units, the
 * options as a `has_*` switch (0 off, 1 on) beside the value, the choices as the
 * `ISMC_NN_VELOCITY_*`, `ISMC_NN_FRICTION_*`, `ISMC_NN_FAULT_*` values.
 * `ismc_nn3_default_settings` fills in the paper's (IV-B); `ismc_nn3_init` validates them.
 */
typedef struct IsmcNn3Settings {
  /**
   * Sample time `Ts` (s), > 0. Default 1e-4.
   */
  float ts;
  /**
   * `k1` of eq. (8) (dimensionless), > 0. Paper: 10.
   */
  float k1;
  /**
   * `k2` of eq. (8) (1/s), > 0. Paper: 2000.
   */
  float k2;
  /**
   * `xi1` of eq. (12) (1/s), > 0. Paper: 800.
   */
  float xi1;
  /**
   * `xi2` of eq. (22) (1/s), > 0. Paper: 700.
   */
  float xi2;
  /**
   * The nominal model's velocity coefficient `a1` of eq. (1) (1/s). Eq. (26): 202.
   */
  float a1;
  /**
   * The nominal model's position coefficient `a0` (1/s^2). Eq. (26): 248.4.
   */
  float a0;
  /**
   * The nominal model's input gain `b0` (mm/(V s^2)), non-zero. Eq. (26): 4940.
   */
  float b0;
  /**
   * Velocity scale `v_s` of the jump basis, eq. (3) (mm/s), > 0. Default 1.
   */
  float v_s;
  /**
   * Adaptation rates `L = diag(l)` of eq. (20) (1/s^2), each >= 0. Paper: 100, 200, 200.
   */
  float l[3];
  /**
   * Leakage `Lambda = diag(lambda)` of eq. (25) (1/s), each >= 0, `ts * lambda <= 1`.
   * Default 0.
   */
  float lambda[3];
  /**
   * Adaptation rate `gamma` of the robust gain, eq. (21) (1/s^2), > 0. Paper: 0.1.
   */
  float gamma;
  /**
   * Initial weights `W(0)` (mm/s^2). Default 0.
   */
  float w0[3];
  /**
   * Initial robust gain `km(0)` (mm/s^2), >= 0. Default 0.
   */
  float km0;
  /**
   * Upper bound of `km` (mm/s^2), > 0, when `has_km_max` is 1.
   */
  float km_max;
  /**
   * Leakage of `km` (1/s), >= 0, `ts * km_leak <= 1`. Default 0.
   */
  float km_leak;
  /**
   * Boundary layer width `phi` (mm/s), > 0, when `has_boundary_layer` is 1.
   */
  float boundary_layer;
  /**
   * Adaptation dead zone on `|theta|` (mm/s), >= 0. Default 0.
   */
  float dead_zone;
  /**
   * No adaptation while `|x_d'|` is below this (mm/s), >= 0. Default 0.
   */
  float rest_velocity;
  /**
   * Lower output limit (V), when `has_u_min` is 1.
   */
  float u_min;
  /**
   * Upper output limit (V), > `u_min`, when `has_u_max` is 1.
   */
  float u_max;
  /**
   * `ISMC_NN_VELOCITY_MEASURED` (default) or `ISMC_NN_VELOCITY_ESTIMATED`.
   */
  uint32_t velocity;
  /**
   * Cutoff of the velocity estimator's low-pass (Hz), in (0, 1/(2 ts)), when `velocity` is
   * `ISMC_NN_VELOCITY_ESTIMATED`.
   */
  float cutoff_hz;
  /**
   * `ISMC_NN_FRICTION_FEEDBACK` (default) or `ISMC_NN_FRICTION_REFERENCE`.
   */
  uint32_t friction_velocity;
  /**
   * `ISMC_NN_FAULT_ZERO` (default) or `ISMC_NN_FAULT_HOLD`.
   */
  uint32_t fault;
  /**
   * 1: `km` is projected onto `[0, km_max]`; 0: unbounded (eq. (21)). Default 0.
   */
  uint8_t has_km_max;
  /**
   * 1: the robust term uses `sat(theta / boundary_layer)`; 0: `sign(theta)`. Default 0.
   */
  uint8_t has_boundary_layer;
  /**
   * 1: `u` is limited below by `u_min`; 0: no lower limit. Default 0.
   */
  uint8_t has_u_min;
  /**
   * 1: `u` is limited above by `u_max`; 0: no upper limit. Default 0.
   */
  uint8_t has_u_max;
} IsmcNn3Settings;

/**
 * The storage of a 3-node controller: opaque, `ISMC_NN3_SIZE` bytes aligned to
 * `ISMC_NN3_ALIGN`. Declare one (a `static` is zeroed, which reads as not initialised; an
 * automatic one holds what the stack held, which the library cannot tell from a controller
 * with certainty: init it before any other call) and pass its address to `ismc_nn3_init`;
 * nothing else may write to it. One controller per
 * storage, stepped from one context at a time. A byte copy of an initialised storage
 * (`memcpy`, or `=` between two `IsmcNn3`) is a second controller in the same state,
 * independent of the first, for this same library only: a storage written by another version
 * is refused (`ISMC_NN_STATUS_OTHER_VERSION`); to keep learned state across versions, use
 * `ismc_nn3_save` and `ismc_nn3_restore`. `init` again replaces the controller; `reset`
 * restarts it with the same settings.
 */
typedef struct IsmcNn3 {
  /**
   * Opaque: only the library reads or writes it.
   */
  uint32_t opaque[ISMC_NN3_WORDS];
} IsmcNn3;

/**
 * One step of a 3-node controller: `u` and what it was made of at this sample (the
 * `IsmcNnOutput` of crate `ismc-nn`). On a fault `u` is the safe output, the terms, `e`,
 * `e_dot`, `v`, the sliding variables and `f_nn` are 0, and `w`, `km` are the unchanged state.
 */
typedef struct IsmcNn3Output {
  /**
   * The control to apply over `[t_k, t_k + Ts)` (V), inside the limits. Always finite.
   */
  float u;
  /**
   * The law's `u` before the limits (V), eq. (22).
   */
  float u_unlimited;
  /**
   * Model term of eq. (22), `(a1 x' + a0 x + x_d'') / b0` (V).
   */
  float u_model;
  /**
   * Network term, `-W.Phi sign(v) / b0` (V): the friction compensation.
   */
  float u_nn;
  /**
   * Robust term, `-km sign(theta) / b0` (V).
   */
  float u_robust;
  /**
   * Surface term, `-(sigma1 + k2 e' - sigma2d' + xi2 theta) / (b0 k1)` (V).
   */
  float u_surface;
  /**
   * Tracking error `e = x - x_d` of eq. (7) (mm).
   */
  float e;
  /**
   * Its rate `e' = v - x_d'` (mm/s).
   */
  float e_dot;
  /**
   * The feedback velocity used, measured or estimated (mm/s).
   */
  float v;
  /**
   * The integral sliding variable `sigma1` of eq. (8) (mm).
   */
  float sigma1;
  /**
   * `sigma2 = sigma1'` of eq. (10) (mm/s).
   */
  float sigma2;
  /**
   * The backstepping error `theta = sigma2 - sigma2d` (mm/s).
   */
  float theta;
  /**
   * The robust gain `km_k` used (mm/s^2).
   */
  float km;
  /**
   * The weights `W_k` used (mm/s^2).
   */
  float w[3];
  /**
   * The network output `F_NN = W_k . Phi` of eq. (19) (mm/s^2), without sign.
   */
  float f_nn;
  /**
   * What happened: `ISMC_NN_FLAG_*` bits.
   */
  uint32_t flags;
} IsmcNn3Output;

/**
 * What a 3-node controller remembers between samples (a copy, for inspection or saving the
 * learned weights).
 */
typedef struct IsmcNn3State {
  /**
   * The error integral `z` up to the last sample (mm s).
   */
  float z;
  /**
   * The error at the last sample (mm).
   */
  float e_prev;
  /**
   * The weights `W` the next step uses (mm/s^2).
   */
  float w[3];
  /**
   * The robust gain `km` the next step uses (mm/s^2).
   */
  float km;
  /**
   * The last good output (V).
   */
  float u_prev;
  /**
   * Faulted samples since the last good one.
   */
  uint32_t missed;
  /**
   * 1 once a sample has been taken, else 0.
   */
  uint8_t started;
} IsmcNn3State;

/**
 * Settings of a 5-node controller: as `IsmcNn3Settings` with 5 entries in `l`, `lambda`,
 * `w0`. `ismc_nn5_default_settings` fills in the paper's with `L = diag(100, 200, 200, 200,
 * 200)` (the two added nodes at the rate of the other higher ones).
 */
typedef struct IsmcNn5Settings {
  /**
   * Sample time `Ts` (s), > 0. Default 1e-4.
   */
  float ts;
  /**
   * `k1` of eq. (8) (dimensionless), > 0. Paper: 10.
   */
  float k1;
  /**
   * `k2` of eq. (8) (1/s), > 0. Paper: 2000.
   */
  float k2;
  /**
   * `xi1` of eq. (12) (1/s), > 0. Paper: 800.
   */
  float xi1;
  /**
   * `xi2` of eq. (22) (1/s), > 0. Paper: 700.
   */
  float xi2;
  /**
   * The nominal model's velocity coefficient `a1` of eq. (1) (1/s). Eq. (26): 202.
   */
  float a1;
  /**
   * The nominal model's position coefficient `a0` (1/s^2). Eq. (26): 248.4.
   */
  float a0;
  /**
   * The nominal model's input gain `b0` (mm/(V s^2)), non-zero. Eq. (26): 4940.
   */
  float b0;
  /**
   * Velocity scale `v_s` of the jump basis, eq. (3) (mm/s), > 0. Default 1.
   */
  float v_s;
  /**
   * Adaptation rates `L = diag(l)` of eq. (20) (1/s^2), each >= 0. Default 100, 200, 200,
   * 200, 200.
   */
  float l[5];
  /**
   * Leakage `Lambda = diag(lambda)` of eq. (25) (1/s), each >= 0, `ts * lambda <= 1`.
   * Default 0.
   */
  float lambda[5];
  /**
   * Adaptation rate `gamma` of the robust gain, eq. (21) (1/s^2), > 0. Paper: 0.1.
   */
  float gamma;
  /**
   * Initial weights `W(0)` (mm/s^2). Default 0.
   */
  float w0[5];
  /**
   * Initial robust gain `km(0)` (mm/s^2), >= 0. Default 0.
   */
  float km0;
  /**
   * Upper bound of `km` (mm/s^2), > 0, when `has_km_max` is 1.
   */
  float km_max;
  /**
   * Leakage of `km` (1/s), >= 0, `ts * km_leak <= 1`. Default 0.
   */
  float km_leak;
  /**
   * Boundary layer width `phi` (mm/s), > 0, when `has_boundary_layer` is 1.
   */
  float boundary_layer;
  /**
   * Adaptation dead zone on `|theta|` (mm/s), >= 0. Default 0.
   */
  float dead_zone;
  /**
   * No adaptation while `|x_d'|` is below this (mm/s), >= 0. Default 0.
   */
  float rest_velocity;
  /**
   * Lower output limit (V), when `has_u_min` is 1.
   */
  float u_min;
  /**
   * Upper output limit (V), > `u_min`, when `has_u_max` is 1.
   */
  float u_max;
  /**
   * `ISMC_NN_VELOCITY_MEASURED` (default) or `ISMC_NN_VELOCITY_ESTIMATED`.
   */
  uint32_t velocity;
  /**
   * Cutoff of the velocity estimator's low-pass (Hz), in (0, 1/(2 ts)), when `velocity` is
   * `ISMC_NN_VELOCITY_ESTIMATED`.
   */
  float cutoff_hz;
  /**
   * `ISMC_NN_FRICTION_FEEDBACK` (default) or `ISMC_NN_FRICTION_REFERENCE`.
   */
  uint32_t friction_velocity;
  /**
   * `ISMC_NN_FAULT_ZERO` (default) or `ISMC_NN_FAULT_HOLD`.
   */
  uint32_t fault;
  /**
   * 1: `km` is projected onto `[0, km_max]`; 0: unbounded (eq. (21)). Default 0.
   */
  uint8_t has_km_max;
  /**
   * 1: the robust term uses `sat(theta / boundary_layer)`; 0: `sign(theta)`. Default 0.
   */
  uint8_t has_boundary_layer;
  /**
   * 1: `u` is limited below by `u_min`; 0: no lower limit. Default 0.
   */
  uint8_t has_u_min;
  /**
   * 1: `u` is limited above by `u_max`; 0: no upper limit. Default 0.
   */
  uint8_t has_u_max;
} IsmcNn5Settings;

/**
 * The storage of a 5-node controller: opaque, `ISMC_NN5_SIZE` bytes aligned to
 * `ISMC_NN5_ALIGN`, as `IsmcNn3`.
 */
typedef struct IsmcNn5 {
  /**
   * Opaque: only the library reads or writes it.
   */
  uint32_t opaque[ISMC_NN5_WORDS];
} IsmcNn5;

/**
 * One step of a 5-node controller: as `IsmcNn3Output` with 5 weights.
 */
typedef struct IsmcNn5Output {
  /**
   * The control to apply over `[t_k, t_k + Ts)` (V), inside the limits. Always finite.
   */
  float u;
  /**
   * The law's `u` before the limits (V), eq. (22).
   */
  float u_unlimited;
  /**
   * Model term of eq. (22), `(a1 x' + a0 x + x_d'') / b0` (V).
   */
  float u_model;
  /**
   * Network term, `-W.Phi sign(v) / b0` (V): the friction compensation.
   */
  float u_nn;
  /**
   * Robust term, `-km sign(theta) / b0` (V).
   */
  float u_robust;
  /**
   * Surface term, `-(sigma1 + k2 e' - sigma2d' + xi2 theta) / (b0 k1)` (V).
   */
  float u_surface;
  /**
   * Tracking error `e = x - x_d` of eq. (7) (mm).
   */
  float e;
  /**
   * Its rate `e' = v - x_d'` (mm/s).
   */
  float e_dot;
  /**
   * The feedback velocity used, measured or estimated (mm/s).
   */
  float v;
  /**
   * The integral sliding variable `sigma1` of eq. (8) (mm).
   */
  float sigma1;
  /**
   * `sigma2 = sigma1'` of eq. (10) (mm/s).
   */
  float sigma2;
  /**
   * The backstepping error `theta = sigma2 - sigma2d` (mm/s).
   */
  float theta;
  /**
   * The robust gain `km_k` used (mm/s^2).
   */
  float km;
  /**
   * The weights `W_k` used (mm/s^2).
   */
  float w[5];
  /**
   * The network output `F_NN = W_k . Phi` of eq. (19) (mm/s^2), without sign.
   */
  float f_nn;
  /**
   * What happened: `ISMC_NN_FLAG_*` bits.
   */
  uint32_t flags;
} IsmcNn5Output;

/**
 * What a 5-node controller remembers between samples: as `IsmcNn3State` with 5 weights.
 */
typedef struct IsmcNn5State {
  /**
   * The error integral `z` up to the last sample (mm s).
   */
  float z;
  /**
   * The error at the last sample (mm).
   */
  float e_prev;
  /**
   * The weights `W` the next step uses (mm/s^2).
   */
  float w[5];
  /**
   * The robust gain `km` the next step uses (mm/s^2).
   */
  float km;
  /**
   * The last good output (V).
   */
  float u_prev;
  /**
   * Faulted samples since the last good one.
   */
  uint32_t missed;
  /**
   * 1 once a sample has been taken, else 0.
   */
  uint8_t started;
} IsmcNn5State;

/**
 * Done.
 */
#define ISMC_NN_STATUS_OK 0

/**
 * A pointer argument is NULL (the only one that may be NULL is `init`'s `message`).
 */
#define ISMC_NN_STATUS_NULL_POINTER 1

/**
 * A pointer argument is not aligned for its type (the controller storage: to
 * `ISMC_NN3_ALIGN` / `ISMC_NN5_ALIGN` bytes; the structs: to 4 bytes).
 */
#define ISMC_NN_STATUS_MISALIGNED 2

/**
 * The controller storage does not hold a controller: `init` has not succeeded on it (a
 * zeroed `static` gives this), or it holds one of the other node count.
 */
#define ISMC_NN_STATUS_NOT_INITIALISED 3

/**
 * The settings cannot make a working controller; `init`'s message names the parameter, its
 * value and what would be right. The storage is left as it was.
 */
#define ISMC_NN_STATUS_BAD_SETTINGS 4

/**
 * An input of `step` was NaN or infinite: the output holds the safe `u` of the fault action
 * (apply it), the flag `ISMC_NN_FLAG_FAULT_INPUT` is set, and the controller's state did not
 * move but for its count of missed samples.
 */
#define ISMC_NN_STATUS_NON_FINITE_INPUT 5

/**
 * A value computed in `step` was not finite (e.g. with absurd gains): as
 * `ISMC_NN_STATUS_NON_FINITE_INPUT`, with the flag `ISMC_NN_FLAG_FAULT_NUMERIC`.
 */
#define ISMC_NN_STATUS_NUMERIC_FAULT 6

/**
 * The controller storage was initialised by another version of this library, whose layout
 * may differ (a byte copy saved by one version and restored by another): it is not used. Init
 * it again; carry learned state across versions with `save` and `restore`.
 */
#define ISMC_NN_STATUS_OTHER_VERSION 7

/**
 * `save`'s buffer is smaller than `ISMC_NN3_SAVED_SIZE` / `ISMC_NN5_SAVED_SIZE` bytes: nothing
 * was written.
 */
#define ISMC_NN_STATUS_BUFFER_TOO_SMALL 8

/**
 * `restore`'s bytes are not learned state that `save` wrote for this node count (wrong size,
 * marker, format version or node count, a failed checksum, or a value that is not finite or
 * a negative `km`): the controller was left as it was.
 */
#define ISMC_NN_STATUS_BAD_SAVED_STATE 9

#ifdef __cplusplus
extern "C" {
#endif /* __cplusplus */

/**
 * Fills `settings` with the paper's controller (IV-B): `k1 = 10, k2 = 2000, xi1 = 800,
 * xi2 = 700`, the nominal model of eq. (26) (`a1 = 202, a0 = 248.4, b0 = 4940`),
 * `L = diag(100, 200, 200)`, `gamma = 0.1`, `W(0) = 0`, `km(0) = 0`, `ts = 1e-4` s, and every
 * practical extension off (no output limits, no `km` bound, `sign(theta)`, measured velocity).
 *
 * Returns `ISMC_NN_STATUS_NULL_POINTER` or `ISMC_NN_STATUS_MISALIGNED` for a bad pointer.
 *
 * # Safety
 * `settings` is NULL or points to an `IsmcNn3Settings` the caller may write.
 */
IsmcNnStatus ismc_nn3_default_settings(struct IsmcNn3Settings *settings);

/**
 * Builds a 3-node controller from `settings` in `controller`, ready for its first step.
 *
 * The settings are validated as `IsmcNnConfig::build` of crate `ismc-nn` does; on the first
 * bad one this returns `ISMC_NN_STATUS_BAD_SETTINGS`, leaves `controller` as it was, and
 * writes into `message` what is wrong, e.g. "`k1` = -1: must be > 0" or
 * "`l[2]` = NaN: must be a finite number". `message` (may be NULL) receives at most
 * `message_size` bytes, NUL-terminated (cut to fit; 128 bytes hold every message; nothing is
 * written for a size of 0); "ok" on success, the status's text on a bad pointer. The messages
 * are ASCII: a cut one is still a valid string in any encoding.
 *
 * Returns `ISMC_NN_STATUS_NULL_POINTER` / `ISMC_NN_STATUS_MISALIGNED` for a bad `controller`
 * or `settings`.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn3` the caller owns; `settings` is NULL or points
 * to an `IsmcNn3Settings`; `message` is NULL or points to `message_size` writable bytes.
 */
IsmcNnStatus ismc_nn3_init(struct IsmcNn3 *controller,
                           const struct IsmcNn3Settings *settings,
                           char *message,
                           size_t message_size);

/**
 * One sample: the reference `x_d` (mm), `x_d'` (mm/s), `x_d''` (mm/s^2) and the measured
 * position `x` (mm) and velocity `v` (mm/s) at `t_k` (`v` is ignored when the velocity is
 * estimated); writes `u_k` and its parts into `out`. Apply `out->u` over `[t_k, t_k + Ts)`.
 *
 * Returns `ISMC_NN_STATUS_OK`; `ISMC_NN_STATUS_NON_FINITE_INPUT` or
 * `ISMC_NN_STATUS_NUMERIC_FAULT` after a step that output the safe value (`out` is written:
 * apply its `u`); `ISMC_NN_STATUS_NULL_POINTER`, `ISMC_NN_STATUS_MISALIGNED` or
 * `ISMC_NN_STATUS_NOT_INITIALISED` without a step (`out` is not written).
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn3` the caller owns, not used by another call
 * during this one; `out` is NULL or points to an `IsmcNn3Output` the caller may write.
 */
IsmcNnStatus ismc_nn3_step(struct IsmcNn3 *controller,
                           float x_d,
                           float v_d,
                           float a_d,
                           float x,
                           float v,
                           struct IsmcNn3Output *out);

/**
 * Puts the controller back to its state before the first sample (`W(0)`, `km(0)`, no
 * integral), keeping its settings.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn3` the caller owns.
 */
IsmcNnStatus ismc_nn3_reset(struct IsmcNn3 *controller);

/**
 * Copies what the controller remembers (the weights `W` the next step uses, `km`, the error
 * integral, ...) into `out`.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn3` the caller owns; `out` is NULL or points to an
 * `IsmcNn3State` the caller may write.
 */
IsmcNnStatus ismc_nn3_state(const struct IsmcNn3 *controller, struct IsmcNn3State *out);

/**
 * Writes the controller's learned state (`W`, `km`, the error integral `z`) into `out`:
 * `ISMC_NN3_SAVED_SIZE` bytes of a versioned, checked format that `ismc_nn3_restore` of this
 * or a later version of the library reads back (a byte copy of the storage is refused by
 * another version). Returns `ISMC_NN_STATUS_BUFFER_TOO_SMALL` (nothing written) when `size` is
 * below `ISMC_NN3_SAVED_SIZE`.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn3` the caller owns; `out` is NULL or points to
 * `size` writable bytes.
 */
IsmcNnStatus ismc_nn3_save(const struct IsmcNn3 *controller, uint8_t *out, size_t size);

/**
 * Restores learned state that `ismc_nn3_save` wrote (`size` must be `ISMC_NN3_SAVED_SIZE`) into
 * an initialised controller: its `W`, `km` and error integral, its settings kept. Bytes that are
 * not such state (another size, node count or format, a failed checksum, a value that is not
 * finite, a negative `km`) give `ISMC_NN_STATUS_BAD_SAVED_STATE` and leave the controller as it
 * was.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn3` the caller owns; `bytes` is NULL or points to
 * `size` readable bytes.
 */
IsmcNnStatus ismc_nn3_restore(struct IsmcNn3 *controller, const uint8_t *bytes, size_t size);

/**
 * Fills `settings` with the paper's controller (IV-B) with 5 nodes: as
 * `ismc_nn3_default_settings`, with `L = diag(100, 200, 200, 200, 200)`.
 *
 * # Safety
 * `settings` is NULL or points to an `IsmcNn5Settings` the caller may write.
 */
IsmcNnStatus ismc_nn5_default_settings(struct IsmcNn5Settings *settings);

/**
 * Builds a 5-node controller from `settings` in `controller`: as `ismc_nn3_init`.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn5` the caller owns; `settings` is NULL or points
 * to an `IsmcNn5Settings`; `message` is NULL or points to `message_size` writable bytes.
 */
IsmcNnStatus ismc_nn5_init(struct IsmcNn5 *controller,
                           const struct IsmcNn5Settings *settings,
                           char *message,
                           size_t message_size);

/**
 * One sample of a 5-node controller: as `ismc_nn3_step`.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn5` the caller owns, not used by another call
 * during this one; `out` is NULL or points to an `IsmcNn5Output` the caller may write.
 */
IsmcNnStatus ismc_nn5_step(struct IsmcNn5 *controller,
                           float x_d,
                           float v_d,
                           float a_d,
                           float x,
                           float v,
                           struct IsmcNn5Output *out);

/**
 * Puts a 5-node controller back to its state before the first sample: as `ismc_nn3_reset`.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn5` the caller owns.
 */
IsmcNnStatus ismc_nn5_reset(struct IsmcNn5 *controller);

/**
 * Copies what a 5-node controller remembers into `out`: as `ismc_nn3_state`.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn5` the caller owns; `out` is NULL or points to an
 * `IsmcNn5State` the caller may write.
 */
IsmcNnStatus ismc_nn5_state(const struct IsmcNn5 *controller, struct IsmcNn5State *out);

/**
 * Writes a 5-node controller's learned state into `out` (`ISMC_NN5_SAVED_SIZE` bytes): as
 * `ismc_nn3_save`.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn5` the caller owns; `out` is NULL or points to
 * `size` writable bytes.
 */
IsmcNnStatus ismc_nn5_save(const struct IsmcNn5 *controller, uint8_t *out, size_t size);

/**
 * Restores a 5-node controller's learned state from `ismc_nn5_save`'s bytes: as
 * `ismc_nn3_restore`.
 *
 * # Safety
 * `controller` is NULL or points to an `IsmcNn5` the caller owns; `bytes` is NULL or points to
 * `size` readable bytes.
 */
IsmcNnStatus ismc_nn5_restore(struct IsmcNn5 *controller, const uint8_t *bytes, size_t size);

/**
 * What a status code means, as a static NUL-terminated string ("unknown status" for a value
 * that is none of the `ISMC_NN_STATUS_*`).
 */
const char *ismc_nn_status_text(IsmcNnStatus status);

/**
 * The C ABI version of the library linked, `ISMC_NN_ABI_VERSION` of its header: compare it with
 * the header's at start-up (a library and header of different versions disagree on the
 * structs' layout).
 */
uint32_t ismc_nn_abi_version(void);

#ifdef __cplusplus
}  /* extern "C" */
#endif  /* __cplusplus */

#endif  /* ISMC_NN_H */
