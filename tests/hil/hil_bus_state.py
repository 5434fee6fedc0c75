#!/usr/bin/python3
"""The controller's CAN error state from error frames (label hil, vcan).

A CAN controller reports its fault-confinement state (ISO 11898-1: error
active, warning at 96, passive at 128, bus-off at 256 on an error counter)
in error frames; hal/socketcan maps them to hal::BusState. QEMU's SJA1000
never leaves ERROR-ACTIVE (it models no bus errors; docs/vcan-runner.md),
so here the kernel's error frames are sent on vcan0 by cansend (an id with
CAN_ERR_FLAG 0x20000000 is one), as a driver would raise them, while the
controller runs in real time. Policy and what is checked, from the capture:
  - error passive (CAN_ERR_CRTL, TX_PASSIVE): ridden through, as CANopen
    does (the node still talks; CiA 301 reports it as EMCY 0x8120): the
    telemetry's bus-state byte turns 2 (in the next telemetry frame, or
    the one after when the frame came in after the controller read its
    queue for that cycle), no fault;
  - back to error active (CAN_ERR_CRTL_ACTIVE): the byte turns 0 again;
  - bus-off (CAN_ERR_BUSOFF): bus_off (13) latches on the frame, and the
    port sends nothing more (a bus-off controller cannot: send() says
    kBusOff, so not even the quick stop leaves); the drives' SYNC watchdog
    stops them (EMCY 0x8100 reason 7, here after 1000 periods, a TCG margin;
    5 ms with the defaults: FaultDeadControllerIsQuickStoppedBySyncWatchdog-
    WithDefaults). Recovery is a restart (no automatic bus-off recovery).
Catches: a backend that ignores error frames or maps them wrongly (the byte
stays 0, or bus-off never latches), and a controller that faults on
error-passive.
"""
import os
import subprocess
import sys
import time

import hil_common as h

kErrFlag = 0x20000000
kErrCrtl, kErrBusOff = 0x004, 0x040
kCrtlTxPassive, kCrtlActive = 0x20, 0x40
kTelemetryTpdo1 = h.cob("tpdo1", h.CONTROLLER_NODE)
kRpdo = tuple(h.cob("rpdo1", n) for n in h.DRIVE_NODES)


