#!/usr/bin/python3
"""Real time at 1 kHz for 10 s: the summary must report per-cycle latency
(SYNC sent -> both TPDO1 received -> both RPDO1 sent) percentiles and
deadline misses. Misses are expected under TCG and are reported, not
failed on. usage: hil_realtime.py BIN_DIR OUT_DIR"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    # Limits open and a generous miss limit (200 ms): the paper's law under
    # the bus's one-sample delay leaves the drives' default envelope, and the
    # emulated guest stalls for tens of ms at times.
    drive = h.Proc("rt-drive", [f"{bin_dir}/drive_sim/ftsmc-drive-sim", "--iface", ifname,
                                "--position-limit", "1000", "--velocity-limit", "1000",
                                "--max-runtime", "120"], out)
    js = f"{out}/realtime.json"
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start")
        ctrl = h.Proc("rt-controller", [f"{bin_dir}/controller/ftsmc-controller", "--iface", ifname,
                                        "--rate-hz", "1000", "--duration", "10", "--miss-limit", "200",
                                        "--hb-timeout-ms", "2000", "--summary-json", js,
                                        # the bus tuning (docs/paper-reproduction.md section 4)
                                        "--v", "19.5", "--ntsmc-layer", "bumpless", "--eps", "0.01",
                                        "--layer-dt", "0.004",
                                        "--csv", f"{out}/realtime.csv"], out)
        rc = ctrl.wait(120)
    finally:
        drive.stop()
    print(ctrl.text()[-1500:])
    # The bus tuning is stable under the bus delay, so the run lasts the full
    # 10 s unless the emulated guest stalls beyond the miss limit.
    h.check(rc in (0, 3), f"controller exit {rc}")
    s = h.read_json(js)
    lat = s.get("latency_us", {})
    for k in ("p50", "p90", "p99", "p999", "max", "n"):
        h.check(k in lat, f"summary lacks latency_us.{k}")
    h.check("deadline_misses" in s, "summary lacks deadline_misses")
    # The same tracking figures as ftsmc-sim's summary (from measurements).
    for k in ("e_tf", "de_tf", "max_abs_e_after_tf", "max_abs_u", "u_jump_at_tf", "max_du_elsewhere"):
        h.check(k in s, f"summary lacks {k}")
    print(f"tracking over the real-time bus: e(tf) {s['e_tf']}, max |e| after tf "
          f"{s['max_abs_e_after_tf']:.3e}, max |u| {s['max_abs_u']:.1f} N m, "
          f"step at tf {s['u_jump_at_tf']:.3f} N m, max du/sample {s['max_du_elsewhere']:.2f} N m")
    h.check(lat["n"] > 0, "no cycle completed")
    print(f"real time 1 kHz: {s['cycles_done']} cycles, fault {s['fault']['name']}, latency us "
          f"p50 {lat['p50']} p90 {lat['p90']} p99 {lat['p99']} p99.9 {lat['p999']} max {lat['max']}, "
          f"deadline misses {s['deadline_misses']} (late cycles {s['late_cycles']}, skipped SYNCs "
          f"{s['skipped_syncs']}, missed ticks "
          f"{s['missed_ticks']})")


h.run_main(main)
