#!/usr/bin/python3
"""Real time at 1 kHz for 10 s with the bus tuning. The run must end without
a fault (exit 0: a latched fault, exit 3, fails), and it must track the way
ftsmc-sim predicts for the same law with one sample of delay and wire units,
within bounds stated below; every commanded torque is finite and within the
limit; the summary's counters add up (latency percentiles ordered,
deadline misses = late + incomplete cycles + missed ticks).
usage: hil_realtime.py BIN_DIR OUT_DIR"""
import csv
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h

kRateHz = 1000
BUS_TUNING = ["--v", "19.5", "--ntsmc-layer", "bumpless", "--eps", "0.01", "--layer-dt", "0.004"]
# Bounds against ftsmc-sim (delay 1, wire). Measured in the guest: e(tf)
# within 4e-5 rad of the prediction, max |e| after tf 1.1e-2 vs 1.08e-2 rad,
# max |u| 22.0 vs 21.9 N m. In real time the guest loses and merges cycles
# (each held torque is one more sample of delay), so the bounds are wider
# than those figures but far below what a broken loop gives (the paper's
# v = 5 leaves the surface: |e| > 1 rad; a loop without feedback: law fault).
kETfTol = 5e-3           # rad, per joint
kEAfterTfFactor = 3.0    # x ftsmc-sim's max |e| after tf
kUMaxExtraNm = 10.0      # N m above ftsmc-sim's max |u| ...
# ... on at most kUOverFraction of the judged cycles, and never above
# kUMaxFactor x ftsmc-sim's max |u| on any cycle.
kUOverFraction = 0.01
kUMaxFactor = 3.0
# A judged cycle is one that the comparison with ftsmc-sim (delay 1) holds
# for: no cycle lost (a gap of more than 1.5 periods between CSV rows: an
# incomplete cycle, whose torque the drives held, or a missed tick) in the
# kRingWindowS before it. A guest stall of 5-19 ms leaves the drives holding
# one torque; the extra delay excites the boundary layer and the loop rings
# (period about 7 ms) and decays. Measured under host load (two busy loops
# on the 2 cores, 4 runs of 6,600-7,750 cycles with 685-1,214 lost-cycle
# gaps): 6-74 cycles above ftsmc-sim's max + 10 N m (up to 1.1 %, and 1.45 %
# in one CI run), all but 0-1 of them within 30 ms after a lost cycle, the
# last 23 ms after it. So the 1 % bound applies to the cycles the stalls did
# not touch: a loop that chatters, or rings on without decaying, exceeds on
# those too; the stall windows are bounded by the max-factor check alone.
kRingWindowS = 0.03
# At least this fraction of the planned cycles must be judged (measured
# 0.09-0.89: the lower end with both host cores busy), or the guest was too
# starved for the check to say anything: the test fails and says so.
kMinJudgedFraction = 0.05
# Of the planned cycles (measured 0.56-0.97 in the guest). Below it the guest
# was too starved (other VMs on the 2 cores: 0.22 seen at load average 8)
# for a real-time run to say anything about tracking: the test fails and
# says so rather than judge the loop.
kMinCompletedFraction = 0.5


