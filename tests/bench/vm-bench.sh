#!/usr/bin/env bash
# The rig's figures on a real SocketCAN vcan (inside the VM of
# host_sim/scripts/vcan-run on these machines): lockstep cycles/s with
# --csv and --summary-json on, syscalls per cycle, real-time latency and
# deadline misses, peak RSS, per-cycle costs of the plant and the CSV row
# under the emulator. One boot runs all of it (tests/bench/run-bench).
#
# usage: vm-bench.sh BUILD_DIR OUT_JSON [--smoke]
#   --smoke  a few hundred cycles of each (HilBenchRigSmoke: the script
#            cannot rot); the figures then mean nothing.
# Configurations, interleaved run by run so that load changes hit all:
#   unbatched    --no-batch on both, --no-speculate on the drive sim: one
#                syscall per frame, the plant integrated at the SYNC (before
#                both)
#   batched_nospec  recvmmsg/sendmmsg (hal/socketcan), the plant integrated
#                at the SYNC (--no-speculate: before the speculation)
#   batched      the tools as shipped: batched, and the drive sim integrates
#                the next period while the controller computes
#                (DriveSim::speculate)
#   spin         as shipped plus --spin-us $SPIN_US on both: each side
#                busy-polls its socket before it sleeps, so a frame does not
#                have to wake a halted vCPU (costs a busy vCPU per side while
#                waiting; docs/hil.md)
#   spin_ctrl    as shipped plus --spin-us $SPIN_US on the controller only:
#                the drive sim is mostly still integrating when the
#                controller's frames come, so one spinning side saves most of
#                the wake-ups at half the cost
#   pinned_fifo  as shipped, both on CPU 0 under SCHED_FIFO 10: each wake-up
#                is a switch on the same vCPU, not an IPI to another host
#                thread
set -uo pipefail
build=$1 out=$2 smoke=${3:-}
if [ -z "${FTSMC_CAN_IFACE:-}" ]; then
  echo "vm-bench: FTSMC_CAN_IFACE is not set: run under host_sim/scripts/vcan-run" >&2
  exit 77
fi
bin=$build/host_sim
D=$bin/drive_sim/ftsmc-drive-sim
C=$bin/controller/ftsmc-controller
work=$(dirname "$out")/vm-bench-runs
rm -rf "$work"; mkdir -p "$work"
runs=$work/runs.jsonl
: > "$runs"
LAW=(--v 19.5 --ntsmc-layer bumpless --eps 0.01 --layer-dt 0.004)
SPIN_US=${FTSMC_BENCH_SPIN_US:-1000}
if [ "$smoke" = --smoke ]; then
  ls_dur=0.2 ls_runs=1 st_dur=0.1 rt_dur=0.3 mb_time=0.01
else
  ls_dur=2 ls_runs=3 st_dur=0.3 rt_dur=10 mb_time=0.05
fi

# run KIND CONFIG TAG PREFIX_CTRL PREFIX_DRIVE DRIVE_ARGS -- CTRL_ARGS
run() {
  local kind=$1 config=$2 tag=$3 pc=$4 pd=$5; shift 5
  local dargs=()
  while [ "$1" != -- ]; do dargs+=("$1"); shift; done
  shift
  local load
  load=$(cut -d' ' -f1 /proc/loadavg)
  # shellcheck disable=SC2086
  # Watchdogs off or wide: on a loaded host the guest stalls for up to a
  # second at times (measured: 0.9 s), and a tripped watchdog would end the
  # run; the figures here are rates and latencies, the watchdogs have their
  # own HIL test. That includes the real-time drives' SYNC watchdog (5
  # periods = 5 ms by default): in the VM it tripped within 1-91 cycles of
  # every real-time run (EMCY 0x8100, 2026-12-15 19:10).
  $pd /usr/bin/time -o "$work/$tag-drive.time" -f "%M %U %S" "$D" --exit-on-stop --position-limit 1000 \
    --velocity-limit 1000 --max-runtime 200 --watchdog-ms 0 --hb-timeout-ms 0 --sync-timeout-periods 0 "${dargs[@]}" \
    > "$work/$tag-drive.log" 2>&1 &
  local dp=$!
  for _ in $(seq 100); do grep -q "boot-up sent" "$work/$tag-drive.log" 2>/dev/null && break; sleep 0.05; done
  # shellcheck disable=SC2086
  $pc /usr/bin/time -o "$work/$tag-ctrl.time" -f "%M %U %S" "$C" --summary-json "$work/$tag.json" \
    --csv "$work/$tag.csv" --hb-timeout-ms 10000 "${LAW[@]}" "$@" > "$work/$tag-ctrl.log" 2>&1
  local rc=$?
  wait "$dp"
  # One line per run; the JSON is built at the end (one python start:
  # under TCG each costs about a second).
  echo "$tag $kind $config $load $rc" >> "$runs"
  echo "vm-bench: $tag ($kind, $config) exit $rc, $(grep -ho '[0-9]* cycles; latency.*' "$work/$tag-ctrl.log" | cut -c1-90)"
}

