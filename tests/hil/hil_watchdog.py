#!/usr/bin/python3
"""Watchdogs both ways, each phase with one watchdog that can trip and a
check of which one did and when (both sides).
 1. kill -9 the controller mid-run, the drives' SYNC watchdog off
    (--sync-timeout-periods 0) and their heartbeat consumer far (3 s): the
    RPDO time watchdog (--watchdog-ms 100) quick-stops each drive with EMCY
    0x8250 reason 2, more than 100 ms after the last RPDO1 it received.
 2. the same with the RPDO time watchdog off (--watchdog-ms 0): the
    heartbeat consumer (--hb-timeout-ms 300) quick-stops each drive with
    EMCY 0x8130 reason 3, more than 300 ms after the controller's last
    heartbeat. (The default reaction, the SYNC watchdog, is
    FaultDeadControllerIsQuickStoppedBySyncWatchdogWithDefaults, label fault;
    every default is pinned exactly by ShippedTimeouts.*, label unit.)
 3. kill -9 the drive process mid-run, the controller's heartbeat consumer
    far (3 s): the controller latches feedback_missing with detail = the
    miss limit (200), and its last RPDOs command zero torque + quick stop.
usage: hil_watchdog.py BIN_DIR OUT_DIR

Bounds. Lower: a watchdog compares `now - t_last > timeout` on the drive's
own clock, so the gap the drive logs when it trips exceeds the timeout
(exact); on vcan the capture's timestamps are taken at send, on one clock,
so the EMCY is also more than the timeout after the last frame that fed
the watchdog (on the SJA1000 pair the controller's frames are timestamped
when the chip echoes them after transmission, which can be later than the
drive read them: there only the drive's gap is the lower bound). Upper: the
drive polls at least every 1 ms (ftsmc-drive-sim's main loop), plus
kStallMs for a process the TCG guest does not schedule (the loaded guest
stalled a process for 440 ms). Each phase keeps the other watchdogs beyond
timeout + kStallMs, so a wrong watchdog shows as a wrong code, reason or
fault name, not as a late pass.
"""
import os
import re
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h

kDriveWatchdogMs = 100     # phase 1: --watchdog-ms of the drive sim
kDriveHbTimeoutMs = 300    # phase 2: controller heartbeat timeout of the drive sim
kFarMs = 3000              # a watchdog that must not trip in a phase
kMissLimit = 200           # controller: 200 cycles = 200 ms at 1 kHz (TCG stalls)
kPeriodMs = 1.0            # the controller's default rate, 1 kHz
kPollMs = 1.0              # the drive sim wakes at least this often
kStallMs = 1000            # TCG: a process not scheduled for this long

RPDO = {n: h.cob("rpdo1", n) for n in h.DRIVE_NODES}
EMCY = {n: h.cob("emcy", n) for n in h.DRIVE_NODES}
CTRL_HB = h.cob("heartbeat", h.CONTROLLER_NODE)
CTRL_IDS = (h.cob("sync"), *RPDO.values(), CTRL_HB)   # SYNC, RPDO1 x2, heartbeat


def emcy_fields(d):
    """(error code, reason byte) of an EMCY's data hex (drive_core.cpp:
    code LE, error register, node, reason)."""
    h.check(len(d) == 16, f"EMCY with {len(d) // 2} bytes: {d}")
    return int(d[2:4] + d[0:2], 16), int(d[8:10], 16)


