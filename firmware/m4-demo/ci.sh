#!/usr/bin/env bash
# CI for firmware/m4-demo: formatting, clippy with warnings as errors (the firmware in each of its
# builds, and the library with its tests on the host), the library's tests, the docs, then the
# firmware built and run under QEMU, which must print its result line and exit 0.
# Installs what it needs (QEMU, the ARM binutils, the thumbv7em-none-eabihf target).
set -euo pipefail
cd "$(dirname "$0")"

export CARGO_TERM_COLOR=never
step() { printf '\n==> %s\n' "$*"; }

step "m4-demo: tools"
missing=()
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
command -v arm-none-eabi-size >/dev/null || missing+=(binutils-arm-none-eabi)
if ((${#missing[@]})); then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update
    apt-get install -y --no-install-recommends "${missing[@]}"
fi
rustup component add rustfmt clippy >/dev/null 2>&1 || true
rustup target add thumbv7em-none-eabihf
qemu-system-arm --version | head -n 1
host=$(rustc -vV | sed -n 's/^host: //p')

step "m4-demo: format"
cargo fmt --check

step "m4-demo: clippy (firmware: 3 nodes, 5 nodes, plant only; library and tests on $host)"
cargo clippy --release -- -D warnings
cargo clippy --release --features nodes5 -- -D warnings
cargo clippy --release --features plant-only -- -D warnings
cargo clippy --lib --tests --examples --target "$host" -- -D warnings

step "m4-demo: library tests on $host"
cargo test --lib --target "$host"

step "m4-demo: docs"
RUSTDOCFLAGS="-D warnings" cargo doc --lib --no-deps --target "$host"

step "m4-demo: build"
cargo build --release

step "m4-demo: run under QEMU (mps2-an386)"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
status=0
timeout 300 cargo run --release 2>&1 | tee "$log" || status=$?
if ((status != 0)); then
    echo "m4-demo: the firmware exited with status $status" >&2
    exit 1
fi
if ! grep -Eq '^result: e_ss=[-+0-9.e]+ w=[-0-9.]+,[-0-9.]+,[-0-9.]+$' "$log"; then
    echo "m4-demo: no result line in the firmware's output" >&2
    exit 1
fi
echo "m4-demo: ok"
