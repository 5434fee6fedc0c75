#!/usr/bin/python3
"""Watchdogs both ways.
 1. kill -9 the controller mid-run, with the drives' SYNC watchdog off: both
    drives quick-stop (EMCY 0x8250 command watchdog or 0x8130 heartbeat
    lost) within their timeout. (The default reaction, the SYNC watchdog, is
    FaultDeadControllerIsQuickStoppedBySyncWatchdogWithDefaults, label fault.)
 2. kill -9 the drive process mid-run: the controller latches a fault
    within its timeout and its last RPDOs command zero torque + quick stop.
usage: hil_watchdog.py BIN_DIR OUT_DIR"""
import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h

kDriveWatchdogMs = 100     # --watchdog-ms of the drive sim
kDriveHbTimeoutMs = 300    # controller heartbeat timeout of the drive sim
kMissLimit = 200           # controller: 200 cycles = 200 ms at 1 kHz (TCG stalls)
# TCG slack: the guest runs ~10x slower and the scheduler adds tens of ms.
kSlackMs = 1000


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    drive_args = [drive_bin, "--iface", h.peer_iface(), "--sync-timeout-periods", "0",
                  "--watchdog-ms", str(kDriveWatchdogMs),
                  "--hb-timeout-ms", str(kDriveHbTimeoutMs), "--position-limit", "1000",
                  "--velocity-limit", "1000", "--max-runtime", "120"]
    ctrl_args = [ctrl_bin, "--iface", ifname, "--duration", "60", "--miss-limit", str(kMissLimit),
                 *h.frames_lost_flags(60)]

    # 1. Controller dies.
    dump_path = f"{out}/wd-ctrl-candump.log"
    dump = h.candump("wd-ctrl-candump", out, ifname)
    drive = h.Proc("wd-ctrl-drive", drive_args + ["--exit-on-stop"], out)
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start")
        ctrl = h.Proc("wd-ctrl-controller", ctrl_args, out)
        h.check(drive.wait_for("plant started", 30), "drives never ran:\n" + ctrl.text())
        time.sleep(0.5)
        ctrl.signal(signal.SIGKILL)
        ctrl.stop()
        rc = drive.wait(30)
        dlog = drive.text()
        time.sleep(0.5)  # let candump write the EMCYs
    finally:
        drive.stop()
        dump.stop()
    print(dlog)
    h.check(rc == 3, f"drive sim exit {rc}: the drives did not both stop after the controller died")
    for node in (1, 2):
        h.check(f"node {node}: quick stop" in dlog, f"node {node} did not quick-stop")
    frames = h.parse_candump(dump_path)
    last_ctrl = max(t for t, _, cid, _ in frames if cid in (0x080, 0x201, 0x202, 0x77F))
    emcy = [(t, cid, d) for t, _, cid, d in frames if cid in (0x081, 0x082) and t > last_ctrl]
    h.check({cid for _, cid, _ in emcy} == {0x081, 0x082}, f"EMCY after the last controller frame: {emcy}")
    codes = {d[2:4] + d[0:2] for _, _, d in emcy}
    h.check(codes <= {"8250", "8130"}, f"unexpected EMCY codes {codes}")
    delay_ms = (max(t for t, _, _ in emcy) - last_ctrl) * 1000
    budget = max(kDriveWatchdogMs, kDriveHbTimeoutMs) + kSlackMs
    print(f"controller killed: drives quick-stopped {delay_ms:.0f} ms after its last frame "
          f"(watchdog {kDriveWatchdogMs} ms, heartbeat {kDriveHbTimeoutMs} ms), EMCY {sorted(codes)}")
    h.check(delay_ms <= budget, f"quick stop after {delay_ms:.0f} ms > {budget} ms")

    # 2. Drive process dies.
    dump_path = f"{out}/wd-drive-candump.log"
    dump = h.candump("wd-drive-candump", out, ifname)
    # The drives' own watchdogs wide (3 s) here: under TCG a real-time
    # controller can stall past 100 ms and we test the other side.
    drive = h.Proc("wd-drive-drive", [drive_bin, "--iface", h.peer_iface(), "--sync-timeout-periods", "3000",
                                      "--watchdog-ms", "3000", "--position-limit", "1000",
                                      "--velocity-limit", "1000", "--max-runtime", "120"], out)
    js = f"{out}/wd-drive.json"
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start")
        ctrl = h.Proc("wd-drive-controller", ctrl_args + ["--summary-json", js], out)
        h.check(ctrl.wait_for("cyclic exchange starts", 30), "controller never ran:\n" + ctrl.text())
        time.sleep(0.5)
        drive.signal(signal.SIGKILL)
        drive.stop()
        rc = ctrl.wait(30)
        clog = ctrl.text()
        time.sleep(0.5)
    finally:
        ctrl.stop()
        dump.stop()
    print(clog)
    h.check(rc == 3, f"controller exit {rc}, expected 3 (fault)")
    s = h.read_json(js)
    h.check(s["fault"]["name"] in ("feedback_missing", "heartbeat_lost"), f"fault {s['fault']}")
    frames = h.parse_candump(dump_path)
    last_drive = max(t for t, _, cid, _ in frames if cid in (0x181, 0x182, 0x701, 0x702))
    after = [(t, cid, d) for t, _, cid, d in frames if cid in (0x201, 0x202) and t > last_drive]
    h.check(after, "no RPDO after the drives died")
    last = {cid: d for _, cid, d in after}
    h.check(last.get(0x201) == "00000200" and last.get(0x202) == "00000200",
            f"last RPDOs are not zero torque + quick stop: {last}")
    zero_t = min(t for t, cid, d in after if d == "00000200")
    delay_ms = (zero_t - last_drive) * 1000
    print(f"drives killed: controller fault {s['fault']['name']} node {s['fault']['node']}, zero torque "
          f"+ quick stop {delay_ms:.0f} ms after the last drive frame (miss limit {kMissLimit} ms)")
    h.check(delay_ms <= kMissLimit + kSlackMs, f"fault after {delay_ms:.0f} ms")


h.run_main(main)
