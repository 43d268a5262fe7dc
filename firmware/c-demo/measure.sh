#!/usr/bin/env bash
# The C firmware's instruction budget and footprint, next to the Rust firmware's
# (firmware/m4-demo, 3 nodes), as markdown tables on stdout.
#
# As firmware/m4-demo/measure.sh: each firmware is built for N and 2N samples and run under
# QEMU with the instruction-counting plugin (../tools/insncount.c); (insns(2N) - insns(N)) / N
# is one loop step, start-up and printing cancelling out (N >= 10000: the samples between the
# two runs are all in the steady-state band). Flash is text + rodata (with the vector table) +
# the initial values of data, RAM is data + bss (arm-none-eabi-size); the stack is not counted.
# The library's share of flash and RAM is the sizes of the input sections the linker took from
# libismc_nn_c.a (its map file); its share of a step is the instructions executed in its
# functions (../tools/tbcount.c per translation block, named by the ELF's symbols).
#
# Needs what `make qemu` needs, gcc (for the plugins) and arm-none-eabi-nm.
# Usage: ./measure.sh [N]   (default N = 20000)
set -euo pipefail
cd "$(dirname "$0")"

n=${1:-20000}
if ! [[ $n =~ ^[1-9][0-9]*$ ]] || ((n < 10000)); then
    echo "usage: $0 [N], N a number of samples, at least 10000" >&2
    exit 2
fi
for tool in gcc make qemu-system-arm arm-none-eabi-gcc arm-none-eabi-size arm-none-eabi-nm cargo; do
    command -v "$tool" >/dev/null || { echo "measure.sh: $tool is not installed" >&2; exit 1; }
done

root=$(cd ../.. && pwd)
target_dir=${CARGO_TARGET_DIR:-$root/target}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
gcc -shared -fPIC -O2 -o "$work/insncount.so" ../tools/insncount.c
gcc -shared -fPIC -O2 -o "$work/tbcount.so" ../tools/tbcount.c

# qemu PLUGIN ELF LOG: runs ELF with PLUGIN logging to LOG; fails unless it prints a result
# line and exits 0.
qemu() {
    local plugin=$1 elf=$2 log=$3
    if ! timeout 300 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
        -semihosting-config enable=on,target=native \
        -plugin "$plugin" -d plugin -D "$log" -kernel "$elf" >"$log.out"; then
        echo "measure.sh: $elf failed under QEMU:" >&2
        cat "$log.out" >&2
        exit 1
    fi
    grep -q '^result:' "$log.out" || { echo "measure.sh: no result line from $elf" >&2; exit 1; }
}

insns() {
    qemu "$work/insncount.so" "$1" "$work/count.log"
    awk '/^insns:/ { print $2 }' "$work/count.log"
}

for steps in "$n" "$((2 * n))"; do
    make --quiet BUILD="$work/c" DEMO_STEPS="$steps" "$work/c/c-demo-$steps.elf" >&2
    arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
        --specs=rdimon.specs -nostartfiles -T mps2-an386.ld -Wl,--gc-sections \
        -Wl,--no-warn-execstack -Wl,-Map="$work/c-$steps.map" -o "$work/c-map-$steps.elf" \
        -std=c99 -O2 -ffp-contract=off -ffunction-sections -fdata-sections \
        -I"$root/crates/ismc-nn-c/include" -DDEMO_STEPS="${steps}u" \
        main_m4.c demo_loop.c startup_m4.c \
        "$target_dir/thumbv7em-none-eabihf/release/libismc_nn_c.a" -lm
    cmp -s "$work/c/c-demo-$steps.elf" "$work/c-map-$steps.elf" ||
        echo "measure.sh: note: the map build differs from make's (a path in debug info)" >&2
    (cd ../m4-demo && M4_DEMO_STEPS=$steps cargo build --release --quiet \
        --target-dir "$target_dir/c-demo-measure")
    cp "$target_dir/c-demo-measure/thumbv7em-none-eabihf/release/m4-demo" "$work/rust-$steps.elf"
done

