#!/usr/bin/python3
"""Boot: both drives reach operation enabled within kBootBudgetMs; a
missing drive or interface gives a clear error and a non-zero exit, not a
hang. usage: hil_boot.py BIN_DIR OUT_DIR"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h

# Natively the boot (reset comm, boot-ups, NMT start, 2 x 8 SDO transfers)
# takes a few ms; under TCG about 10x longer plus process start-up. 3 s is
# the controller's own boot timeout.
kBootBudgetMs = 3000


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()

    # 1. Normal boot.
    # TCG margin on the drives' SYNC/RPDO watchdogs: this test is about the boot.
    drive = h.Proc("boot-drive", [drive_bin, "--iface", ifname, "--sync-timeout-periods", "3000",
                                  "--watchdog-ms", "3000", "--max-runtime", "120"], out)
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start")
        js = f"{out}/boot.json"
        # --miss-limit 500: the emulated guest stalls for tens of ms at times;
        # this test is about the boot, not the cyclic deadline.
        ctrl = h.Proc("boot-controller", [ctrl_bin, "--iface", ifname, "--duration", "0.2",
                                          "--miss-limit", "500", "--summary-json", js], out)
        rc = ctrl.wait(60)
        log = ctrl.text()
    finally:
        drive.stop()
    print(log)
    h.check(rc == 0, f"normal boot: controller exit {rc}")
    s = h.read_json(js)
    for node in (1, 2):
        h.check(f"node {node}: operation_enabled" in log, f"node {node} never reported operation enabled")
    h.check(s["boot_ms"] <= kBootBudgetMs, f"boot took {s['boot_ms']} ms > {kBootBudgetMs} ms")
    print(f"boot to operation enabled on both drives: {s['boot_ms']} ms (budget {kBootBudgetMs} ms)")

    # 2. Drive 2 missing (the sim answers as nodes 1 and 3).
    drive = h.Proc("boot-missing-drive", [drive_bin, "--iface", ifname, "--nodes", "1,3",
                                          "--max-runtime", "120"], out)
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start")
        t0 = time.monotonic()
        ctrl = h.Proc("boot-missing-controller", [ctrl_bin, "--iface", ifname, "--duration", "0.2",
                                                  "--boot-timeout-ms", "1500"], out)
        rc = ctrl.wait(60)
        dt = time.monotonic() - t0
        log = ctrl.text()
    finally:
        drive.stop()
    print(log)
    h.check(rc == 3, f"missing drive: exit {rc}, expected 3")
    h.check("boot_timeout" in log and "node 2" in log, "missing drive: the error does not name node 2")
    h.check(dt < 30, f"missing drive: took {dt:.1f} s")
    print(f"missing node 2 reported after {dt:.2f} s (timeout 1.5 s + start-up)")

    # 3. No drive process at all.
    ctrl = h.Proc("boot-nodrive-controller", [ctrl_bin, "--iface", ifname, "--duration", "0.2",
                                              "--boot-timeout-ms", "1000"], out)
    rc = ctrl.wait(60)
    log = ctrl.text()
    print(log)
    h.check(rc == 3 and "boot_timeout" in log and "node 1" in log, f"no drive: exit {rc}")

    # 4. Interface that does not exist: exit 1, names it and the fix.
    ctrl = h.Proc("boot-noiface-controller", [ctrl_bin, "--iface", "nosuchcan0", "--duration", "0.2"], out)
    rc = ctrl.wait(60)
    log = ctrl.text()
    print(log)
    h.check(rc == 1 and "nosuchcan0" in log and "ip link add" in log, f"missing interface: exit {rc}")


h.run_main(main)
