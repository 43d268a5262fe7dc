# The ISMC-NN controller from C: the static library of crates/ismc-nn-c, its header, a host test
# of the API, and the closed loop of firmware/m4-demo as a C firmware under QEMU.
#
#   make test   the host library (cargo), then the host C test of the API and of the loop (gcc)
#   make qemu   the thumbv7em-none-eabihf library, the C firmware (arm-none-eabi-gcc, newlib,
#               semihosting), run under QEMU's mps2-an386: prints the result line
#   make size   the firmware's flash and RAM (arm-none-eabi-size)
#   make no-panic  links the firmware keeping every entry point of the library, and fails if
#               the Rust panic handler or any core::panicking function is left in it
#
# Needs cargo with the thumbv7em-none-eabihf target, gcc, gcc-arm-none-eabi,
# libnewlib-arm-none-eabi and qemu-system-arm (Debian's packages; ci.sh installs them).

ROOT := $(abspath ../..)
CARGO ?= cargo
CARGO_TARGET_DIR ?= $(ROOT)/target
export CARGO_TARGET_DIR
INCLUDE := $(ROOT)/crates/ismc-nn-c/include
HEADER := $(INCLUDE)/ismc_nn.h
BUILD ?= build
DEMO_STEPS ?= 50000

HOST_LIB := $(CARGO_TARGET_DIR)/release/libismc_nn_c.a
M4_LIB := $(CARGO_TARGET_DIR)/thumbv7em-none-eabihf/release/libismc_nn_c.a

# ISO C99, warnings as errors, and no fused multiply-add: every product and sum rounded on its
# own, as in the Rust demo.
CFLAGS := -std=c99 -O2 -Wall -Wextra -Werror -pedantic -ffp-contract=off -I$(INCLUDE)
HOST_CC ?= gcc
HOST_LIBS := -lpthread -ldl -lm
M4_CC ?= arm-none-eabi-gcc
M4_ARCH := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
# More flags for the firmware's compile and link, e.g. M4_EXTRA=-flto (with BUILD=build/lto).
M4_EXTRA ?=
M4_CFLAGS := $(M4_ARCH) -ffunction-sections -fdata-sections $(M4_EXTRA)
M4_LDFLAGS := $(M4_ARCH) $(M4_EXTRA) --specs=rdimon.specs -nostartfiles -T mps2-an386.ld -Wl,--gc-sections -Wl,--no-warn-execstack
comma := ,
QEMU := qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
	-semihosting-config enable=on,target=native

.PHONY: test qemu size no-panic lib-host lib-m4 clean FORCE

# cargo decides whether the libraries are up to date: it is asked every time (FORCE), and what
# links a library is remade only if cargo rewrote it.
lib-host: $(HOST_LIB)
lib-m4: $(M4_LIB)
$(HOST_LIB): FORCE
	cd $(ROOT) && $(CARGO) build -p ismc-nn-c --release
$(M4_LIB): FORCE
	cd $(ROOT) && CARGO_TARGET_THUMBV7EM_NONE_EABIHF_RUSTFLAGS=-Ctarget-cpu=cortex-m4 \
		$(CARGO) build -p ismc-nn-c --release --target thumbv7em-none-eabihf

$(BUILD):
	mkdir -p $(BUILD)

$(BUILD)/test_host: test_host.c demo_loop.c demo_loop.h $(HEADER) $(HOST_LIB) | $(BUILD)
	$(HOST_CC) $(CFLAGS) -o $@ test_host.c demo_loop.c $(HOST_LIB) $(HOST_LIBS)

test: $(BUILD)/test_host
	$(BUILD)/test_host

$(BUILD)/c-demo-$(DEMO_STEPS).elf: main_m4.c startup_m4.c demo_loop.c demo_loop.h $(HEADER) mps2-an386.ld $(M4_LIB) | $(BUILD)
	$(M4_CC) $(CFLAGS) $(M4_CFLAGS) -DDEMO_STEPS=$(DEMO_STEPS)u -o $@ \
		main_m4.c demo_loop.c startup_m4.c $(M4_LDFLAGS) $(M4_LIB) -lm

qemu: $(BUILD)/c-demo-$(DEMO_STEPS).elf
	timeout 300 $(QEMU) -kernel $<

size: $(BUILD)/c-demo-$(DEMO_STEPS).elf
	arm-none-eabi-size -B $<

# Every entry point of the header, kept by the linker; --gc-sections then keeps exactly the code
# they can reach. If none of it can panic, the panic handler (rust_begin_unwind) and core's
# panicking functions are not in the ELF.
ENTRY_POINTS := ismc_nn3_default_settings ismc_nn3_init ismc_nn3_step ismc_nn3_reset \
	ismc_nn3_state ismc_nn3_save ismc_nn3_restore ismc_nn5_default_settings ismc_nn5_init \
	ismc_nn5_step ismc_nn5_reset ismc_nn5_save ismc_nn5_restore ismc_nn_abi_version \
	ismc_nn5_state ismc_nn_status_text

$(BUILD)/all-entry-points.elf: main_m4.c startup_m4.c demo_loop.c demo_loop.h $(HEADER) mps2-an386.ld $(M4_LIB) | $(BUILD)
	$(M4_CC) $(CFLAGS) $(M4_CFLAGS) -o $@ main_m4.c demo_loop.c startup_m4.c $(M4_LDFLAGS) \
		$(addprefix -Wl$(comma)--require-defined=,$(ENTRY_POINTS)) $(M4_LIB) -lm

no-panic: $(BUILD)/all-entry-points.elf
	@arm-none-eabi-nm -C $< | grep -E 'rust_begin_unwind|core::panicking|panic_fmt' && \
		{ echo "no-panic: the panic handler is reachable from an entry point (above)" >&2; exit 1; } || \
		echo "no-panic: no panic code is reachable from the $(words $(ENTRY_POINTS)) entry points"

clean:
	rm -rf $(BUILD)