declare -A per_step flash ram
for build in c rust; do
    case $build in
        c) a_elf="$work/c/c-demo-$n.elf"; b_elf="$work/c/c-demo-$((2 * n)).elf" ;;
        rust) a_elf="$work/rust-$n.elf"; b_elf="$work/rust-$((2 * n)).elf" ;;
    esac
    a=$(insns "$a_elf")
    b=$(insns "$b_elf")
    per_step[$build]=$(awk -v a="$a" -v b="$b" -v n="$n" 'BEGIN { printf "%.1f", (b - a) / n }')
    read -r flash[$build] ram[$build] < <(arm-none-eabi-size -A "$a_elf" | awk '
        $1 == ".isr_vector" || $1 == ".vector_table" || $1 == ".text" || $1 == ".rodata" ||
        $1 ~ /^\.ARM\./ || $1 == ".init_array" || $1 == ".data" { f += $2 }
        $1 == ".data" || $1 == ".bss" || $1 == ".uninit" { r += $2 }
        END { print f, r }')
    grep '^result:' "$work/count.log.out" | sed "s/^/$build, $((2 * n)) samples: /" >&2
done

# The library's share of the C firmware's flash and RAM: its input sections in the map.
read -r lib_flash lib_ram < <(awk '
    function hex(s,    i, v) {
        v = 0; s = tolower(substr(s, 3))
        for (i = 1; i <= length(s); i++) v = v * 16 + index("0123456789abcdef", substr(s, i, 1)) - 1
        return v
    }
    /^Linker script and memory map/ { on = 1; next }
    !on { next }
    # an input section: " .name  0xADDR  0xSIZE  file", possibly with the name on its own line
    NF == 1 && $1 ~ /^\./ { pending = $1; next }
    {
        name = ""; addr = ""; size = ""; file = ""
        if (NF >= 4 && $1 ~ /^\./ && $2 ~ /^0x/ && $3 ~ /^0x/) { name = $1; size = $3; file = $4 }
        else if (NF >= 3 && pending != "" && $1 ~ /^0x/ && $2 ~ /^0x/) { name = pending; size = $2; file = $3 }
        pending = ""
        if (name == "" || file !~ /libismc_nn_c\.a/) next
        v = hex(size)
        if (name ~ /^\.(text|rodata)/) f += v
        else if (name ~ /^\.data/) { f += v; r += v }
        else if (name ~ /^\.bss/) r += v
    }
    END { print f + 0, r + 0 }' "$work/c-$n.map")

# Per function: the translation blocks of the N and 2N runs of the C firmware, each named by the
# symbol of its ELF that holds the block's start, differenced, per sample.
per_function() {
    local steps
    for steps in "$n" "$((2 * n))"; do
        qemu "$work/tbcount.so" "$work/c/c-demo-$steps.elf" "$work/tb-$steps.log"
        arm-none-eabi-nm -S -C --defined-only "$work/c/c-demo-$steps.elf" >"$work/syms-$steps"
    done
    awk -v n="$n" '
        function hex(s,    i, v) {
            v = 0; s = tolower(s)
            for (i = 1; i <= length(s); i++) v = v * 16 + index("0123456789abcdef", substr(s, i, 1)) - 1
            return v
        }
        FNR == 1 { file++; if (file % 2 == 1) k = 0 }
        file % 2 == 1 {
            if (NF >= 4 && $3 ~ /^[tTwW]$/) {
                k++; lo[k] = hex($1); hi[k] = lo[k] + hex($2)
                name[k] = $4; for (i = 5; i <= NF; i++) name[k] = name[k] " " $i
            }
            next
        }
        /^tb / {
            a = hex($2); f = "(no symbol)"
            for (i = 1; i <= k; i++) if (a >= lo[i] && a < hi[i]) { f = name[i]; break }
            total[f] += (file == 2 ? -1 : 1) * $3 * $4
        }
        END { for (f in total) printf "%s\t%.1f\n", f, total[f] / n }
    ' "$work/syms-$n" "$work/tb-$n.log" "$work/syms-$((2 * n))" "$work/tb-$((2 * n)).log"
}
per_function | sort -t "$(printf '\t')" -k 2 -rn >"$work/functions"
# the library's functions: those the archive defines (demangled as nm -C names them)
arm-none-eabi-nm -C --defined-only "$target_dir/thumbv7em-none-eabihf/release/libismc_nn_c.a" 2>/dev/null |
    awk 'NF >= 3 && $2 ~ /^[tTwW]$/ { s = $3; for (i = 4; i <= NF; i++) s = s " " $i; print s }' |
    sort -u >"$work/lib-symbols"
lib_step=$(awk -F '\t' 'FNR == NR { lib[$1] = 1; next } ($1 in lib) { s += $2 } END { printf "%.1f", s }' \
    "$work/lib-symbols" "$work/functions")

echo "Cortex-M4F on $(qemu-system-arm --version | head -n 1), $(rustc --version), $(arm-none-eabi-gcc --version | head -n 1), $(date -u +%Y-%m-%d)"
echo "per loop step: (insns(2N) - insns(N)) / N with N = $n samples"
echo
echo "| firmware | instructions per loop step | flash (B) | RAM (B) |"
echo "| --- | ---: | ---: | ---: |"
echo "| C firmware (firmware/c-demo), 3 nodes | ${per_step[c]} | ${flash[c]} | ${ram[c]} |"
echo "| its ISMC-NN library (libismc_nn_c.a) | $lib_step | $lib_flash | $lib_ram |"
echo "| Rust firmware (firmware/m4-demo), 3 nodes | ${per_step[rust]} | ${flash[rust]} | ${ram[rust]} |"
echo
echo "| function of the C firmware | instructions per loop step |"
echo "| --- | ---: |"
awk -F '\t' '$2 >= 0.05 { printf "| `%s` | %.1f |\n", $1, $2 }' "$work/functions"