def kill_controller(out, tag, ifname, ctrl_bin, drive_bin, ctrl_args, drive_watchdog_ms, drive_hb_ms):
    """Runs drives + controller, kills the controller; returns (drive exit
    code, drive log, capture frames)."""
    dump_path = f"{out}/{tag}-candump.log"
    dump = h.candump(f"{tag}-candump", out, ifname)
    # On the SJA1000 pair the drives' view, on their own interface: their
    # EMCYs as they left (the driver's echo) and the controller's frames as
    # they arrived; can0's receive FIFO can overrun behind a stalled vCPU.
    peer = None
    if h.peer_iface() != ifname:
        peer = h.candump(f"{tag}-peer-candump", out, h.peer_iface())
    drive = h.Proc(f"{tag}-drive", [drive_bin, "--iface", h.peer_iface(), "--sync-timeout-periods", "0",
                                    "--watchdog-ms", str(drive_watchdog_ms), "--hb-timeout-ms", str(drive_hb_ms),
                                    "--position-limit", "1000", "--velocity-limit", "1000",
                                    "--max-runtime", "120", "--exit-on-stop"], out)
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start")
        ctrl = h.Proc(f"{tag}-controller", ctrl_args, out)
        h.check(drive.wait_for("plant started", 30), "drives never ran:\n" + ctrl.text())
        time.sleep(0.5)
        t_kill = time.time()  # the capture's clock (the guest's realtime clock)
        ctrl.signal(signal.SIGKILL)
        ctrl.stop()
        # Both drives stop within timeout + kStallMs or the phase fails: a
        # drive that never stops exits only at --max-runtime.
        rc = drive.wait(10)
        dlog = drive.text()
        time.sleep(0.5)  # let candump write the EMCYs
    finally:
        drive.stop()
        dump.stop()
        if peer:
            peer.stop()
    print(dlog)
    frames = h.parse_candump(f"{out}/{tag}-peer-candump.log" if peer else dump_path)
    # A watchdog that tripped on a controller stall before the kill did not
    # answer the kill: that fails (the phase judges the kill).
    early = [t for t, _, cid, _ in frames if cid in EMCY.values() and t < t_kill]
    h.check(not early, f"a drive quick-stopped {(t_kill - min(early or [0])) * 1000:.0f} ms before the kill "
            f"(a controller stall):\n" + "\n".join(l for l in dlog.splitlines() if "quick stop" in l))
    h.check(rc == 3, f"drive sim exit {rc}: the drives did not both stop after the controller died")
    return dlog, frames


