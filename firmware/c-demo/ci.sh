#!/usr/bin/env bash
# CI for firmware/c-demo: the C API's host test (make test), the C firmware under QEMU
# (make qemu), and the check that the C firmware's result line, the host C loop's and the Rust
# firmware's (firmware/m4-demo under QEMU) are one and the same line.
# Installs what it needs (gcc, g++ and clang for the header's tests, the ARM cross gcc and newlib,
# QEMU, the thumbv7em-none-eabihf target).
set -euo pipefail
cd "$(dirname "$0")"

export CARGO_TERM_COLOR=never
step() { printf '\n==> %s\n' "$*"; }

step "c-demo: tools"
missing=()
command -v gcc >/dev/null || missing+=(gcc)
command -v g++ >/dev/null || missing+=(g++)
command -v clang >/dev/null || missing+=(clang)
command -v make >/dev/null || missing+=(make)
command -v cmake >/dev/null || missing+=(cmake)
command -v arm-none-eabi-gcc >/dev/null || missing+=(gcc-arm-none-eabi)
[[ -e /usr/lib/arm-none-eabi/newlib/rdimon.specs ]] || missing+=(libnewlib-arm-none-eabi)
command -v arm-none-eabi-size >/dev/null || missing+=(binutils-arm-none-eabi)
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
if ((${#missing[@]})); then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update
    apt-get install -y --no-install-recommends "${missing[@]}"
fi
rustup target add thumbv7em-none-eabihf
arm-none-eabi-gcc --version | head -n 1

step "c-demo: the host C test of the API (make test)"
host_log=$(mktemp)
qemu_log=$(mktemp)
rust_log=$(mktemp)
trap 'rm -f "$host_log" "$qemu_log" "$rust_log"' EXIT
make test 2>&1 | tee "$host_log"

step "c-demo: the C firmware under QEMU (make qemu)"
status=0
make qemu 2>&1 | tee "$qemu_log" || status=$?
if ((status != 0)); then
    echo "c-demo: the C firmware failed (make qemu exited with status $status)" >&2
    exit 1
fi
make size
make no-panic

step "c-demo: the C firmware with link-time optimisation (make qemu M4_EXTRA=-flto)"
lto_log=$(mktemp)
make qemu M4_EXTRA=-flto BUILD=build/lto 2>&1 | tee "$lto_log"

step "c-demo: a second make rebuilds nothing (cargo is asked; nothing is compiled or linked)"
stamp=$(mktemp)
make test qemu no-panic >/dev/null
remade=$(find build -type f -newer "$stamp")
rm -f "$stamp"
if [[ -n $remade ]]; then
    echo "c-demo: a second make rebuilt what was up to date:" >&2
    echo "$remade" >&2
    exit 1
fi

step "c-demo: the Rust firmware (firmware/m4-demo) under QEMU"
(cd ../m4-demo && timeout 300 cargo run --release) 2>&1 | tee "$rust_log"

step "c-demo: the README's CMake and Makefile projects (examples/), built and run under QEMU"
examples_dir=$(mktemp -d)
trap 'rm -f "$host_log" "$qemu_log" "$rust_log" "$lto_log"; rm -rf "$examples_dir"' EXIT
target_dir=${CARGO_TARGET_DIR:-$(cd ../.. && pwd)/target}
cmake -S examples/cmake -B "$examples_dir/cmake" -DCMAKE_TOOLCHAIN_FILE=arm-none-eabi.cmake \
    -DISMC_NN_TARGET_DIR="$target_dir" >/dev/null
cmake --build "$examples_dir/cmake"
make -C examples/make ISMC_NN_TARGET_DIR="$target_dir"
stamp=$(mktemp)
make -C examples/make ISMC_NN_TARGET_DIR="$target_dir" >/dev/null
if [[ examples/make/app.elf -nt $stamp ]]; then
    echo "c-demo: a second make of examples/make linked app.elf again, though it was up to date" >&2
    exit 1
fi
rm -f "$stamp"
mv examples/make/app.elf "$examples_dir/make-app.elf"
for elf in "$examples_dir/cmake/app.elf" "$examples_dir/make-app.elf"; do
    # eq. (22) at the first sample from rest, x_d' = 2 pi mm/s: 34000 pi / 49400 V
    out=$(timeout 60 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
        -semihosting-config enable=on,target=native -kernel "$elf")
    echo "$elf: $out"
    [[ $out == "app: u=2.1622" ]] || { echo "c-demo: $elf printed the wrong u" >&2; exit 1; }
done

line() { grep -E '^result: ' "$1" | tail -n 1; }
host=$(line "$host_log")
qemu=$(line "$qemu_log")
lto=$(line "$lto_log")
rust=$(line "$rust_log")
printf '\nhost C loop:      %s\nC firmware:       %s\nC firmware, LTO:  %s\nRust firmware:    %s\n' \
    "$host" "$qemu" "$lto" "$rust"
if [[ -z $qemu || -z $rust || $qemu != "$rust" || $host != "$rust" || $lto != "$rust" ]]; then
    echo "c-demo: the result lines differ (or one is missing)" >&2
    exit 1
fi
echo "c-demo: ok, the C firmware's line is the Rust firmware's"
