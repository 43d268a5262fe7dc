/* The closed loop of firmware/m4-demo in C; see demo_loop.h. Compile with -ffp-contract=off:
 * every product and sum is rounded on its own, as in Rust. */
#include "demo_loop.h"

#include <math.h>
#include <string.h>

/* ---- expf: libm 0.2 src/math/expf.rs (FreeBSD e_expf.c), operation for operation ---- */

static float from_bits(uint32_t b) {
    float f;
    memcpy(&f, &b, sizeof f);
    return f;
}

static uint32_t to_bits(float f) {
    uint32_t b;
    memcpy(&b, &f, sizeof b);
    return b;
}

/* libm's generic scalbn for f32 (EXP_MAX 127, EXP_MIN -126, 24 significand bits). */
static float scalbnf_port(float x, int n) {
    if (n > 127) {
        x *= from_bits(0x7f000000u); /* 2^127 */
        n -= 127;
        if (n > 127) {
            x *= from_bits(0x7f000000u);
            n -= 127;
            if (n > 127) n = 127;
        }
    } else if (n < -126) {
        const float mul = from_bits(0x00800000u) * from_bits((uint32_t)(24 + 127) << 23);
        x *= mul; /* 2^-126 * 2^24 */
        n += 126 - 24;
        if (n < -126) {
            x *= mul;
            n += 126 - 24;
            if (n < -126) n = -126;
        }
    }
    return x * from_bits((uint32_t)(127 + n) << 23);
}

float demo_expf(float x) {
    static const float half[2] = {0.5f, -0.5f};
    const float ln2_hi = 6.9314575195e-01f;
    const float ln2_lo = 1.4286067653e-06f;
    const float inv_ln2 = 1.4426950216e+00f;
    const float p1 = 1.6666625440e-1f;
    const float p2 = -2.7667332906e-3f;
    const float x1p127 = from_bits(0x7f000000u);
    uint32_t hx = to_bits(x);
    int sign = (int)(hx >> 31);
    int k;
    float hi, lo, xx, c, y;
    hx &= 0x7fffffffu;
    if (hx >= 0x42aeac50u) {
        if (hx > 0x7f800000u) return x; /* NaN */
        if (hx >= 0x42b17218u && !sign) return x * x1p127; /* overflow */
        if (sign && hx >= 0x42cff1b5u) return 0.0f; /* underflow */
    }
    if (hx > 0x3eb17218u) {
        if (hx > 0x3f851592u) {
            k = (int)(inv_ln2 * x + half[sign]);
        } else {
            k = 1 - sign - sign;
        }
        {
            const float kf = (float)k;
            hi = x - kf * ln2_hi;
            lo = kf * ln2_lo;
            x = hi - lo;
        }
    } else if (hx > 0x39000000u) {
        k = 0;
        hi = x;
        lo = 0.0f;
    } else {
        return 1.0f + x;
    }
    xx = x * x;
    c = x - xx * (p1 + xx * p2);
    y = 1.0f + (x * c / (2.0f - c) - lo + hi);
    return k == 0 ? y : scalbnf_port(y, k);
}

/* ---- the reference: reference.rs ---- */

static const double TAU = 6.28318530717958647692528676655900577;

static const double SIN_C[9] = {
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362880.0,
    -1.0 / 39916800.0,
    1.0 / 6227020800.0,
    -1.0 / 1307674368000.0,
    1.0 / 355687428096000.0,
};

static const double COS_C[10] = {
    1.0,
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40320.0,
    -1.0 / 3628800.0,
    1.0 / 479001600.0,
    -1.0 / 87178291200.0,
    1.0 / 20922789888000.0,
    -1.0 / 6402373705728000.0,
};

int demo_sine_init(DemoSine *s) {
    const double amplitude = 1.0;
    const uint32_t period = DEMO_SAMPLE_RATE; /* samples per period of the 1 Hz sine */
    const double ts = 1.0 / (double)DEMO_SAMPLE_RATE;
    const double omega = TAU / ((double)period * ts);
    int i;
    s->quarter = period / 4;
    s->quadrant = 0;
    s->r = 0;
    s->r_t = 0.0f;
    s->quarter_t = (float)(double)(period / 4);
    s->dphase = (float)(TAU / (double)period);
    s->x_scale = (float)amplitude;
    s->v_scale = (float)(amplitude * omega);
    s->a_scale = (float)(-amplitude * omega * omega);
    for (i = 0; i < 9; i++) s->sin_c[i] = (float)SIN_C[i];
    for (i = 0; i < 10; i++) s->cos_c[i] = (float)COS_C[i];
    return 0;
}

