/* The C API of ismc_nn.h on the host: the normal path against values worked out by hand from
 * the paper's equations, every error path (NULL pointers, bad settings, non-finite inputs, a
 * misaligned or uninitialised controller), then the closed loop of firmware/m4-demo, whose
 * result line it prints last. Exits 0 when every check holds, 1 otherwise. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "demo_loop.h"
#include "ismc_nn.h"

static int failures = 0;

/* The structs' sizes, checked at compile time against the header's (as its comment says; in C11
 * _Static_assert, here the C99 form: an array of negative size does not compile). */
typedef char settings3_size_is_the_headers[sizeof(IsmcNn3Settings) == ISMC_NN3_SETTINGS_SIZE ? 1 : -1];
typedef char settings5_size_is_the_headers[sizeof(IsmcNn5Settings) == ISMC_NN5_SETTINGS_SIZE ? 1 : -1];
typedef char output3_size_is_the_headers[sizeof(IsmcNn3Output) == ISMC_NN3_OUTPUT_SIZE ? 1 : -1];
typedef char state3_size_is_the_headers[sizeof(IsmcNn3State) == ISMC_NN3_STATE_SIZE ? 1 : -1];
typedef char status_is_32_bits[sizeof(IsmcNnStatus) == 4 ? 1 : -1];

