#!/usr/bin/python3
"""Real time at 1 kHz for 10 s with the bus tuning. The run must end without
a fault (exit 0: a latched fault, exit 3, fails), and it must track the way
ftsmc-sim predicts for the same law with one sample of delay and wire units,
within bounds stated below; every commanded torque is finite and within the
limit; the summary's counters add up (latency percentiles ordered,
deadline misses = late + incomplete cycles + missed ticks) and agree with
the CSV and the latency percentiles from both sides (check_misses).
usage: hil_realtime.py BIN_DIR OUT_DIR
The check functions take plain rows and summaries, so that
tests/unit/realtime_oracle_test.py runs them on ftsmc-sim's own output and
on mutants of it (e(tf) zero or of the wrong sign, misses not counted)."""
import csv
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h

kRateHz = 1000
# Bounds against ftsmc-sim (delay 1, wire). Measured in the guest: e(tf)
# within 4e-5 rad of the prediction, max |e| after tf 1.1e-2 vs 1.08e-2 rad,
# max |u| 22.0 vs 21.9 N m. In real time the guest loses and merges cycles
# (each held torque is one more sample of delay), so the bounds are wider
# than those figures but far below what a broken loop gives (the paper's
# v = 5 leaves the surface: |e| > 1 rad; a loop without feedback: law fault).
#
# e(tf): the boundary layer's equilibrium (-1.56e-3, 2.37e-3 rad), which the
# loop reaches whatever the delay: ftsmc-sim with 0-5 samples of delay
# moves it by at most 1.1e-5 rad (0.7 % of joint 1's). A real-time run adds
# what a constant delay does not model: the drive integrates the wall time
# between SYNCs (jitter of the sample instants: the 4e-5 rad, 2.6 %,
# measured above) and a stall holds a torque for several periods, whose
# ringing decays within kRingWindowS. So e is judged at the row nearest tf
# that no lost cycle preceded within kRingWindowS, against ftsmc-sim's e at
# that same sample (no offset term), with a tolerance of kETfRelTol x
# ftsmc-sim's |e| per joint: 10x the jitter figure, and below the 100 % an
# e(tf) of 0 is off and the 200 % one of the wrong sign is off. The test
# checks its premise at run time: ftsmc-sim with 2 and 3 samples of delay
# (one and two held torques more) stays within a tenth of the tolerance.
kETfRelTol = 0.25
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
# At least this fraction of the planned cycles must be judged, or the guest
# was too starved for the check to say anything: the test fails and says
# so. Measured: 0.48-0.89 in the clean-clone runs (the README's conditions),
# 0.09 with both host cores busy. A judged cycle needs kRingWindowS = 30
# periods without a lost cycle before it; each stall costs its own cycles
# and the 30 after them, so 0.4 admits, in 10,001 periods, about 190 stalls
# spread out (as in the 0.48 run) and fails a guest stalled every 50 ms or
# worse, where ringing overlaps and the tracking bounds say nothing.
kMinJudgedFraction = 0.4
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


def cycle_index(row, rate_hz):
    return int(round(float(row["t"]) * rate_hz))


def lost_before(rows, rate_hz):
    """Per row: True when a cycle was lost (a gap of more than 1.5 periods
    between CSV rows) within kRingWindowS before it or at it."""
    flags, last_t, last_loss_t = [], None, None
    for row in rows:
        t = float(row["t"])
        if last_t is not None and t - last_t > 1.5 / rate_hz:
            last_loss_t = t
        last_t = t
        flags.append(last_loss_t is not None and t - last_loss_t <= kRingWindowS)
    return flags


