#!/usr/bin/python3
"""The oracles of tests/hil/hil_realtime.py (check_e_tf, check_misses) on
ftsmc-sim's own trajectory (delay 1, wire, the bus tuning: what a real-time
run that lost no cycle gives) and on mutants of it:
  - e(tf) of the wrong sign, and e(tf) = 0, near tf: check_e_tf fails;
    the unmodified trajectory, and one with a lost cycle 10 ms before tf
    (the row judged is then the first 30 ms after it), pass;
  - deadline-miss counters: a summary whose counts match the rows removed
    from the trajectory passes; missed ticks not counted, incomplete cycles
    counted twice, late cycles not counted (p50 above the deadline) and
    late cycles counted where p99 is below it each fail.
usage: realtime_oracle_test.py SOURCE_DIR FTSMC_SIM"""
import csv
import os
import subprocess
import sys
import tempfile

src, sim = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(src, "tests", "hil"))
import hil_common as h  # noqa: E402
import hil_realtime as rt  # noqa: E402

kRate = 1000
failures = []


def trajectory(d, delay):
    path = os.path.join(d, f"sim{delay}.csv")
    subprocess.run([sim, "--delay-samples", str(delay), "--wire", "--duration", "10", *h.bus_tuning(os.path.dirname(os.path.dirname(sim))),
                    "--csv", path], check=True, capture_output=True)
    with open(path) as f:
        return list(csv.DictReader(f))


def expect(what, passes, fn):
    try:
        fn()
        ok, why = passes, "passed"
    except h.Fail as e:
        ok, why = not passes, f"failed: {e}"
    print(f"{'ok  ' if ok else 'FAIL'} {what}: {why}")
    if not ok:
        failures.append(what)


def mutate_e(rows, f):
    """rows with e = q - qd replaced by f(e) within 100 ms of tf."""
    out = []
    for r in rows:
        r = dict(r)
        if abs(float(r["t"]) - 5.0) <= 0.1:
            for j in ("1", "2"):
                qd = float(r["qd" + j])
                r["q" + j] = repr(qd + f(float(r["q" + j]) - qd))
        out.append(r)
    return out


def summary(rows, planned, missed, incomplete, late, lat, true_incomplete=80):
    """A controller summary for rows; the SYNCs sent are the true count
    (every completed cycle and the true_incomplete ones), whatever the
    incomplete counter says."""
    done = len(rows)
    return {"cycles_planned": planned, "cycles_done": done, "syncs_sent": done + true_incomplete,
            "incomplete_cycles": incomplete, "missed_ticks": missed, "late_cycles": late,
            "deadline_misses": late + incomplete + missed, "deadline_us": 1000, "latency_us": dict(lat, n=done)}


with tempfile.TemporaryDirectory() as d:
    ref = trajectory(d, 1)
    delayed = [trajectory(d, 2), trajectory(d, 3)]
    e_tf = lambda rows: rt.check_e_tf(rows, ref, delayed, kRate)  # noqa: E731
    expect("ftsmc-sim's own trajectory passes", True, lambda: e_tf(ref))
    expect("e(tf) of the wrong sign fails", False, lambda: e_tf(mutate_e(ref, lambda e: -e)))
    expect("e(tf) = 0 fails", False, lambda: e_tf(mutate_e(ref, lambda e: 0.0)))
    expect("e(tf) at half its value fails", False, lambda: e_tf(mutate_e(ref, lambda e: 0.5 * e)))
    expect("e(tf) 10 % off passes (jitter-sized errors are inside the tolerance)", True,
           lambda: e_tf(mutate_e(ref, lambda e: 1.1 * e)))
    gap = [r for r in ref if not 4988 <= rt.cycle_index(r, kRate) <= 4990]
    expect("a lost cycle 10 ms before tf passes (judged after the ring window)", True, lambda: e_tf(gap))
    lost_all = [r for r in ref if not 4960 <= rt.cycle_index(r, kRate) <= 5040 or rt.cycle_index(r, kRate) % 20]
    expect("lost cycles every 20 ms around tf: not judged, fails", False, lambda: e_tf(lost_all))

    # 200 cycles removed from the CSV: 120 missed ticks, 80 incomplete.
    kept = [r for r in ref if not 3000 <= rt.cycle_index(r, kRate) < 3200]
    planned = len(ref)
    lat_late = {"p50": 1200, "p90": 3000, "p99": 9000, "p999": 20000, "max": 30000}
    lat_ok = {"p50": 300, "p90": 500, "p99": 900, "p999": 2000, "max": 3000}
    n = len(kept)
    expect("counters matching the CSV pass (p50 late)", True,
           lambda: rt.check_misses(summary(kept, planned, 120, 80, int(0.6 * n), lat_late), kept, kRate))
    expect("counters matching the CSV pass (p99 in time)", True,
           lambda: rt.check_misses(summary(kept, planned, 120, 80, int(0.005 * n), lat_ok), kept, kRate))
    expect("missed ticks not counted fails", False,
           lambda: rt.check_misses(summary(kept, planned, 0, 80, int(0.6 * n), lat_late), kept, kRate))
    expect("incomplete cycles counted twice fails", False,
           lambda: rt.check_misses(summary(kept, planned, 120, 160, int(0.6 * n), lat_late), kept, kRate))
    expect("missed ticks counted for cycles the CSV holds fails", False,
           lambda: rt.check_misses(summary(kept, planned, 300, 80, int(0.6 * n), lat_late), kept, kRate))
    expect("late cycles not counted (p50 above the deadline) fails", False,
           lambda: rt.check_misses(summary(kept, planned, 120, 80, 0, lat_late), kept, kRate))
    expect("late cycles counted where p99 is in time fails", False,
           lambda: rt.check_misses(summary(kept, planned, 120, 80, int(0.05 * n), lat_ok), kept, kRate))
    bad_sum = summary(kept, planned, 120, 80, int(0.6 * n), lat_late)
    bad_sum["deadline_misses"] += 1
    expect("deadline_misses not the sum fails", False, lambda: rt.check_misses(bad_sum, kept, kRate))

if failures:
    print(f"{len(failures)} case(s) failed: {failures}")
    sys.exit(1)
print("all cases passed")
