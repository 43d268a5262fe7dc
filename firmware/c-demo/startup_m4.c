/* Start-up for the Cortex-M4F of QEMU's mps2-an386 with newlib and semihosting (rdimon): the
 * vector table, the reset handler (data and bss, the FPU, the semihosting handles, main, exit)
 * and a hard-fault handler that says so and exits with failure. */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern void initialise_monitor_handles(void);
extern int main(void);

void Reset_Handler(void);
void HardFault_Handler(void);
static void Default_Handler(void);

/* SYS_WRITE0 by semihosting: writes a NUL-terminated string without going through stdio. */
static void semihosting_write0(const char *s) {
    register uint32_t op __asm__("r0") = 0x04;
    register const char *arg __asm__("r1") = s;
    __asm__ volatile("bkpt 0xab" : "+r"(op) : "r"(arg) : "memory");
}

/* newlib's exit runs __libc_fini_array, which calls _fini; crti.o (left out with the C
 * run-time start-up files) would give it. No constructors or destructors here. `used`: only
 * newlib refers to them, which link-time optimisation (-flto) does not see, so without it
 * they would be dropped before newlib is linked ("undefined reference to `_fini'"). */
void _init(void);
void _fini(void);
__attribute__((used)) void _init(void) {}
__attribute__((used)) void _fini(void) {}

void Reset_Handler(void) {
    uint32_t *src = &_sidata, *dst = &_sdata;
    volatile uint32_t *const cpacr = (volatile uint32_t *)0xE000ED88u;
    while (dst < &_edata) *dst++ = *src++;
    for (dst = &_sbss; dst < &_ebss;) *dst++ = 0;
    /* CP10 and CP11 full access: the FPU on, before any float instruction */
    *cpacr |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    initialise_monitor_handles();
    exit(main());
}

void HardFault_Handler(void) {
    semihosting_write0("error: hard fault\n");
    _Exit(1);
}

static void Default_Handler(void) {
    semihosting_write0("error: unexpected exception\n");
    _Exit(1);
}

/* Initial stack pointer, then the handlers of the Cortex-M4's system exceptions (as
 * addresses: ISO C has no conversion between object and function pointers). */
__attribute__((section(".isr_vector"), used)) static const uintptr_t vectors[16] = {
    (uintptr_t)&_estack,
    (uintptr_t)Reset_Handler,
    (uintptr_t)Default_Handler,   /* NMI */
    (uintptr_t)HardFault_Handler, /* HardFault */
    (uintptr_t)Default_Handler,   /* MemManage */
    (uintptr_t)Default_Handler,   /* BusFault */
    (uintptr_t)Default_Handler,   /* UsageFault */
    0,
    0,
    0,
    0,
    (uintptr_t)Default_Handler, /* SVCall */
    (uintptr_t)Default_Handler, /* DebugMonitor */
    0,
    (uintptr_t)Default_Handler, /* PendSV */
    (uintptr_t)Default_Handler, /* SysTick */
};