echo "vm-bench: $(nproc) vCPUs, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), load $(cat /proc/loadavg)"
"$build/tests/bench/ftsmc-bench" --benchmark_filter='BM_(PlantPeriod|CsvRow|CsvRowSnprintf|StepNtsmc)$' \
  --benchmark_min_time=$mb_time --benchmark_format=json --benchmark_out="$work/micro.json" \
  --benchmark_out_format=json > /dev/null 2> "$work/micro.log" || echo "vm-bench: ftsmc-bench failed"

for i in $(seq "$ls_runs"); do
  LS=(--lockstep --duration "$ls_dur" --feedback-timeout-ms 10000)
  run lockstep batched_nospec "ls-n$i" "" "" --lockstep --no-speculate -- "${LS[@]}"
  run lockstep batched "ls-b$i" "" "" --lockstep -- "${LS[@]}"
  run lockstep spin "ls-s$i" "" "" --lockstep --spin-us "$SPIN_US" -- "${LS[@]}" --spin-us "$SPIN_US"
  run lockstep spin_ctrl "ls-c$i" "" "" --lockstep -- "${LS[@]}" --spin-us "$SPIN_US"
  run lockstep unbatched "ls-u$i" "" "" --lockstep --no-batch --no-speculate -- "${LS[@]}" --no-batch
  run lockstep pinned_fifo "ls-p$i" "taskset -c 0 chrt -f 10" "taskset -c 0 chrt -f 10" --lockstep -- "${LS[@]}"
done

# Syscalls per cycle (strace -c, both processes; strace makes them slow,
# hence the long feedback timeout).
for cfg in batched unbatched; do
  nb=(); [ $cfg = unbatched ] && nb=(--no-batch)
  run strace $cfg "st-$cfg" "strace -f -c -o $work/st-$cfg-ctrl.strace" \
    "strace -f -c -o $work/st-$cfg-drive.strace" --lockstep "${nb[@]}" -- \
    --lockstep --duration "$st_dur" --feedback-timeout-ms 20000 "${nb[@]}"
done

# Real time, 1 kHz; a miss limit of 2 s (the guest stalls for up to a
# second under load) and heartbeat timeouts wide as above, so that a run
# lasts its 10 s.
RT=(--rate-hz 1000 --duration "$rt_dur" --miss-limit 2000)
run realtime unbatched rt-u "" "" --no-batch -- "${RT[@]}" --no-batch
run realtime batched rt-b "" "" -- "${RT[@]}"
run realtime fifo_mlockall rt-f "" "chrt -f 50" -- "${RT[@]}" --sched-fifo 50 --mlockall

/usr/bin/python3 - "$work" "$out" "$SPIN_US" <<'PY'
import json, re, statistics, sys
work, out = sys.argv[1:3]
def record(tag, kind, config, load, rc):
    def t(name):
        try:
            rss, u, s = open(f"{work}/{tag}-{name}.time").read().split()[-3:]
            return int(rss), float(u) + float(s)
        except Exception:
            return None, None
    r = {"kind": kind, "config": config, "tag": tag, "load1": float(load), "rc": int(rc)}
    try:
        d = json.load(open(f"{work}/{tag}.json"))
        r.update(cycles=d["cycles_done"], run_s=d["run_s"], latency_us=d["latency_us"],
                 deadline_misses=d["deadline_misses"], late_cycles=d["late_cycles"],
                 incomplete_cycles=d["incomplete_cycles"], missed_ticks=d["missed_ticks"],
                 sched_fifo_prio=d.get("sched_fifo_prio", 0), mlockall=d.get("mlockall", False),
                 fault=d["fault"]["name"], waits=d.get("waits"), sleeps=d.get("sleeps", d.get("waits")),
                 wakeups_by_frame=d.get("wakeups_by_frame"), spin_us=d.get("spin_us", 0))
    except Exception as e:
        r["error"] = str(e)
    try:
        m = re.search(r"speculated (\d+), redone (\d+)", open(f"{work}/{tag}-drive.log").read())
        if m:
            r["drive_speculated"], r["drive_redone"] = int(m.group(1)), int(m.group(2))
    except OSError:
        pass
    r["ctrl_rss_kB"], r["ctrl_cpu_s"] = t("ctrl")
    r["drive_rss_kB"], r["drive_cpu_s"] = t("drive")
    return r
runs = [record(*l.split()) for l in open(f"{work}/runs.jsonl") if l.strip()]
def strace_counts(path):
    c = {}
    try:
        for line in open(path):
            f = line.split()
            if len(f) >= 5 and f[0][0].isdigit() and f[-1] != "total":
                c[f[-1]] = int(f[3])
    except OSError:
        pass
    return c
res = {"runs": runs, "load1_start": runs[0]["load1"] if runs else None,
       "load1_end": float(open("/proc/loadavg").read().split()[0])}