def check_e_tf(rows, sim_rows, delayed_sim_rows, rate_hz, tf_s=5.0):
    """e at the row nearest tf that no lost cycle preceded within
    kRingWindowS, against ftsmc-sim's e at the same sample; returns
    (t, e, e_pred). delayed_sim_rows: ftsmc-sim's rows with more delay, for
    the premise check."""
    lost = lost_before(rows, rate_hz)
    cand = [r for r, l in zip(rows, lost) if not l and abs(float(r["t"]) - tf_s) <= kRingWindowS]
    h.check(cand, f"no judged cycle within {kRingWindowS * 1e3:.0f} ms of tf (each was lost or within "
            f"{kRingWindowS * 1e3:.0f} ms after a lost one): the guest is too slow here, e(tf) not judged")
    near = min(cand, key=lambda r: abs(float(r["t"]) - tf_s))
    k = cycle_index(near, rate_hz)
    e = [float(near["q1"]) - float(near["qd1"]), float(near["q2"]) - float(near["qd2"])]

    def e_at(rs):
        h.check(k < len(rs) and cycle_index(rs[k], rate_hz) == k, f"ftsmc-sim has no sample {k}")
        return [float(rs[k]["q1"]) - float(rs[k]["qd1"]), float(rs[k]["q2"]) - float(rs[k]["qd2"])]
    pred = e_at(sim_rows)
    for j in (0, 1):
        tol = kETfRelTol * abs(pred[j])
        h.check(tol > 0.0, f"ftsmc-sim's e[{j}] at t={near['t']} is 0: no relative tolerance")
        for d in delayed_sim_rows:
            moved = abs(e_at(d)[j] - pred[j])
            h.check(moved <= 0.1 * tol, f"premise: more delay moves ftsmc-sim's e[{j}] by {moved:.2e} rad, "
                    f"more than a tenth of the tolerance {tol:.2e}")
        h.check(abs(e[j] - pred[j]) <= tol,
                f"e(t={near['t']})[{j}] {e[j]:.4e} vs ftsmc-sim {pred[j]:.4e} at that sample "
                f"(tolerance {kETfRelTol:.0%} of it: {tol:.2e} rad)")
    return float(near["t"]), e, pred


kPercentiles = (("p50", 0.5), ("p90", 0.9), ("p99", 0.99), ("p999", 0.999))


def check_misses(s, rows, rate_hz):
    """The deadline-miss counters against the CSV and the latency
    percentiles, from both sides. Each SYNC opens one cycle, which completes
    (a CSV row) or ends incomplete: syncs_sent = cycles_done + incomplete,
    exactly. Each planned cycle missing from the CSV had no SYNC (a missed
    tick) or an incomplete cycle: missed + incomplete >= the missing count;
    and neither counts a cycle the CSV holds: each alone <= it. A late cycle
    is a completed one whose RPDOs left more than deadline_us after its SYNC,
    which is what the latency samples measure: where a percentile p_q is
    above the deadline, at least the (1 - q) share of the n samples are
    late; where it is at or below, at most that share is (+-1 sample for the
    percentile's rank)."""
    planned, done = s["cycles_planned"], s["cycles_done"]
    h.check(s["syncs_sent"] == done + s["incomplete_cycles"],
            f"SYNCs sent {s['syncs_sent']} != cycles done {done} + incomplete {s['incomplete_cycles']}")
    ks = [cycle_index(r, rate_hz) for r in rows]
    h.check(all(b > a for a, b in zip(ks, ks[1:])) and (not ks or 0 <= ks[0] and ks[-1] < planned),
            "CSV cycles not increasing within the planned run")
    missing = planned - len(ks)
    mi, inc = s["missed_ticks"], s["incomplete_cycles"]
    h.check(mi + inc >= missing, f"{missing} planned cycles missing from the CSV, but only {mi} missed "
            f"ticks + {inc} incomplete cycles counted")
    h.check(mi <= missing and inc <= missing,
            f"missed ticks {mi} / incomplete cycles {inc} count more than the {missing} missing cycles")
    lat, late, n = s["latency_us"], s["late_cycles"], s["latency_us"]["n"]
    h.check(0 <= late <= done, f"late cycles {late} of {done} done")
    for key, q in kPercentiles:
        share = (1.0 - q) * n
        if lat[key] > s["deadline_us"]:
            h.check(late >= share - 1, f"{key} {lat[key]} us > deadline {s['deadline_us']} us but only "
                    f"{late} of {n} cycles late (at least {share:.0f})")
        else:
            h.check(late <= share + 1, f"{key} {lat[key]} us <= deadline {s['deadline_us']} us but {late} "
                    f"of {n} cycles late (at most {share:.0f})")
    h.check(s["deadline_misses"] == late + inc + mi,
            "deadline_misses is not late + incomplete + missed ticks")


