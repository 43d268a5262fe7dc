/* The smallest firmware with the library: the paper's controller in a static, one sample from
 * rest with x_d' = 2 pi mm/s, u printed by semihosting. Eq. (22) gives u = 34000 pi / 49400 =
 * 2.1622 V at that sample (see test_host.c). Built by examples/cmake and examples/make. */
#include <stdio.h>

#include "ismc_nn.h"

static IsmcNn3 controller;

int main(void) {
    IsmcNn3Settings settings;
    IsmcNn3Output out;
    char message[128];
    ismc_nn3_default_settings(&settings);
    settings.has_u_min = 1;
    settings.u_min = -10.0f;
    settings.has_u_max = 1;
    settings.u_max = 10.0f;
    if (ismc_nn3_init(&controller, &settings, message, sizeof message) != ISMC_NN_STATUS_OK) {
        printf("error: %s\n", message);
        return 1;
    }
    if (ismc_nn3_step(&controller, 0.0f, 6.2831853f, 0.0f, 0.0f, 0.0f, &out) !=
        ISMC_NN_STATUS_OK) {
        printf("error: step\n");
        return 1;
    }
    printf("app: u=%.4f\n", (double)out.u);
    return 0;
}