res["spin_us"] = int(sys.argv[3])
for cfg in ("unbatched", "batched_nospec", "batched", "spin", "spin_ctrl", "pinned_fifo"):
    rs = [r for r in runs if r["kind"] == "lockstep" and r["config"] == cfg and r.get("rc") == 0]
    rates = [r["cycles"] / r["run_s"] for r in rs if r.get("run_s")]
    cpu = [(r["ctrl_cpu_s"] + r["drive_cpu_s"]) / r["cycles"] * 1e6 for r in rs
           if r.get("ctrl_cpu_s") is not None and r.get("drive_cpu_s") is not None and r.get("cycles")]
    res[f"lockstep_{cfg}_cycles_per_s"] = statistics.median(rates) if rates else None
    res[f"lockstep_{cfg}_cycles_per_s_runs"] = [round(x) for x in rates]
    res[f"lockstep_{cfg}_cpu_us_per_cycle"] = statistics.median(cpu) if cpu else None
    wk = [r["sleeps"] / r["cycles"] for r in rs if r.get("sleeps") is not None and r.get("cycles")]
    res[f"lockstep_{cfg}_controller_sleeps_per_cycle"] = statistics.median(wk) if wk else None
    # Plant periods the drive sim took from its speculation, of all it integrated.
    sp = [(r["drive_speculated"], r["drive_redone"]) for r in rs if "drive_speculated" in r]
    res[f"lockstep_{cfg}_drive_speculated_periods"] = [a for a, b in sp]
    res[f"lockstep_{cfg}_drive_redone_periods"] = [b for a, b in sp]
for cfg in ("batched", "unbatched"):
    r = next((r for r in runs if r["kind"] == "strace" and r["config"] == cfg), None)
    n = r.get("cycles") if r else None
    for side in ("ctrl", "drive"):
        c = strace_counts(f"{work}/st-{cfg}-{side}.strace")
        io = {k: v for k, v in c.items() if k in ("read", "write", "ppoll", "recvmmsg", "sendmmsg")}
        res[f"syscalls_per_cycle_{cfg}_{side}"] = (
            {k: round(v / n, 2) for k, v in io.items()} if n else None)
for cfg in ("unbatched", "batched", "fifo_mlockall"):
    r = next((r for r in runs if r["kind"] == "realtime" and r["config"] == cfg), None)
    if not r or "latency_us" not in r:
        res[f"realtime_{cfg}"] = None
        continue
    n = max(r["cycles"], 1)
    periods = round(r["run_s"] * 1000) if r.get("run_s") else n
    res[f"realtime_{cfg}"] = {
        "latency_us": {k: r["latency_us"][k] for k in ("p50", "p99", "p999", "max")},
        "cycles": r["cycles"], "deadline_misses": r["deadline_misses"],
        "deadline_misses_per_10000_cycles": round(r["deadline_misses"] / max(periods, 1) * 1e4),
        "late_cycles": r["late_cycles"], "incomplete_cycles": r["incomplete_cycles"],
        "missed_ticks": r["missed_ticks"], "fault": r["fault"],
        "sched_fifo_prio": r["sched_fifo_prio"], "mlockall": r["mlockall"],
        "ctrl_rss_kB": r["ctrl_rss_kB"], "drive_rss_kB": r["drive_rss_kB"]}
# The per-cycle frame set's worst case on a 1 Mbit/s bus, as the controller
# logs it (canopen::cycle_bits: one source of truth for the page).
for r in runs:
    try:
        m = re.search(r"worst-case bus load: (\d+) bit/cycle", open(f"{work}/{r['tag']}-ctrl.log").read())
    except OSError:
        m = None
    if m:
        res["bus_bits_per_cycle"] = int(m.group(1))
        break
rb = res.get("realtime_batched") or {}
res["peak_rss_ctrl_kB"] = rb.get("ctrl_rss_kB")
res["peak_rss_drive_kB"] = rb.get("drive_rss_kB")
try:
    m = json.load(open(f"{work}/micro.json"))
    res["vm_micro_ns"] = {b["name"]: b["cpu_time"] for b in m["benchmarks"]}
except Exception:
    res["vm_micro_ns"] = None
json.dump(res, open(out, "w"), indent=1)
print(json.dumps({k: v for k, v in res.items() if k != "runs"}, indent=1))
need = ["lockstep_batched_cycles_per_s", "lockstep_unbatched_cycles_per_s",
        "lockstep_batched_nospec_cycles_per_s", "lockstep_spin_cycles_per_s", "lockstep_spin_ctrl_cycles_per_s",
        "lockstep_pinned_fifo_cycles_per_s", "realtime_batched", "peak_rss_ctrl_kB",
        "peak_rss_drive_kB", "syscalls_per_cycle_batched_ctrl", "vm_micro_ns"]
missing = [k for k in need if not res.get(k)]
# A real-time run may end in a fault (feedback_missing after a long guest
# stall): that is a measured outcome, reported with its cycles. A lockstep
# run must finish.
bad = [r["tag"] for r in runs if "error" in r or
       r.get("rc") not in ((0, 3) if r["kind"] == "realtime" else (0,))]
if missing or bad:
    print(f"vm-bench: missing figures {missing}, failed runs {bad}", file=sys.stderr)
    sys.exit(1)
PY