def run_sim(bin_dir, out, name, delay, duration="10"):
    js, cs = f"{out}/{name}.json", f"{out}/{name}.csv"
    subprocess.run([f"{bin_dir}/sim/ftsmc-sim", "--delay-samples", str(delay), "--wire", "--duration",
                    duration, *h.bus_tuning(bin_dir), "--summary-json", js, "--csv", cs], check=True,
                   capture_output=True)
    with open(cs) as f:
        return h.read_json(js), list(csv.DictReader(f))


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
                                        "--summary-json", js, *h.bus_tuning(bin_dir), "--csv", cs], out)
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
    planned = s["cycles_planned"]
    h.check(s["cycles_done"] <= planned, "more cycles than planned")
    h.check(kMinCompletedFraction * planned <= s["cycles_done"],
            f"only {s['cycles_done']} of {planned} cycles completed (missed ticks "
            f"{s['missed_ticks']}): the guest is too slow for a real-time check, not judged")

    p, sim_rows = run_sim(bin_dir, out, "realtime-sim", 1)
    delayed = [run_sim(bin_dir, out, f"realtime-sim-delay{d}", d)[1] for d in (2, 3)]
    with open(cs) as f:
        rows = list(csv.DictReader(f))
    h.check(len(rows) == s["cycles_done"], f"CSV rows {len(rows)} != cycles {s['cycles_done']}")
    check_misses(s, rows, kRateHz)
    # e(tf) from the judged row nearest tf = 5 s (the summary's e_tf needs
    # the cycle at exactly tf, which a real-time run may have lost).
    t_e, e_tf, e_pred = check_e_tf(rows, sim_rows, delayed, kRateHz)
    s["e_tf"] = e_tf
    h.check(s["max_abs_e_after_tf"] <= kEAfterTfFactor * p["max_abs_e_after_tf"],
            f"max |e| after tf {s['max_abs_e_after_tf']:.3e} vs ftsmc-sim {p['max_abs_e_after_tf']:.3e}")
    h.check(s["max_abs_u"] <= kUMaxFactor * p["max_abs_u"],
            f"max |u| {s['max_abs_u']:.2f} vs ftsmc-sim {p['max_abs_u']:.2f} N m (x{kUMaxFactor})")
    lim = s["torque_limit_Nm"]
    bound = p["max_abs_u"] + kUMaxExtraNm
    judged, over, over_all, lost = torque_excursions(rows, 1.0 / kRateHz, lim, bound)
    print(f"cycles with |u| above ftsmc-sim's max + {kUMaxExtraNm} N m: {over} of {judged} judged "
          f"({over_all} of {len(rows)} in all; {lost} gaps with lost cycles)")
    h.check(judged >= kMinJudgedFraction * planned,
            f"only {judged} of {planned} cycles judged ({lost} gaps with lost cycles): the guest is too "
            f"slow for a real-time check, not judged")
    h.check(over <= kUOverFraction * judged,
            f"{over} of {judged} judged cycles with |u| above ftsmc-sim's max {p['max_abs_u']:.2f} + "
            f"{kUMaxExtraNm} N m (at most {kUOverFraction:.0%}; {over_all} of {len(rows)} in all)")
    print(f"tracking over the real-time bus: e(t={t_e}) {s['e_tf']} (ftsmc-sim {e_pred}), max |e| after tf "
          f"{s['max_abs_e_after_tf']:.3e} ({p['max_abs_e_after_tf']:.3e}), max |u| {s['max_abs_u']:.1f} "
          f"({p['max_abs_u']:.1f}) N m, step at tf {s['u_jump_at_tf']:.3f} N m, max du/sample "
          f"{s['max_du_elsewhere']:.2f} N m")
    print(f"real time 1 kHz: {s['cycles_done']} of {planned} cycles, latency us p50 {lat['p50']} p90 "
          f"{lat['p90']} p99 {lat['p99']} p99.9 {lat['p999']} max {lat['max']}, deadline misses "
          f"{s['deadline_misses']} (late {s['late_cycles']}, incomplete {s['incomplete_cycles']}, "
          f"missed ticks {s['missed_ticks']}), replaced feedback {s['replaced_feedback']}")


if __name__ == "__main__":
    h.run_main(main)
