/* The C firmware: the closed loop of firmware/m4-demo (ISMC-NN from the Rust static library,
 * the on-chip plant in C) for DEMO_STEPS samples on the Cortex-M4F, one result line by
 * semihosting, then exit with success (or an `error:` line and failure). */
#include <stdio.h>

#include "demo_loop.h"

#ifndef DEMO_STEPS
#define DEMO_STEPS DEMO_DEFAULT_STEPS
#endif

/* The controller's storage: a static, so no heap and no stack for it. */
static IsmcNn3 controller;

int main(void) {
    IsmcNn3Settings settings;
    DemoOutcome outcome;
    char message[128];
    IsmcNnStatus status;
    demo_settings(&settings);
    status = ismc_nn3_init(&controller, &settings, message, sizeof message);
    if (status != ISMC_NN_STATUS_OK) {
        printf("error: controller settings: %s\n", message);
        return 1;
    }
    if (demo_run(&controller, DEMO_STEPS, &outcome) != 0) {
        printf("error: the loop could not run\n");
        return 1;
    }
    printf("result: e_ss=%.3e w=%.4f,%.4f,%.4f\n", (double)outcome.e_ss, (double)outcome.w[0],
           (double)outcome.w[1], (double)outcome.w[2]);
    return 0;
}