def err_frame(cls, d1=0):
    return f"{kErrFlag | cls:08X}#00{d1:02X}000000000000"


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    if h.bus() != "vcan":
        print("error frames are injected on vcan (the SJA1000 pair has no bus errors)", file=sys.stderr)
        sys.exit(77)
    # candump's socket gets error frames only with an error mask (",#mask").
    errs = h.Capture("busstate-candump", ["stdbuf", "-oL", "candump", "-L", "-r", str(16 << 20),
                                          f"{ifname},0:0,#FFFFFFFF"], out)
    h.wait_capturing(errs, ifname)
    # Of the drives' watchdogs only the SYNC one (1000 periods = 1 s: a TCG
    # margin), so that the EMCY after bus-off names it.
    drive = h.Proc("busstate-drive", [drive_bin, "--iface", ifname, "--sync-timeout-periods", "1000",
                                      "--watchdog-ms", "0", "--hb-timeout-ms", "0", "--max-runtime", "120"],
                   out)
    js = f"{out}/busstate.json"
    try:
        h.check(drive.wait_for("boot-up sent", 30), "drive sim did not start")
        ctrl = h.Proc("busstate-controller", [ctrl_bin, "--iface", ifname, "--duration", "20",
                                              "--miss-limit", "200", "--hb-timeout-ms", "3000",
                                              "--summary-json", js], out)
        h.check(ctrl.wait_for("cyclic exchange starts", 60), "never ran:\n" + ctrl.text())
        for frame in (err_frame(kErrCrtl, kCrtlTxPassive), err_frame(kErrCrtl, kCrtlActive),
                      err_frame(kErrBusOff)):
            time.sleep(0.5)  # 500 cycles: many telemetry frames (every 20) in between
            subprocess.run(["cansend", ifname, frame], check=True)
        rc = ctrl.wait(60)
        h.check(drive.wait_for("node 2: quick stop: SYNC lost", 20), "the drives' SYNC watchdog never tripped")
        h.check(drive.wait_for("node 1: quick stop: SYNC lost", 5), "node 1's SYNC watchdog never tripped")
        time.sleep(0.3)
    finally:
        drive.stop()
        errs.stop()
    s = h.read_json(js)
    print(ctrl.text()[-1200:])
    h.check(rc == 3 and s["fault"]["name"] == "bus_off", f"exit {rc}, fault {s['fault']}: expected bus_off")
    h.check(s["error_frames"] == 3, f"the controller saw {s['error_frames']} error frames, 3 were sent")
    frames = h.parse_candump(f"{out}/busstate-candump.log")
    marks = [n for n, (_, _, cid, _) in enumerate(frames) if cid & kErrFlag]
    h.check(len(marks) == 3, f"{len(marks)} error frames in the capture")
    tele = [(n, int(d[14:16], 16)) for n, (_, _, cid, d) in enumerate(frames)
            if cid == kTelemetryTpdo1 and len(d) == 16]

    def settled(a, b, before, after, what):
        """The telemetry between capture positions a and b: the first frame
        may still carry the state before (computed in the cycle the error
        frame arrived, before the controller read it: seen under ASan), every
        later one carries the new state. Telemetry comes every 20 cycles and
        the controller drains its receive queue in each, so one frame is the
        most that can be late; at least two must lie in between."""
        v = [x for n, x in tele if a < n < b]
        h.check(len(v) >= 2 and v[0] in (before, after) and set(v[1:]) == {after},
                f"bus state {what}: {v} (expected {after}, the first frame may be {before})")
    before = {x for n, x in tele if n < marks[0]}
    h.check(before == {0}, f"bus state before the passive frame: {sorted(before)}")
    settled(marks[0], marks[1], 0, 2, "while passive")
    settled(marks[1], marks[2], 2, 0, "after the active frame")
    # Error passive is ridden through: the cyclic exchange went on (no quick
    # stop, SYNCs and RPDOs) between the passive and the bus-off frame.
    h.check(not any(cid in kRpdo and d.endswith("0200") for _, _, cid, d in frames[:marks[2]]),
            "a quick stop before the bus-off frame")
    between = sum(1 for _, _, cid, _ in frames[marks[0]:marks[2]] if cid == h.cob("sync"))
    h.check(between >= 100, f"only {between} SYNCs between the passive and the bus-off frame")
    # Bus-off: silence from the controller (SYNC, RPDOs, heartbeat,
    # telemetry) once it has read the error frame. Frames it handed to the
    # kernel before reading it may follow it on the bus: at most one cycle's
    # (one of each id), and none of them a quick stop (the port refuses
    # every frame once bus-off, and drops what it still held).
    ctrl_ids = {h.cob("sync"), *kRpdo, *(h.cob(f, h.CONTROLLER_NODE) for f in ("heartbeat", "tpdo1", "tpdo2"))}
    after = [f for f in frames[marks[2] + 1:] if f[2] in ctrl_ids]
    per_id = {cid: sum(1 for f in after if f[2] == cid) for cid in ctrl_ids}
    h.check(all(n <= 1 for n in per_id.values()) and
            not any(f[2] in kRpdo and f[3].endswith("0200") for f in after),
            f"the controller sent {len(after)} frames after bus-off: {after[:6]}")
    emcy = [d for _, _, cid, d in frames[marks[2]:] if cid in {h.cob("emcy", n) for n in h.DRIVE_NODES}]
    h.check(len(emcy) == 2 and all(d[2:4] + d[0:2] == "8100" and d[8:10] == "07" for d in emcy),
            f"drive EMCYs after bus-off: {emcy} (expected 0x8100 reason 7 from both)")
    print(f"bus state: passive ridden through ({between} SYNCs, telemetry 2), active again (0), "
          f"bus_off latched on the frame, the controller silent after it, drives stopped by their "
          f"SYNC watchdog")


h.run_main(main)
