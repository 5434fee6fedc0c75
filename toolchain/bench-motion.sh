#!/bin/sh
# Instructions of the motion core on Cortex-M4F under QEMU (mps2-an386): the
# supervisor's step plus the reference sample per cycle while holding,
# checking a move (8 samples per cycle), moving and following waypoints, and
# the admission check per sample. A figure, not a test (docs/motion.md).
# SysTick under -icount shift=3: 8 ns per instruction, 40 ns per tick, so
# 5 instructions per tick (the two SysTick reads included, a few instructions).
# Usage: toolchain/bench-motion.sh [build/cortex-m4f]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build/cortex-m4f}
elf=$build/toolchain/ftsmc-mcu-motion-bench.elf
[ -f "$elf" ] || cmake --build "$build" --target ftsmc-mcu-motion-bench >/dev/null
out=$(qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none \
  -semihosting-config enable=on,target=native -icount shift=3,sleep=off -kernel "$elf" 2>&1)
printf '%s\n' "$out" | /usr/bin/python3 -c '
import sys
name, rows, stats = None, [], {}
for l in sys.stdin:
    l = l.rstrip()
    if l.endswith(":"):
        name = l[:-1]; stats[name] = {}; rows.append(name)
    elif "=" in l:
        k, v = l.strip().split("=")
        if name and l.startswith("  "): stats[name][k] = int(v)
        else: print("%s: %d instructions" % (k.replace("_ticks", ""), 5 * int(v)))
print("%-18s %6s %8s %8s %8s" % ("instructions", "n", "min", "mean", "max"))
for r in rows:
    s = stats[r]
    print("%-18s %6d %8d %8d %8d" % (r, s["n"], 5 * s["min_ticks"], round(5 * s["sum_ticks"] / s["n"]), 5 * s["max_ticks"]))
s = stats["admission_sample"]
print("admission check in total: %d instructions over %d samples" % (5 * s["sum_ticks"], s["n"]))
'
