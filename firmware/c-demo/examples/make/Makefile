# A Makefile firmware project with the ISMC-NN library (Cortex-M4F, newlib, semihosting).

CC := arm-none-eabi-gcc
ARCH := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
DEMO := ../..
.DEFAULT_GOAL := app.elf

# --- the ISMC-NN library: built by cargo (scheduled for the Cortex-M4), linked as a static
# library with its header ---
ISMC_NN_ROOT ?= ../../../..
ISMC_NN_TARGET_DIR ?= $(ISMC_NN_ROOT)/target
ISMC_NN_LIB := $(ISMC_NN_TARGET_DIR)/thumbv7em-none-eabihf/release/libismc_nn_c.a
CFLAGS += -I$(ISMC_NN_ROOT)/crates/ismc-nn-c/include
LDLIBS += $(ISMC_NN_LIB) -lm

app.elf: ../app.c $(DEMO)/startup_m4.c $(ISMC_NN_LIB)
	$(CC) $(CFLAGS) -o $@ ../app.c $(DEMO)/startup_m4.c $(LDFLAGS) $(LDLIBS)

# cargo decides whether the library is up to date: asked every time (FORCE), it rewrites the
# file only when a source changed, and only then is app.elf linked again
.PHONY: FORCE
$(ISMC_NN_LIB): FORCE
	cd $(ISMC_NN_ROOT) && CARGO_TARGET_THUMBV7EM_NONE_EABIHF_RUSTFLAGS=-Ctarget-cpu=cortex-m4 \
		cargo build -p ismc-nn-c --release --target thumbv7em-none-eabihf \
		--target-dir $(abspath $(ISMC_NN_TARGET_DIR))
# ---

CFLAGS += $(ARCH) -std=c99 -O2 -Wall -Wextra -Werror -pedantic
LDFLAGS += $(ARCH) --specs=rdimon.specs -nostartfiles -T $(DEMO)/mps2-an386.ld \
	-Wl,--gc-sections -Wl,--no-warn-execstack

.PHONY: clean
clean:
	rm -f app.elf
