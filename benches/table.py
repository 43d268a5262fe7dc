#!/usr/bin/env python3
"""docs/speed.md's table of what `cargo bench` measured, from criterion's estimates.

Usage, from the repository's root, after `cargo bench`:

    python3 benches/table.py [target/criterion]

Prints, as markdown: the machine, then every benchmark's median time and the 95 % interval of
that median, then the ratios the targets are stated in (the runner against bare_loop, the trace
against no trace, the controller step against 20 ns). The median, not the mean: on a virtual
machine whose neighbours take its cores now and then, a few slow samples move the mean of a
nanosecond benchmark by a quarter and the median hardly at all.
"""

import json
import os
import platform
import subprocess
import sys


def estimates(root):
    """{full_id: (median, low, high)} in ns, from each benchmark's latest run."""
    found = {}
    for folder, _, files in os.walk(root):
        if os.path.basename(folder) != "new" or "benchmark.json" not in files:
            continue
        with open(os.path.join(folder, "benchmark.json")) as f:
            full_id = json.load(f)["full_id"]
        with open(os.path.join(folder, "estimates.json")) as f:
            median = json.load(f)["median"]
        interval = median["confidence_interval"]
        found[full_id] = (
            median["point_estimate"],
            interval["lower_bound"],
            interval["upper_bound"],
        )
    return found


def duration(ns):
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("us", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


def machine():
    model, mhz = "unknown CPU", None
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                if key.strip() == "model name" and model == "unknown CPU":
                    model = value.strip()
                elif key.strip() == "cpu MHz" and mhz is None:
                    mhz = float(value)
    except (OSError, ValueError):
        pass
    if mhz:
        model += f" at {mhz / 1000:.1f} GHz"
    try:
        rustc = subprocess.run(
            ["rustc", "-V"], capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        rustc = "rustc (unknown version)"
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, {rustc}"


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "target/criterion"
    found = estimates(root)
    if not found:
        sys.exit(f"no criterion results under {root}: run `cargo bench` first")
    print(f"Machine: {machine()}.\n")
    print("| benchmark | median | 95 % interval |")
    print("| --- | ---: | ---: |")
    for full_id in sorted(found):
        median, low, high = found[full_id]
        print(f"| `{full_id}` | {duration(median)} | {duration(low)} to {duration(high)} |")
    ratios = [
        ("runner without a trace / bare_loop", "scenario/no-trace", "scenario/bare_loop", 1.2),
        ("runner with the MCAP trace / without", "scenario/mcap", "scenario/no-trace", 1.5),
        ("runner with the CSV trace / without", "scenario/csv", "scenario/no-trace", None),
    ]
    print("\n| ratio | measured | target |")
    print("| --- | ---: | ---: |")
    for name, a, b, target in ratios:
        if a in found and b in found:
            value = found[a][0] / found[b][0]
            print(f"| {name} | {value:.2f} | {target if target else '-'} |")
    step = "controller/ismc-nn/f64/3-nodes/paper"
    if step in found:
        print(f"| ISMC-NN step, f64, 3 nodes (ns) | {found[step][0]:.1f} | 20 |")


if __name__ == "__main__":
    main()