/* sin and cos on [0, pi/4]: Horner in x^2 with the f32 terms (5 for sin, 6 for cos). */
static void sine_sin_cos(const DemoSine *s, float x, float *sin_out, float *cos_out) {
    const float x2 = x * x;
    float sv = s->sin_c[4];
    float cv = s->cos_c[5];
    int i;
    for (i = 3; i >= 0; i--) sv = sv * x2 + s->sin_c[i];
    for (i = 4; i >= 0; i--) cv = cv * x2 + s->cos_c[i];
    *sin_out = x * sv;
    *cos_out = cv;
}

DemoReference demo_sine_next(DemoSine *s) {
    float s0, c0, sv, cv;
    DemoReference r;
    if (2 * s->r <= s->quarter) {
        sine_sin_cos(s, s->r_t * s->dphase, &s0, &c0);
    } else {
        sine_sin_cos(s, (s->quarter_t - s->r_t) * s->dphase, &c0, &s0);
    }
    switch (s->quadrant) {
    case 0: sv = s0; cv = c0; break;
    case 1: sv = c0; cv = -s0; break;
    case 2: sv = -s0; cv = -c0; break;
    default: sv = -c0; cv = s0; break;
    }
    s->r += 1;
    s->r_t += 1.0f;
    if (s->r == s->quarter) {
        s->r = 0;
        s->r_t = 0.0f;
        s->quadrant = (s->quadrant + 1) & 3;
    }
    r.x = s->x_scale * sv;
    r.v = s->v_scale * cv;
    r.a = s->a_scale * sv;
    return r;
}

/* ---- the plant: plant.rs ---- */

typedef double M3[3][3];

/* c = a b, each entry summed from -0.0 in k order, as Rust's Iterator::sum of f64 does. */
static void mul3(M3 a, M3 b, M3 c) {
    int i, j, k;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            double sum = -0.0;
            for (k = 0; k < 3; k++) sum = sum + a[i][k] * b[k][j];
            c[i][j] = sum;
        }
    }
}

/* (Ad - I, Bd) of x'' = -a1 x' - a0 x + w by scaling and squaring (plant.rs's zoh). */
static int zoh(double a1, double a0, double ts, double ad_minus_i[2][2], double bd[2]) {
    M3 m = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
    M3 ms, term, e, next;
    double norm = 0.0, scale = 1.0;
    int squarings = 0, i, j, k;
    if (!(isfinite(ts) && ts > 0.0 && isfinite(a1) && isfinite(a0))) return -1;
    m[0][1] = ts;
    m[1][0] = -a0 * ts;
    m[1][1] = -a1 * ts;
    m[1][2] = ts;
    for (i = 0; i < 3; i++) {
        double row = -0.0;
        for (j = 0; j < 3; j++) row = row + fabs(m[i][j]);
        norm = fmax(norm, row);
    }
    while (norm * scale > 0.5) {
        scale *= 0.5;
        squarings += 1;
        if (squarings > 1100) return -1;
    }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) ms[i][j] = m[i][j] * scale;
    memcpy(term, ms, sizeof term);
    memcpy(e, ms, sizeof e);
    for (k = 2; k <= 22; k++) {
        mul3(term, ms, next);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) term[i][j] = next[i][j] / (double)k;
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) e[i][j] += term[i][j];
    }
    for (k = 0; k < squarings; k++) {
        mul3(e, e, next);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) e[i][j] = 2.0 * e[i][j] + next[i][j];
    }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            if (!isfinite(e[i][j])) return -1;
    ad_minus_i[0][0] = e[0][0];
    ad_minus_i[0][1] = e[0][1];
    ad_minus_i[1][0] = e[1][0];
    ad_minus_i[1][1] = e[1][1];
    bd[0] = e[0][2];
    bd[1] = e[1][2];
    return 0;
}