def torque_excursions(rows, period_s, limit_Nm, bound_Nm):
    """(judged, over, over_all, lost): the rows judged (none lost in the
    kRingWindowS before), how many of those have max |u| above bound_Nm, how
    many rows in all do, and the number of gaps with lost cycles. Checks
    every torque for finiteness and the limit on the way."""
    judged = over = over_all = lost = 0
    last_t = last_loss_t = None
    for row in rows:
        t = float(row["t"])
        u = [float(row["u1"]), float(row["u2"])]
        for k, x in zip(("u1", "u2"), u):
            h.check(math.isfinite(x) and abs(x) <= limit_Nm, f"t={row['t']}: {k} = {x}")
        if last_t is not None and t - last_t > 1.5 * period_s:
            lost += 1
            last_loss_t = t
        last_t = t
        high = max(abs(u[0]), abs(u[1])) > bound_Nm
        over_all += high
        if last_loss_t is None or t - last_loss_t > kRingWindowS:
            judged += 1
            over += high
    return judged, over, over_all, lost


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    # TCG margins: the guest stalls for tens (under load hundreds) of ms, so
    # the drives' SYNC/RPDO watchdogs and the controller's miss limit and
    # heartbeat timeout are wide; this test is about tracking, the fault
    # matrix (label fault) about the timeouts.
    # Both on one vCPU under SCHED_FIFO (hil_common.pinned_fifo): what a
    # real-time run in the VM needs to keep most of its 1 kHz periods.
    pin = h.pinned_fifo()
    drive = h.Proc("rt-drive", [*pin, drive_bin, "--iface", ifname, "--sync-timeout-periods", "3000",
                                "--watchdog-ms", "3000", "--max-runtime", "120"], out)
    js, cs = f"{out}/realtime.json", f"{out}/realtime.csv"
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start")
        ctrl = h.Proc("rt-controller", [*pin, ctrl_bin, "--iface", ifname, "--rate-hz", str(kRateHz),
                                        "--duration", "10", "--miss-limit", "200",
                                        "--hb-timeout-ms", "3000", "--sdo-timeout-ms", "3000",
                                        "--summary-json", js, *BUS_TUNING, "--csv", cs], out)
        rc = ctrl.wait(120)
    finally:
        drive.stop()
    print(ctrl.text()[-1500:])
    h.check(rc == 0, f"controller exit {rc} (3 = a latched fault)")
    s = h.read_json(js)
    h.check(s["fault"]["name"] == "none", f"fault {s['fault']}")
    lat = s["latency_us"]
    h.check(lat["n"] == s["cycles_done"], "latency samples != completed cycles")
    h.check(lat["p50"] <= lat["p90"] <= lat["p99"] <= lat["p999"] <= lat["max"],
            f"latency percentiles out of order: {lat}")
    h.check(s["deadline_misses"] == s["late_cycles"] + s["incomplete_cycles"] + s["missed_ticks"],
            "deadline_misses is not late + incomplete + missed ticks")
    planned = s["cycles_planned"]
    h.check(s["cycles_done"] <= planned, "more cycles than planned")
    h.check(kMinCompletedFraction * planned <= s["cycles_done"],
            f"only {s['cycles_done']} of {planned} cycles completed (missed ticks "
            f"{s['missed_ticks']}): the guest is too slow for a real-time check, not judged")

    sim_js = f"{out}/realtime-sim.json"
    subprocess.run([f"{bin_dir}/sim/ftsmc-sim", "--delay-samples", "1", "--wire", "--duration", "10",
                    *BUS_TUNING, "--summary-json", sim_js], check=True, capture_output=True)
    p = h.read_json(sim_js)
    # e(tf) from the CSV row nearest tf = 5 s (the summary's e_tf needs the
    # cycle at exactly tf, which a real-time run may have lost).
    with open(cs) as f:
        near = min(csv.DictReader(f), key=lambda row: abs(float(row["t"]) - 5.0))
    h.check(abs(float(near["t"]) - 5.0) <= 0.005, f"no completed cycle within 5 ms of tf: {near['t']}")
    e_tf = [float(near["q1"]) - float(near["qd1"]), float(near["q2"]) - float(near["qd2"])]
    for j in (0, 1):
        h.check(abs(e_tf[j] - p["e_tf"][j]) <= kETfTol,
                f"e(t={near['t']})[{j}] {e_tf[j]:.3e} vs ftsmc-sim e(tf) {p['e_tf'][j]:.3e} (tol {kETfTol})")
    s["e_tf"] = e_tf
    h.check(s["max_abs_e_after_tf"] <= kEAfterTfFactor * p["max_abs_e_after_tf"],
            f"max |e| after tf {s['max_abs_e_after_tf']:.3e} vs ftsmc-sim {p['max_abs_e_after_tf']:.3e}")
    h.check(s["max_abs_u"] <= kUMaxFactor * p["max_abs_u"],
            f"max |u| {s['max_abs_u']:.2f} vs ftsmc-sim {p['max_abs_u']:.2f} N m (x{kUMaxFactor})")
    lim = s["torque_limit_Nm"]
    bound = p["max_abs_u"] + kUMaxExtraNm
    with open(cs) as f:
        rows = list(csv.DictReader(f))
    judged, over, over_all, lost = torque_excursions(rows, 1.0 / kRateHz, lim, bound)
    print(f"cycles with |u| above ftsmc-sim's max + {kUMaxExtraNm} N m: {over} of {judged} judged "
          f"({over_all} of {len(rows)} in all; {lost} gaps with lost cycles)")
    h.check(judged >= kMinJudgedFraction * planned,
            f"only {judged} of {planned} cycles judged ({lost} gaps with lost cycles): the guest is too "
            f"slow for a real-time check, not judged")
    h.check(over <= kUOverFraction * judged,
            f"{over} of {judged} judged cycles with |u| above ftsmc-sim's max {p['max_abs_u']:.2f} + "
            f"{kUMaxExtraNm} N m (at most {kUOverFraction:.0%}; {over_all} of {len(rows)} in all)")
    h.check(len(rows) == s["cycles_done"], f"CSV rows {len(rows)} != cycles {s['cycles_done']}")
    print(f"tracking over the real-time bus: e(tf) {s['e_tf']} (ftsmc-sim {p['e_tf']}), max |e| after tf "
          f"{s['max_abs_e_after_tf']:.3e} ({p['max_abs_e_after_tf']:.3e}), max |u| {s['max_abs_u']:.1f} "
          f"({p['max_abs_u']:.1f}) N m, step at tf {s['u_jump_at_tf']:.3f} N m, max du/sample "
          f"{s['max_du_elsewhere']:.2f} N m")
    print(f"real time 1 kHz: {s['cycles_done']} of {planned} cycles, latency us p50 {lat['p50']} p90 "
          f"{lat['p90']} p99 {lat['p99']} p99.9 {lat['p999']} max {lat['max']}, deadline misses "
          f"{s['deadline_misses']} (late {s['late_cycles']}, incomplete {s['incomplete_cycles']}, "
          f"missed ticks {s['missed_ticks']}), replaced feedback {s['replaced_feedback']}")


h.run_main(main)