#define CHECK(cond)                                                                  \
    do {                                                                             \
        if (!(cond)) {                                                               \
            printf("FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond);                   \
            failures++;                                                              \
        }                                                                            \
    } while (0)

/* |a - b| <= rel |b|: float results against double values worked out by hand. */
static int close_to(float a, double b, double rel) {
    return fabs((double)a - b) <= rel * fabs(b);
}

static const double PI = 3.14159265358979323846;

static IsmcNn3 zeroed; /* a static: zeroed, so not initialised */

/* The settings with one change, and init's status and message for them. */
static IsmcNnStatus init_with(IsmcNn3 *c, const IsmcNn3Settings *s, char *message, size_t n) {
    memset(message, 0x55, n);
    return ismc_nn3_init(c, s, message, n);
}

static void test_first_steps_by_hand(void) {
    IsmcNn3 c;
    IsmcNn3Settings s;
    IsmcNn3Output o;
    IsmcNn3State st;
    char message[128];
    const double k1 = 10, k2 = 2000, xi1 = 800, xi2 = 700, b0 = 4940, ts = 1e-4, gamma = 0.1;
    const double l[3] = {100, 200, 200};
    const float v_d = (float)(2.0 * PI);
    double theta, u, km1, q;
    CHECK(ismc_nn3_default_settings(&s) == ISMC_NN_STATUS_OK);
    CHECK(s.k1 == 10.0f && s.k2 == 2000.0f && s.xi1 == 800.0f && s.xi2 == 700.0f);
    CHECK(s.l[0] == 100.0f && s.l[1] == 200.0f && s.l[2] == 200.0f && s.gamma == 0.1f);
    CHECK(ismc_nn3_init(&c, &s, message, sizeof message) == ISMC_NN_STATUS_OK);
    CHECK(strcmp(message, "ok") == 0);

    /* Sample 1 at rest, x_d = 0, x_d' = 2 pi, x_d'' = 0: e = 0, e' = -2 pi, z = 0, so
     * sigma1 = 0, sigma2 = k1 e' = -20 pi, sigma2d = 0, sigma2d' = -xi1 sigma2, theta = sigma2;
     * W = 0, km = 0: u = surface = -(k2 e' - sigma2d' + xi2 theta) / (b0 k1), eq. (22). */
    CHECK(ismc_nn3_step(&c, 0.0f, v_d, 0.0f, 0.0f, 0.0f, &o) == ISMC_NN_STATUS_OK);
    theta = k1 * -2.0 * PI;
    u = -(k2 * -2.0 * PI + xi1 * theta + xi2 * theta) / (b0 * k1);
    CHECK(close_to(o.theta, theta, 1e-6));
    CHECK(close_to(o.sigma2, theta, 1e-6));
    CHECK(o.sigma1 == 0.0f && o.u_model == 0.0f && o.u_nn == 0.0f && o.u_robust == 0.0f);
    CHECK(close_to(o.u_surface, u, 1e-6));
    CHECK(close_to(o.u, u, 1e-6) && o.u == o.u_unlimited);
    CHECK(o.km == 0.0f && o.w[0] == 0.0f && o.f_nn == 0.0f && o.flags == 0);
    /* eq. (21): km_1 = Ts gamma |theta|; eq. (20): W moves with sign(v) = 0, so not at all */
    km1 = ts * gamma * fabs(theta);
    CHECK(ismc_nn3_state(&c, &st) == ISMC_NN_STATUS_OK);
    CHECK(close_to(st.km, km1, 1e-6));
    CHECK(st.w[0] == 0.0f && st.w[1] == 0.0f && st.w[2] == 0.0f);
    CHECK(st.started == 1 && st.missed == 0 && st.z == 0.0f);

    /* Sample 2, the same: the robust term is now -km_1 sign(theta) / b0 */
    CHECK(ismc_nn3_step(&c, 0.0f, v_d, 0.0f, 0.0f, 0.0f, &o) == ISMC_NN_STATUS_OK);
    CHECK(close_to(o.km, km1, 1e-6));
    CHECK(close_to(o.u_robust, km1 / b0, 1e-6));

    /* Sample 3 at v = 1 mm/s, x_d = x_d' = 0: e' = 1, theta = k1 = 10, Phi(1) = (1, q, q^2)
     * with q = 1 - e^-1, eq. (3); eq. (20): W_i = Ts l_i Phi_i sign(v) theta. */
    CHECK(ismc_nn3_step(&c, 0.0f, 0.0f, 0.0f, 0.0f, 1.0f, &o) == ISMC_NN_STATUS_OK);
    CHECK(close_to(o.theta, 10.0, 1e-6));
    CHECK(ismc_nn3_state(&c, &st) == ISMC_NN_STATUS_OK);
    q = 1.0 - exp(-1.0);
    CHECK(close_to(st.w[0], ts * l[0] * 10.0, 1e-6));
    CHECK(close_to(st.w[1], ts * l[1] * q * 10.0, 1e-6));
    CHECK(close_to(st.w[2], ts * l[2] * q * q * 10.0, 1e-6));
    CHECK(close_to(st.km, 2.0 * km1 + ts * gamma * 10.0, 1e-6));

    /* reset: back to before the first sample */
    CHECK(ismc_nn3_reset(&c) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_state(&c, &st) == ISMC_NN_STATUS_OK);
    CHECK(st.started == 0 && st.km == 0.0f && st.w[0] == 0.0f && st.z == 0.0f);
}

static void test_limits_and_five_nodes(void) {
    IsmcNn5 c5;
    IsmcNn5Settings s5;
    IsmcNn5Output o5;
    IsmcNn3 c;
    IsmcNn3Settings s;
    IsmcNn3Output o;
    char message[128];
    CHECK(ismc_nn5_default_settings(&s5) == ISMC_NN_STATUS_OK);
    CHECK(s5.l[3] == 200.0f && s5.l[4] == 200.0f);
    CHECK(ismc_nn5_init(&c5, &s5, NULL, 0) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn5_step(&c5, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, &o5) == ISMC_NN_STATUS_OK);
    /* the same first sample as with 3 nodes: u = -(k2 e' + (xi1 + xi2) k1 e') / (b0 k1) */
    CHECK(close_to(o5.u, (2000.0 * 1.0 + 1500.0 * 10.0) / 49400.0, 1e-6));
    /* limits: the unlimited u of 2 pi times that is lowered to u_max = 1 V */
    demo_settings(&s);
    s.u_max = 1.0f;
    CHECK(ismc_nn3_init(&c, &s, message, sizeof message) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_step(&c, 0.0f, (float)(2.0 * PI), 0.0f, 0.0f, 0.0f, &o) == ISMC_NN_STATUS_OK);
    CHECK(o.u == 1.0f && o.u_unlimited > 2.0f);
    CHECK((o.flags & ISMC_NN_FLAG_SATURATED_HIGH) != 0);
}

static void test_null_and_misaligned(void) {
    IsmcNn3 c;
    IsmcNn3Settings s;
    IsmcNn3Output o;
    IsmcNn3State st;
    char message[128];
    uint32_t words[ISMC_NN3_WORDS + 2];
    /* one byte into an aligned buffer: misaligned for the controller and for the output */
    IsmcNn3 *odd = (IsmcNn3 *)(void *)((unsigned char *)words + 1);
    IsmcNn3Output *odd_out = (IsmcNn3Output *)(void *)((unsigned char *)words + 1);
    memset(words, 0, sizeof words);
    CHECK(ismc_nn3_default_settings(NULL) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(ismc_nn5_default_settings(NULL) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(ismc_nn3_default_settings(&s) == ISMC_NN_STATUS_OK);
    CHECK(init_with(NULL, &s, message, sizeof message) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(strcmp(message, ismc_nn_status_text(ISMC_NN_STATUS_NULL_POINTER)) == 0);
    CHECK(ismc_nn3_init(&c, NULL, NULL, 0) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(ismc_nn3_step(NULL, 0, 0, 0, 0, 0, &o) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(ismc_nn3_reset(NULL) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(ismc_nn3_state(NULL, &st) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(ismc_nn5_init(NULL, NULL, NULL, 0) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(ismc_nn5_step(NULL, 0, 0, 0, 0, 0, NULL) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(ismc_nn5_reset(NULL) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(ismc_nn5_state(NULL, NULL) == ISMC_NN_STATUS_NULL_POINTER);
    /* a zeroed static holds no controller */
    CHECK(ismc_nn3_step(&zeroed, 0, 0, 0, 0, 0, &o) == ISMC_NN_STATUS_NOT_INITIALISED);
    CHECK(ismc_nn3_reset(&zeroed) == ISMC_NN_STATUS_NOT_INITIALISED);
    CHECK(ismc_nn3_state(&zeroed, &st) == ISMC_NN_STATUS_NOT_INITIALISED);
    /* misaligned */
    CHECK(init_with(odd, &s, message, sizeof message) == ISMC_NN_STATUS_MISALIGNED);
    CHECK(ismc_nn3_step(odd, 0, 0, 0, 0, 0, &o) == ISMC_NN_STATUS_MISALIGNED);
    CHECK(ismc_nn3_reset(odd) == ISMC_NN_STATUS_MISALIGNED);
    CHECK(ismc_nn3_state(odd, &st) == ISMC_NN_STATUS_MISALIGNED);
    CHECK(ismc_nn3_init(&c, &s, NULL, 0) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_step(&c, 0, 0, 0, 0, 0, NULL) == ISMC_NN_STATUS_NULL_POINTER);
    CHECK(ismc_nn3_step(&c, 0, 0, 0, 0, 0, odd_out) == ISMC_NN_STATUS_MISALIGNED);
    CHECK(ismc_nn3_state(&c, NULL) == ISMC_NN_STATUS_NULL_POINTER);
    /* nothing was written through the refused pointers */
    {
        size_t i;
        int untouched = 1;
        for (i = 0; i < sizeof words / sizeof words[0]; i++) untouched &= words[i] == 0;
        CHECK(untouched);
    }
    CHECK(strcmp(ismc_nn_status_text(99), "unknown status") == 0);
}

static void test_bad_settings(void) {
    static const struct {
        int field;
        const char *message;
    } cases[] = {
        {0, "`k1` = -1: must be > 0"},
        {1, "`l[2]` = NaN: must be a finite number"},
        {2, "`b0` = 0: must be non-zero"},
        {3, "`has_u_min` = 2: must be 0 (off) or 1 (on)"},
        {4, "`velocity` = 5: must be 0 (ISMC_NN_VELOCITY_MEASURED) or 1 "
            "(ISMC_NN_VELOCITY_ESTIMATED)"},
        {5, "`u_max` = -1: must be greater than `u_min` = 1"},
        {6, "`gamma` = inf: must be a finite number"},
    };
    size_t i;
    char message[128];
    char small[6];
    IsmcNn3 c;
    IsmcNn3Settings s;
    memset(&c, 0, sizeof c);
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        ismc_nn3_default_settings(&s);
        switch (cases[i].field) {
        case 0: s.k1 = -1.0f; break;
        case 1: s.l[2] = NAN; break;
        case 2: s.b0 = 0.0f; break;
        case 3: s.has_u_min = 2; break;
        case 4: s.velocity = 5; break;
        case 5: s.has_u_min = 1; s.u_min = 1.0f; s.has_u_max = 1; s.u_max = -1.0f; break;
        default: s.gamma = INFINITY; break;
        }
        CHECK(init_with(&c, &s, message, sizeof message) == ISMC_NN_STATUS_BAD_SETTINGS);
        if (strcmp(message, cases[i].message) != 0) {
            printf("FAIL bad settings %u: got \"%s\", expected \"%s\"\n", (unsigned)i, message,
                   cases[i].message);
            failures++;
        }
    }
    /* a refused init leaves the storage as it was */
    {
        IsmcNn3Output o;
        CHECK(ismc_nn3_step(&c, 0, 0, 0, 0, 0, &o) == ISMC_NN_STATUS_NOT_INITIALISED);
    }
    /* a short buffer: the start of the message, NUL-terminated */
    ismc_nn3_default_settings(&s);
    s.k1 = -1.0f;
    CHECK(init_with(&c, &s, small, sizeof small) == ISMC_NN_STATUS_BAD_SETTINGS);
    CHECK(memcmp(small, "`k1` \0", 6) == 0);
}

static void test_non_finite_inputs(void) {
    IsmcNn3 c;
    IsmcNn3Settings s;
    IsmcNn3Output o;
    IsmcNn3State before, after;
    const float bad[3] = {NAN, INFINITY, -INFINITY};
    int i, which;
    ismc_nn3_default_settings(&s);
    CHECK(ismc_nn3_init(&c, &s, NULL, 0) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_step(&c, 0.0f, 1.0f, 0.0f, 0.0f, 0.5f, &o) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_state(&c, &before) == ISMC_NN_STATUS_OK);
    for (i = 0; i < 3; i++) {
        for (which = 0; which < 5; which++) {
            float in[5] = {0.0f, 1.0f, 0.0f, 0.0f, 0.5f};
            in[which] = bad[i];
            CHECK(ismc_nn3_step(&c, in[0], in[1], in[2], in[3], in[4], &o) ==
                  ISMC_NN_STATUS_NON_FINITE_INPUT);
            /* the fault action's safe value (zero), the flag, the state held */
            CHECK(o.u == 0.0f && (o.flags & ISMC_NN_FLAG_FAULT_INPUT) != 0);
            CHECK(ismc_nn3_state(&c, &after) == ISMC_NN_STATUS_OK);
            CHECK(after.missed == (uint32_t)(5 * i + which + 1));
            CHECK(after.km == before.km && after.z == before.z && after.w[0] == before.w[0]);
        }
    }
    /* the next good sample clears the count */
    CHECK(ismc_nn3_step(&c, 0.0f, 1.0f, 0.0f, 0.0f, 0.5f, &o) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_state(&c, &after) == ISMC_NN_STATUS_OK && after.missed == 0);
}

/* The loop of firmware/m4-demo on the host: it tracks (the band well below 1e-4 mm, no fault,
 * weights of the size of the friction of eq. (2), 1 to 2.1 mm/s^2); its line is printed for
 * ci.sh to compare with the firmware's. */
static void test_closed_loop(void) {
    IsmcNn3 c;
    IsmcNn3Settings s;
    DemoOutcome out;
    char message[128];
    demo_settings(&s);
    CHECK(ismc_nn3_init(&c, &s, message, sizeof message) == ISMC_NN_STATUS_OK);
    CHECK(demo_run(&c, DEMO_DEFAULT_STEPS, &out) == 0);
    CHECK(out.faults == 0);
    CHECK(out.e_ss > 0.0f && out.e_ss < 1e-4f);
    CHECK(out.w[0] > 0.0f && out.w[0] < 2.5f && out.w[1] > 0.0f && out.w[2] > 0.0f);
    printf("result: e_ss=%.3e w=%.4f,%.4f,%.4f\n", (double)out.e_ss, (double)out.w[0],
           (double)out.w[1], (double)out.w[2]);
}

/* Learned state saved and restored into a fresh controller: the same W, km and integral; a
 * changed byte is refused and leaves the controller as it was; a storage whose layout word is
 * another version's is refused. */
static void test_save_restore_and_versions(void) {
    IsmcNn3 a, b;
    IsmcNn3Settings s;
    IsmcNn3Output o;
    IsmcNn3State sa, sb;
    uint8_t blob[ISMC_NN3_SAVED_SIZE];
    int k;
    CHECK(ismc_nn_abi_version() == ISMC_NN_ABI_VERSION);
    CHECK(ismc_nn3_default_settings(&s) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_init(&a, &s, NULL, 0) == ISMC_NN_STATUS_OK);
    for (k = 0; k < 1000; k++) {
        const float t = (float)k * 1e-4f, w = (float)(2.0 * PI);
        const float x_d = sinf(w * t), v_d = w * cosf(w * t);
        CHECK(ismc_nn3_step(&a, x_d, v_d, -w * w * x_d, x_d - 1e-3f, v_d, &o) == ISMC_NN_STATUS_OK);
    }
    CHECK(ismc_nn3_save(&a, blob, sizeof blob) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_save(&a, blob, sizeof blob - 1) == ISMC_NN_STATUS_BUFFER_TOO_SMALL);
    CHECK(ismc_nn3_init(&b, &s, NULL, 0) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_restore(&b, blob, sizeof blob) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_state(&a, &sa) == ISMC_NN_STATUS_OK && ismc_nn3_state(&b, &sb) == ISMC_NN_STATUS_OK);
    CHECK(memcmp(sa.w, sb.w, sizeof sa.w) == 0 && sa.km == sb.km && sa.z == sb.z);
    CHECK(sa.w[0] != 0.0f);
    blob[10] ^= 1;
    CHECK(ismc_nn3_init(&b, &s, NULL, 0) == ISMC_NN_STATUS_OK);
    CHECK(ismc_nn3_restore(&b, blob, sizeof blob) == ISMC_NN_STATUS_BAD_SAVED_STATE);
    CHECK(ismc_nn3_state(&b, &sb) == ISMC_NN_STATUS_OK && sb.w[0] == 0.0f && sb.km == 0.0f);
    /* the second word of the storage is the layout's */
    a.opaque[1] ^= 1u;
    CHECK(ismc_nn3_step(&a, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, &o) == ISMC_NN_STATUS_OTHER_VERSION);
    CHECK(strcmp(ismc_nn_status_text(ISMC_NN_STATUS_OTHER_VERSION), "unknown status") != 0);
}

int main(void) {
    CHECK(sizeof(IsmcNn3) == ISMC_NN3_SIZE && sizeof(IsmcNn5) == ISMC_NN5_SIZE);
    test_save_restore_and_versions();
    test_first_steps_by_hand();
    test_limits_and_five_nodes();
    test_null_and_misaligned();
    test_bad_settings();
    test_non_finite_inputs();
    test_closed_loop();
    if (failures) {
        printf("test_host: %d check(s) failed\n", failures);
        return 1;
    }
    printf("test_host: all checks passed\n");
    return 0;
}
