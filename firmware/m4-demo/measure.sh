#!/usr/bin/env bash
# The firmware's instruction budget and footprint, as markdown tables on stdout.
#
# For each build (ISMC-NN with 3 nodes, with 5 nodes, and the plant alone with no controller
# linked) it builds the demo for N and 2N samples and runs both under QEMU with the instruction
# counting plugin (../tools/insncount.c): (insns(2N) - insns(N)) / N is what one loop step costs,
# start-up and printing cancelling out. N is at least 10000 (1 s), so that the N samples between
# the two runs are all in the steady-state band (t >= 1 s, where the loop also tracks e_ss) and
# both builds run the same loop code. The controller's share is a build's count minus the
# plant alone's. Flash is text + rodata (with the vector table), RAM is data + bss, both from
# arm-none-eabi-size; the stack (at the top of RAM) is not counted. Then, per function, where
# the instructions of a loop step go, with 3 nodes and for the plant alone (../tools/tbcount.c
# counts per translation block).
#
# Needs gcc, qemu-system-arm, arm-none-eabi-size (Debian: binutils-arm-none-eabi) and the
# thumbv7em-none-eabihf target. Usage: ./measure.sh [N]   (default N = 20000)
set -euo pipefail
cd "$(dirname "$0")"

n=${1:-20000}
if ! [[ $n =~ ^[1-9][0-9]*$ ]] || ((n < 10000)); then
    echo "usage: $0 [N], N a number of samples, at least 10000" >&2
    exit 2
fi
for tool in gcc qemu-system-arm arm-none-eabi-size arm-none-eabi-nm cargo; do
    command -v "$tool" >/dev/null || { echo "measure.sh: $tool is not installed" >&2; exit 1; }
done

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
gcc -shared -fPIC -O2 -o "$work/insncount.so" ../tools/insncount.c
gcc -shared -fPIC -O2 -o "$work/tbcount.so" ../tools/tbcount.c
target_dir=target/measure

# build NAME FEATURES STEPS: the ELF for these features and steps, as $work/NAME-STEPS.elf
build() {
    local name=$1 features=$2 steps=$3
    M4_DEMO_STEPS=$steps cargo build --release --quiet --target-dir "$target_dir" \
        ${features:+--features "$features"}
    cp "$target_dir/thumbv7em-none-eabihf/release/m4-demo" "$work/$name-$steps.elf"
}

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

# flash and RAM (bytes) of an ELF: text + rodata, data + bss (arm-none-eabi-size's Berkeley
# columns: text holds .vector_table, .text and .rodata; bss holds .bss and .uninit)
footprint() {
    arm-none-eabi-size -B "$1" | awk 'NR == 2 { print $1, $2 + $3 }'
}

declare -A per_step flash ram
for build_name in nodes3 nodes5 plant; do
    case $build_name in
        nodes3) features= ;;
        nodes5) features=nodes5 ;;
        plant) features=plant-only ;;
    esac
    build "$build_name" "$features" "$n"
    build "$build_name" "$features" "$((2 * n))"
    a=$(insns "$work/$build_name-$n.elf")
    b=$(insns "$work/$build_name-$((2 * n)).elf")
    per_step[$build_name]=$(awk -v a="$a" -v b="$b" -v n="$n" 'BEGIN { printf "%.1f", (b - a) / n }')
    read -r flash[$build_name] ram[$build_name] < <(footprint "$work/$build_name-$n.elf")
    grep '^result:' "$work/count.log.out" | sed "s/^/$build_name, $((2 * n)) samples: /" >&2
done

share() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", a - b }'; }

echo "Cortex-M4F on $(qemu-system-arm --version | head -n 1), $(rustc --version), $(date -u +%Y-%m-%d)"
echo "per loop step: (insns(2N) - insns(N)) / N with N = $n samples"
echo
echo "| build | instructions per loop step | flash (B) | RAM (B) |"
echo "| --- | ---: | ---: | ---: |"
echo "| ISMC-NN, 3 nodes, and plant | ${per_step[nodes3]} | ${flash[nodes3]} | ${ram[nodes3]} |"
echo "| ISMC-NN, 5 nodes, and plant | ${per_step[nodes5]} | ${flash[nodes5]} | ${ram[nodes5]} |"
echo "| plant alone (no controller linked) | ${per_step[plant]} | ${flash[plant]} | ${ram[plant]} |"
echo "| the controller's share, 3 nodes | $(share "${per_step[nodes3]}" "${per_step[plant]}") | $((flash[nodes3] - flash[plant])) | $((ram[nodes3] - ram[plant])) |"
echo "| the controller's share, 5 nodes | $(share "${per_step[nodes5]}" "${per_step[plant]}") | $((flash[nodes5] - flash[plant])) | $((ram[nodes5] - ram[plant])) |"

# Per function: the translation blocks' counts of the N and 2N runs, each named by the symbol of
# its own ELF that holds the block's start (the two builds differ in a constant, and their code
# may lie at slightly different addresses), added up, differenced, per sample.
per_function() {
    local name=$1 steps
    for steps in "$n" "$((2 * n))"; do
        qemu "$work/tbcount.so" "$work/$name-$steps.elf" "$work/tb-$name-$steps.log"
        arm-none-eabi-nm -S -C --defined-only "$work/$name-$steps.elf" >"$work/syms-$name-$steps"
    done
    awk -v n="$n" '
        function hex(s,    i, v) {
            v = 0; s = tolower(s)
            for (i = 1; i <= length(s); i++) v = v * 16 + index("0123456789abcdef", substr(s, i, 1)) - 1
            return v
        }
        FNR == 1 { file++; if (file % 2 == 1) k = 0 }
        # files 1 and 3: the symbols of the N and 2N builds; 2 and 4: their block counts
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
    ' "$work/syms-$name-$n" "$work/tb-$name-$n.log" \
        "$work/syms-$name-$((2 * n))" "$work/tb-$name-$((2 * n)).log"
}
per_function nodes3 >"$work/f-nodes3"
per_function plant >"$work/f-plant"
echo
echo "| function | 3 nodes and plant | plant alone | difference |"
echo "| --- | ---: | ---: | ---: |"
awk -F '\t' '
    FNR == 1 { file++ }
    { v[$1, file] = $2; names[$1] = 1 }
    END {
        for (f in names) {
            a = v[f, 1] + 0; b = v[f, 2] + 0
            if (a >= 0.05 || b >= 0.05) printf "%.1f\t| `%s` | %.1f | %.1f | %.1f |\n", a, f, a, b, a - b
        }
    }' "$work/f-nodes3" "$work/f-plant" | sort -rn | cut -f 2