int demo_plant_init(DemoPlant *p) {
    /* eq. (26) and the friction of eq. (2) at the paper's values */
    const double a1 = 202.0, a0 = 248.4, b0 = 4940.0;
    const double alpha0 = 1.0, alpha1 = 1.1, alpha2 = 0.5, beta1 = 20.0, beta2 = 1.5;
    double e[2][2], bd[2];
    if (zoh(a1, a0, 1.0 / (double)DEMO_SAMPLE_RATE, e, bd) != 0) return -1;
    p->ad_minus_i[0][0] = (float)e[0][0];
    p->ad_minus_i[0][1] = (float)e[0][1];
    p->ad_minus_i[1][0] = (float)e[1][0];
    p->ad_minus_i[1][1] = (float)e[1][1];
    p->bd[0] = (float)bd[0];
    p->bd[1] = (float)bd[1];
    p->b0 = (float)b0;
    p->c0 = (float)(alpha0 + alpha2);
    p->alpha1 = (float)alpha1;
    p->alpha2 = (float)alpha2;
    p->beta1 = (float)beta1;
    p->beta2 = (float)beta2;
    return 0;
}

/* (x > 0) - (x < 0), as ismc_nn::sign: 0 at 0 and for NaN. */
static float sign_of(float x) {
    const float positive = x > 0.0f ? 1.0f : 0.0f;
    const float negative = x < 0.0f ? 1.0f : 0.0f;
    return positive - negative;
}

void demo_plant_step(const DemoPlant *p, DemoPlantState *s, float u) {
    const float speed = fabsf(s->v);
    const float magnitude = p->c0 + p->alpha1 * demo_expf(-p->beta1 * speed) -
                            p->alpha2 * demo_expf(-p->beta2 * speed);
    const float input = p->b0 * u + magnitude * sign_of(s->v);
    const float dx = p->ad_minus_i[0][0] * s->x + p->ad_minus_i[0][1] * s->v + p->bd[0] * input;
    const float dv = p->ad_minus_i[1][0] * s->x + p->ad_minus_i[1][1] * s->v + p->bd[1] * input;
    s->x += dx;
    s->v += dv;
}

/* ---- the loop: lib.rs's simulate and run_ismc_nn ---- */

void demo_settings(IsmcNn3Settings *s) {
    ismc_nn3_default_settings(s);
    s->ts = (float)(1.0 / (double)DEMO_SAMPLE_RATE);
    s->has_u_min = 1;
    s->u_min = -DEMO_U_LIMIT;
    s->has_u_max = 1;
    s->u_max = DEMO_U_LIMIT;
}

int demo_run(IsmcNn3 *controller, uint32_t steps, DemoOutcome *out) {
    DemoPlant plant;
    DemoSine sine;
    DemoPlantState s = {0.0f, 0.0f};
    IsmcNn3Output o;
    IsmcNn3State state;
    float e_ss = 0.0f;
    uint32_t k, faults = 0;
    if (demo_plant_init(&plant) != 0 || demo_sine_init(&sine) != 0) return -1;
    for (k = 0; k < steps; k++) {
        const DemoReference r = demo_sine_next(&sine);
        const IsmcNnStatus status = ismc_nn3_step(controller, r.x, r.v, r.a, s.x, s.v, &o);
        if (status != ISMC_NN_STATUS_OK && status != ISMC_NN_STATUS_NON_FINITE_INPUT &&
            status != ISMC_NN_STATUS_NUMERIC_FAULT)
            return -1;
        faults += (o.flags & (ISMC_NN_FLAG_FAULT_INPUT | ISMC_NN_FLAG_FAULT_NUMERIC)) != 0;
        if (k >= DEMO_SETTLE_SAMPLES) {
            const float e = fabsf(s.x - r.x);
            if (e > e_ss) e_ss = e;
        }
        demo_plant_step(&plant, &s, o.u);
    }
    if (!(isfinite(s.x) && isfinite(s.v))) e_ss = NAN;
    if (ismc_nn3_state(controller, &state) != ISMC_NN_STATUS_OK) return -1;
    out->e_ss = e_ss;
    out->w[0] = state.w[0];
    out->w[1] = state.w[1];
    out->w[2] = state.w[2];
    out->faults = faults;
    return 0;
}
