#!/bin/sh
# Instructions per control step on Cortex-M4F under QEMU (mps2-an386), per
# phase. A figure, not a pass/fail test (docs/mcu.md, "Instructions per
# step"). Usage: toolchain/bench-insns.sh [build/cortex-m4f]
#  1. exact counts of one synthetic call per phase: QEMU exec trace with
#     -singlestep, instructions between marker functions
#  2. min/mean/max per phase over the full 10 s closed-loop run: SysTick
#     under -icount (deterministic instruction clock), checked against 1.
#  3. the whole firmware per control cycle: the control-task image
#     (ControlTask + CANopen + law on SysTick) over its 10 s run, per phase,
#     min/mean/max (the mean's budget is enforced by ctest -L mcu).
# Besides the tables, one line per phase for scripts:
#   step <phase> <instructions>                         (1., net of the bracket)
#   step_closed_loop <phase> <steps> <min> <mean> <max> (2.)
#   cycle <phase> <mean instructions per whole cycle>   (3.)
# with <phase> one of tvsmc_alpha (t <= T), tvsmc (T < t <= tf), ntsmc (t > tf),
# and in 1. "step_dc <phase>_dc<N> <instructions>" with delay compensation for N = 1, 2
# ("prediction_cost <phase>_dc<N> <instructions>": compensated minus uncompensated),
# in 2. "step_closed_loop <phase>_dc1 ..." for the closed loop with one period of
# delay, compensated, e.g. `toolchain/bench-insns.sh | awk '$1 == "step" {print $2, $3}'`.
# The budget (toolchain/budgets.txt step_insns_max, every phase, compensated or not)
# is enforced by `ctest -L mcu` (mcu.step_trace, mcu.step_insns_closed_loop), not here.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build/cortex-m4f}
[ -f "$build/toolchain/ftsmc-mcu-bench.elf" ] || cmake --workflow --preset cortex-m4f >/dev/null
py=/usr/bin/python3
checks=$here/../tests/mcu/mcu_checks.py
echo "== 1. exec trace, one call per phase =="
$py "$checks" --mcu-build "$build" trace --image "$build/toolchain/ftsmc-mcu-bench-trace.elf"
echo
echo "== 2. closed loop, every step (SysTick + -icount) =="
$py "$checks" --mcu-build "$build" bench --image "$build/toolchain/ftsmc-mcu-bench.elf"
echo
echo "== 3. the whole firmware per control cycle (control-task image, SysTick + -icount) =="
echo "(SYNC sent; both TPDO1 decoded and checked; law step; both RPDO1 encoded; heartbeats when due)"
$py "$checks" --mcu-build "$build" cycles --image "$build/toolchain/ftsmc-mcu-task-image.elf"
