/*
 * The closed loop of firmware/m4-demo, in C: the paper's ISMC-NN (the Rust library, through
 * ismc_nn.h) around the on-chip plant of eq. (26) with the friction of eq. (2), tracking
 * x_d = sin(2 pi t) mm at Ts = 1e-4 s. The plant and the reference are ports of
 * firmware/m4-demo/src/plant.rs and reference.rs with the same float operations in the same
 * order (compile with -ffp-contract=off), and expf is a port of the one the Rust demo uses
 * (the libm crate's, from musl and FreeBSD), so that the result line is bit for bit the Rust
 * demo's.
 */
#ifndef DEMO_LOOP_H
#define DEMO_LOOP_H

#include <stdint.h>

#include "ismc_nn.h"

/* Samples per second, 1 / Ts (Hz). */
#define DEMO_SAMPLE_RATE 10000u
/* The first sample of the steady-state band: t >= 1 s. */
#define DEMO_SETTLE_SAMPLES DEMO_SAMPLE_RATE
/* The paper's 5 s. */
#define DEMO_DEFAULT_STEPS (5u * DEMO_SAMPLE_RATE)
/* The output limits (V). */
#define DEMO_U_LIMIT 10.0f

/* What a run gives: e_ss = max |x - x_d| over t >= 1 s (mm; NaN if the state did not stay
 * finite), the weights W after the last sample (mm/s^2), the faulted samples. */
typedef struct {
    float e_ss;
    float w[3];
    uint32_t faults;
} DemoOutcome;

/* The reference at one sample: x_d (mm), x_d' (mm/s), x_d'' (mm/s^2). */
typedef struct {
    float x, v, a;
} DemoReference;

/* x_d = sin(2 pi t) mm at successive samples, exact in phase (reference.rs). */
typedef struct {
    uint32_t quarter, quadrant, r;
    float r_t, quarter_t, dphase, x_scale, v_scale, a_scale;
    float sin_c[9], cos_c[10];
} DemoSine;

/* The plant sampled with zero-order hold (plant.rs): Ad - I, Bd, b0, the friction. */
typedef struct {
    float ad_minus_i[2][2];
    float bd[2];
    float b0;
    float c0, alpha1, alpha2, beta1, beta2;
} DemoPlant;

/* The plant's position (mm) and velocity (mm/s). */
typedef struct {
    float x, v;
} DemoPlantState;

/* The libm crate's expf, ported: the function the Rust demo's plant and controller call. */
float demo_expf(float x);
/* The 1 Hz sine of amplitude 1 mm, 10000 samples a period; 0 on success. */
int demo_sine_init(DemoSine *s);
DemoReference demo_sine_next(DemoSine *s);
/* The paper's plant (26), friction (2), sampled at 1e-4 s; 0 on success. */
int demo_plant_init(DemoPlant *p);
void demo_plant_step(const DemoPlant *p, DemoPlantState *s, float u);
/* The demo's settings: the paper's, u limited to +/-10 V. */
void demo_settings(IsmcNn3Settings *s);
/* The closed loop for `steps` samples with `controller`, which must have been initialised with
 * demo_settings; 0 on success. */
int demo_run(IsmcNn3 *controller, uint32_t steps, DemoOutcome *out);

#endif /* DEMO_LOOP_H */