def check_drive_reaction(dlog, frames, what, code, reason, timeout_ms, fed_by, log_re):
    """Each node's first EMCY after the controller's last frame is (code,
    reason), the drive's logged gap is in (timeout, timeout + kPollMs +
    kStallMs], and on the capture the EMCY follows the last frame that fed
    the watchdog (fed_by(node) -> COB-IDs) by at most as much (at least the
    timeout on vcan)."""
    last_ctrl = max(t for t, _, cid, _ in frames if cid in CTRL_IDS)
    gaps = {int(n): int(us) / 1000 for n, us in re.findall(log_re, dlog)}
    for node in (1, 2):
        emcy = [(t, d) for t, _, cid, d in frames if cid == EMCY[node] and t > last_ctrl]
        h.check(emcy, f"node {node}: no EMCY after the controller's last frame")
        t_e, d = emcy[0]
        got = emcy_fields(d)
        h.check(got == (code, reason), f"node {node}: first EMCY 0x{got[0]:04X} reason {got[1]}, expected "
                f"0x{code:04X} reason {reason} ({what})")
        h.check(node in gaps, f"node {node}: the drive logged no '{what}' quick stop")
        h.check(timeout_ms < gaps[node] <= timeout_ms + kPollMs + kStallMs,
                f"node {node}: {what} tripped after {gaps[node]:.3f} ms by the drive's clock, "
                f"expected in ({timeout_ms}, {timeout_ms + kPollMs + kStallMs}]")
        fed = max(t for t, _, cid, _ in frames if cid in fed_by(node) and t < t_e)
        on_bus_ms = (t_e - fed) * 1000
        low = timeout_ms if h.bus() == "vcan" else 0.0
        h.check(low <= on_bus_ms <= timeout_ms + kPollMs + kStallMs,
                f"node {node}: EMCY {on_bus_ms:.1f} ms after the last frame feeding the {what} on the bus, "
                f"expected in [{low}, {timeout_ms + kPollMs + kStallMs}]")
        print(f"node {node}: {what}: EMCY 0x{code:04X} reason {reason}, {gaps[node]:.3f} ms by the drive's "
              f"clock, {on_bus_ms:.1f} ms on the bus (timeout {timeout_ms} ms)")


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    # --sdo-timeout-ms: a TCG margin for the boot, which this test is not
    # about (the SJA1000 guest answered an SDO after more than 500 ms).
    ctrl_args = [ctrl_bin, "--iface", ifname, "--duration", "60", "--miss-limit", str(kMissLimit),
                 "--hb-timeout-ms", str(kFarMs), "--sdo-timeout-ms", str(kFarMs), *h.frames_lost_flags(60)]

    # 1. Controller dies: the RPDO time watchdog (heartbeat consumer far).
    dlog, frames = kill_controller(out, "wd-ctrl", ifname, ctrl_bin, drive_bin, ctrl_args,
                                   kDriveWatchdogMs, kFarMs)
    check_drive_reaction(dlog, frames, "RPDO time watchdog", 0x8250, 2, kDriveWatchdogMs,
                         lambda node: (RPDO[node],),
                         r"node (\d): quick stop: command watchdog \(no RPDO for (\d+) us")

    # 2. Controller dies: the heartbeat consumer (RPDO time watchdog off).
    dlog, frames = kill_controller(out, "wd-hb", ifname, ctrl_bin, drive_bin, ctrl_args, 0, kDriveHbTimeoutMs)
    check_drive_reaction(dlog, frames, "heartbeat consumer", 0x8130, 3, kDriveHbTimeoutMs,
                         lambda node: (CTRL_HB,),
                         r"node (\d): quick stop: controller heartbeat lost \(none for (\d+) us")

    # 3. Drive process dies.
    dump_path = f"{out}/wd-drive-candump.log"
    dump = h.candump("wd-drive-candump", out, ifname)
    # The drives' own watchdogs wide (3 s) here: under TCG a real-time
    # controller can stall past 100 ms and we test the other side.
    drive = h.Proc("wd-drive-drive", [drive_bin, "--iface", h.peer_iface(), "--sync-timeout-periods", "3000",
                                      "--watchdog-ms", str(kFarMs), "--position-limit", "1000",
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
    h.check(s["fault"]["name"] == "feedback_missing" and s["fault"]["detail"] == kMissLimit,
            f"fault {s['fault']}, expected feedback_missing with detail {kMissLimit} (the miss limit)")
    frames = h.parse_candump(dump_path)
    last_drive = max(t for t, _, cid, _ in frames if cid in {h.cob(f, n) for f in ("tpdo1", "heartbeat") for n in h.DRIVE_NODES})
    after = [(t, cid, d) for t, _, cid, d in frames if cid in RPDO.values() and t > last_drive]
    h.check(after, "no RPDO after the drives died")
    last = {cid: d for _, cid, d in after}
    h.check(last.get(RPDO[1]) == "00000200" and last.get(RPDO[2]) == "00000200",
            f"last RPDOs are not zero torque + quick stop: {last}")
    zero_t = min(t for t, cid, d in after if d == "00000200")
    node = s["fault"]["node"]
    last_tpdo = max(t for t, _, cid, _ in frames if cid == h.cob("tpdo1", node) and t < zero_t)
    delay_ms = (zero_t - last_tpdo) * 1000
    # The controller latches at the tick that closes the M-th cycle without
    # the node's TPDO1: more than M - 1 periods after its last one (M - 1
    # when that frame crossed a tick); ticks never come early. A stalled
    # controller skips ticks (counted in the summary's missed_ticks, for the
    # whole run) and counts no miss for them, so every period in between is
    # a counted miss (at most M + 1), a skipped tick, or the partial periods
    # at either end: at most (M + 2 + missed_ticks) periods, plus kStallMs
    # for a stall between the latch and its RPDO1 reaching the bus. The
    # lower bound holds on vcan's send timestamps; on the
    # SJA1000 pair the TPDO1 is timestamped when can0 takes it in, which a
    # busy vCPU delays: there the count (detail = M, and the SYNC count of
    # FaultDriveProcessDeathIsFeedbackMissingAfterTheMissLimit) bounds it.
    low = (kMissLimit - 1) * kPeriodMs if h.bus() == "vcan" else 0.0
    high = (kMissLimit + 2 + s["missed_ticks"]) * kPeriodMs + kStallMs
    print(f"drives killed: controller fault {s['fault']['name']} node {s['fault']['node']} detail "
          f"{s['fault']['detail']}, zero torque + quick stop {delay_ms:.1f} ms after its last TPDO1 "
          f"(miss limit {kMissLimit} cycles, {s['missed_ticks']} ticks missed in the run)")
    h.check(low <= delay_ms <= high, f"fault {delay_ms:.1f} ms after node {node}'s last TPDO1, expected in "
            f"[{low}, {high}]")


h.run_main(main)
