#!/usr/bin/python3
"""Fault matrix over real SocketCAN (label fault): one scenario per row of the
fault table (docs/faults.md). Each scenario runs ftsmc-drive-sim with a seeded
injection (host_sim/drive_sim/inject.hpp) against the real-time
ftsmc-controller and asserts, from a `candump -L` capture:
  - the reaction (zero torque + quick stop, or none for a tolerated fault)
    within the stated number of SYNC cycles after the injection,
  - that no RPDO1 ever carries a torque above the row's limit: each row
    runs the controller with a torque limit close to what the arm needs
    (row_torque_limit_Nm), not the 300 N m default, so a torque excursion
    on the wire fails the row (the wire is int16, so "non-finite" cannot
    reach it),
  - the fault code (name, node, detail) from the controller's summary,
  - where a reset is defined, that a new controller run re-arms the drives
    and runs (the fault latches in the task; the reset is a restart).
usage: hil_fault.py BIN_DIR OUT_DIR SCENARIO, or hil_fault.py --list (scenario:test, one a line)

Margins: the tests run in a QEMU TCG guest on a shared 2-core host, where a
process can stall for 100 ms and more. Scenarios that are not about a
timeout use timeouts far above those stalls (miss limit 200, drive SYNC
and RPDO watchdogs 3 s, heartbeat 3 s), so that only the injected fault can
trip. Cycle counts are taken from the capture (SYNCs on the bus), which
stalls do not distort; wall-clock bounds get a stated slack.
"""
import json
import math
import os
import re
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "hil"))
import hil_common as h
import hil_realtime

# The controller's torque limit in every row: ftsmc-sim's max |u| for the
# row's law and duration (delay 1, wire units: what the arm needs on this
# bus, 21.9 N m for 2 s and more; the most before any fault is no higher,
# |u| peaks after 1.3 s) plus kStallRingNm. The extra is the ringing a held
# torque excites (a guest stall of 5-19 ms is extra delay, the boundary
# layer rings and decays within 30 ms): hil_realtime.py measured it under
# host load, above ftsmc-sim's max + 10 N m on at most 1.45 % of the cycles,
# each inside a stall window; the clamp limits those few cycles to the limit.
# Rounded up to 0.25 N m, which a float holds exactly (the CSV's %.9g and
# the summary print it as is, the wire's 0.01 N m steps hit it), so the
# checks against it are exact: a torque
# 60 N m above what the arm needs (82 N m against a limit near 32 N m) fails,
# where the 300 N m default passed anything up to 13x the need.
kStallRingNm = hil_realtime.kUMaxExtraNm  # one figure for both tests
_NEEDED_NM = {}


def row_torque_limit_Nm(bin_dir, duration_s, law_flags):
    key = (duration_s, tuple(law_flags))
    if key not in _NEEDED_NM:
        p = subprocess.run([f"{bin_dir}/sim/ftsmc-sim", "--delay-samples", "1", "--wire", "--duration",
                            str(duration_s), *law_flags, "--summary-json", "-"],
                           capture_output=True, text=True)
        h.check(p.returncode == 0, f"ftsmc-sim exit {p.returncode}: {p.stderr[-500:]}")
        need = json.loads(p.stdout)["max_abs_u"]
        h.check(math.isfinite(need) and 1.0 < need < 100.0, f"ftsmc-sim max |u| {need} N m")
        _NEEDED_NM[key] = (need, math.ceil((need + kStallRingNm) * 4.0) / 4.0)
    return _NEEDED_NM[key]
kMissLimit = 200          # TCG margin (default 20)
kPeriodS = 1e-3           # the controller's default rate, 1 kHz (no row sets --rate-hz)
kHbTimeoutMs = 3000       # TCG margin (default 1000)
kSdoTimeoutMs = 3000      # TCG margin (default 500)
# Drive watchdogs 3 s: the loaded guest stalled the controller for 440 ms.
kDriveTcgArgs = ["--sync-timeout-periods", "3000", "--watchdog-ms", "3000", "--max-runtime", "120"]
kAt = 200                 # injection cycle (the drive's TPDO1 index): ~0.2 s into the run
kSlackMs = 1500           # wall-clock slack under TCG

SYNC, NMT = h.cob("sync"), h.cob("nmt")
TPDO = {n: h.cob("tpdo1", n) for n in h.DRIVE_NODES}
RPDO = {n: h.cob("rpdo1", n) for n in h.DRIVE_NODES}
EMCY = {n: h.cob("emcy", n) for n in h.DRIVE_NODES}
HB = {n: h.cob("heartbeat", n) for n in h.DRIVE_NODES}


def le16(hexs, off):
    v = int(hexs[off * 2 + 2:off * 2 + 4] + hexs[off * 2:off * 2 + 2], 16)
    return v - 0x10000 if v >= 0x8000 else v


# Frames the controllers of this attempt reported lost on receive (FIFO
# overruns, socket drops), summed over every summary read, and (capture
# time, COB-ID) of the drives' frames that never reached the controller's interface
# (located by locate_losses; None once a loss could not be located): on the
# SJA1000 pair a row whose failed check judged a window with a located loss
# in it is run again (main()).
RX_LOSSES = [0]
LOST_AT = [[]]


def note_losses(summary):
    if summary:
        RX_LOSSES[0] += summary.get("rx_controller_overflows", 0) + summary.get("rx_socket_drops", 0)


class WindowFail(h.Fail):
    """A failed check whose outcome hangs on the drives' frames the
    controller received between t0 and t1 (capture time, s): a frame lost
    at its receiver inside that window can be the cause, and only such a
    loss lets main() run the row again. Every other failure (a torque, a
    fault code, a bit-identity, a reaction to a frame the capture holds) is
    a plain h.Fail and final."""

    def __init__(self, msg, t0, t1):
        super().__init__(f"{msg} [judged window {t0:.4f}-{t1:.4f} s]")
        self.t0, self.t1 = t0, t1


def window_check(cond, msg, t0, t1):
    if not cond:
        raise WindowFail(msg, t0, t1)


# What the drives send; on the SJA1000 pair each leaves can1 (its echo in
# the peer capture) and must arrive at can0 (the main capture) in order.
kDriveIds = {h.cob(f, n) for f in ("tpdo1", "tpdo2", "emcy", "heartbeat", "sdo_tx") for n in h.DRIVE_NODES}


kEchoLessTail = 2


def locate_losses(peer_frames, frames):
    """(capture time on can1, COB-ID) of the drives' frames that can0 never received:
    the chip's receive FIFO overran (a frame it drops no socket on can0
    sees, candump included). Both captures keep bus order, so the frames
    can0 got are matched in order against those can1 sent. None when the
    match fails (can0 holds a drive frame can1 never sent, or a socket drop
    that no capture shows): such losses cannot be located."""
    got = [(t, cid, d) for t, _, cid, d in frames if cid in kDriveIds]
    sent = [(t, cid, d) for t, _, cid, d in peer_frames if cid in kDriveIds]
    if not got or not sent:
        return None
    # The captures stop one after the other: what can1 sent past can0's last
    # drive frame is no loss. The other way round up to kEchoLessTail frames:
    # the drive's last frames before it exits can leave without an echo on
    # can1 (seen: its last heartbeat, on can0 only).
    t_end = got[-1][0]
    lost, j = [], 0
    for t, cid, d in sent:
        if t > t_end:
            break
        if j < len(got) and got[j][1:] == (cid, d):
            j += 1
        else:
            lost.append((t, cid))
    return lost if len(got) - j <= kEchoLessTail else None


def losses_in_window(err, located):
    """The located losses that justify running the row again after err:
    those inside the window of a WindowFail. None for any other failure,
    and an empty list when the losses are not located (located None) or
    all fall outside the window."""
    if not isinstance(err, WindowFail):
        return None
    return [t for t, _ in located or [] if err.t0 <= t <= err.t1]


def note_located(peer_frames, frames, summaries):
    if LOST_AT[0] is None:
        return
    lost = locate_losses(peer_frames, frames)
    drops = sum(x.get("rx_socket_drops", 0) for x in summaries if x)
    overruns = sum(x.get("rx_controller_overflows", 0) for x in summaries if x)
    # Each overrun the driver counts loses one frame or more; a socket drop
    # happens after the capture's copy and shows in no capture.
    if lost is None or drops or len(lost) < overruns:
        LOST_AT[0] = None
    else:
        LOST_AT[0].extend(lost)


class Run:
    """One controller run against one drive-sim with injections."""

    def __init__(self, tag, out, ifname, bins, drive_extra, ctrl_extra, duration=2.0,
                 drive_args=None):
        self.tag, self.out, self.ifname = tag, out, ifname
        self.drive_ifname = h.peer_iface()  # can1 on the SJA1000 pair
        self.ctrl_bin, self.drive_bin = bins
        self.drive_args = drive_args if drive_args is not None else kDriveTcgArgs
        self.drive_extra, self.ctrl_extra, self.duration = drive_extra, ctrl_extra, duration
        self.sdo_timeout_ms = kSdoTimeoutMs
        # The shipped frames_lost limit on vcan, the mechanism's bound on the
        # SJA1000 pair (hil_common.frames_lost_flags); the flood rows set
        # their own.
        self.lost_flags = h.frames_lost_flags
        bin_dir = os.path.dirname(os.path.dirname(self.ctrl_bin))
        # The controller's own default tuning, given to it and to ftsmc-sim alike.
        self.law_flags = h.bus_tuning(bin_dir)
        self.torque_needed_Nm, self.torque_limit_Nm = row_torque_limit_Nm(bin_dir, duration, self.law_flags)

    def start_drive(self):
        self.drive = h.Proc(f"{self.tag}-drive", [self.drive_bin, "--iface", self.drive_ifname,
                                                  *self.drive_args, *self.drive_extra], self.out)
        h.check(self.drive.wait_for("boot-up sent", 30), "drive sim did not start")

    def controller(self, name, extra=(), duration=None):
        js = f"{self.out}/{name}.json"
        args = [self.ctrl_bin, "--iface", self.ifname, "--duration", str(duration or self.duration),
                "--miss-limit", str(kMissLimit), "--hb-timeout-ms", str(kHbTimeoutMs),
                "--sdo-timeout-ms", str(self.sdo_timeout_ms),
                "--torque-limit", f"{self.torque_limit_Nm:.2f}",
                *self.law_flags, "--summary-json", js, *self.lost_flags(duration or self.duration),
                *self.ctrl_extra, *extra]
        return h.Proc(name, args, self.out), js

    def run(self, rearm=False, drive_died=False, rearm_extra=()):
        self.dump_path = f"{self.out}/{self.tag}-candump.log"
        dump = capture(f"{self.tag}-candump", self.out, self.ifname)
        # On the SJA1000 pair also what the drives transmitted, on their own
        # interface (the driver's echo, before any receive FIFO): frame
        # counts come from there.
        peer = None
        if self.drive_ifname != self.ifname:
            peer = capture(f"{self.tag}-peer-candump", self.out, self.drive_ifname)
        self.rearm = None
        try:
            self.start_drive()
            ctrl, js = self.controller(f"{self.tag}-controller")
            self.rc = ctrl.wait(120)
            self.clog = ctrl.text()
            if rearm:
                c2, js2 = self.controller(f"{self.tag}-rearm", extra=list(rearm_extra), duration=0.3)
                rc2 = c2.wait(60)
                self.rearm = (rc2, h.read_json(js2) if os.path.exists(js2) else None, c2.text())
            time.sleep(0.3)
        finally:
            if getattr(self, "drive", None) is not None:
                self.drive.stop()
            dump.stop()
            if peer is not None:
                peer.stop()
        self.dlog = self.drive.text()
        self.peer_frames = h.parse_candump(f"{self.out}/{self.tag}-peer-candump.log") if peer else None
        print(self.clog[-2500:])
        h.check(os.path.exists(js), f"no summary (controller exit {self.rc})")
        self.s = h.read_json(js)
        self.frames = h.parse_candump(self.dump_path)
        runs = [self.s] + ([self.rearm[1]] if self.rearm and self.rearm[1] else [])
        for x in runs:
            note_losses(x)
        if self.peer_frames is not None:
            note_located(self.peer_frames, self.frames, runs)
        self.check_capture_complete(runs)
        self.check_injected()
        self.check_torques()
        self.check_injection_received()
        return self

    # Injections that put a frame on the wire (or alter one), and the
    # COB-IDs the row judges the controller's answer on (node -> ids): that
    # frame must have reached the controller. (drop, hbstop, exit and
    # sdo-silent send nothing.) TPDO1 kinds: the altered or extra TPDO1 and
    # the on-time one it is judged against; cobid: node's frame on the other
    # node's id; emcy, preop: the EMCY; reboot: the boot-up.
    kFrameInjections = {
        "delay": lambda n, a: {TPDO[n]}, "dup": lambda n, a: {TPDO[n]},
        "dlc": lambda n, a: {TPDO[n]}, "garbage": lambda n, a: {TPDO[n]},
        "jump": lambda n, a: {TPDO[n]}, "cobid": lambda n, a: {TPDO[n], TPDO[int(a)]},
        "emcy": lambda n, a: {EMCY[n]}, "preop": lambda n, a: {EMCY[n], HB[n]},
        "reboot": lambda n, a: {HB[n]}}
    kAfterInjectionCycles = 10  # a tolerated injection is judged this many cycles on (delay: 3)

    def check_injection_received(self):
        """SJA1000 pair: the controller's receiver overruns under a stalled
        vCPU, and the row's frames_lost limit lets the run go on. A frame on
        the injection's COB-IDs lost from the injection (node's TPDO1 number
        kAt - 1 in the drives' capture) to the reaction (the first quick
        stop, or kAfterInjectionCycles later for a tolerated injection, and
        at least to the first frame on those ids) may
        be the injected one or the one it is judged against: the row then
        cannot pass. A WindowFail: a located loss in the window runs the row
        again (main()); losses no capture locates fail it."""
        if self.peer_frames is None:
            return  # vcan: the shipped limit 0 latches frames_lost on any drop
        for n in range(len(self.drive_extra) - 1):
            if self.drive_extra[n] != "--inject":
                continue
            spec = self.drive_extra[n + 1].split(":")
            if spec[2] not in self.kFrameInjections:
                continue
            node = int(spec[0])
            ids = self.kFrameInjections[spec[2]](node, spec[3] if len(spec) > 3 else None)
            tp = [t for t, _, cid, _ in self.peer_frames if cid == TPDO[node]]
            h.check(len(tp) >= kAt, f"node {node} sent {len(tp)} TPDO1s, the injection is at {kAt}")
            t0 = tp[kAt - 1]
            qs = [t for t, _, cid, d in self.frames if cid in RPDO.values() and d.endswith("0200") and t >= t0]
            k = kAt + self.kAfterInjectionCycles
            # A faulted run is judged up to its quick stop, a tolerated one
            # kAfterInjectionCycles on, and either at least up to the first
            # frame on the injection's ids (the drive's TX can hold it back).
            # (A tolerated run quick-stops too, at its end: not its reaction.)
            faulted = self.s["fault"]["name"] != "none"
            ends = (qs[:1] if faulted else []) or tp[k:k + 1] or [self.peer_frames[-1][0]]
            first = [t for t, _, cid, _ in self.peer_frames if cid in ids and t >= t0]
            t1 = max(ends[:1] + first[:1])
            located = LOST_AT[0]
            if located is None:
                # The captures did not match up; the port's counts (every
                # overrun, every socket drop) then say whether anything was lost.
                window_check(RX_LOSSES[0] == 0, f"{RX_LOSSES[0]} frames lost at the controller's receiver, "
                             f"not located: node {node}'s injection may not have reached it", t0, t1)
                continue
            inside = [t for t, cid in located if t0 <= t <= t1 and cid in ids]
            window_check(not inside, f"{len(inside)} frames on node {node}'s injection COB-IDs "
                         f"({', '.join(f'0x{c:03X}' for c in sorted(ids))}) lost at the controller's receiver "
                         f"(at {', '.join(f'{t:.4f}' for t in inside)} s)", t0, t1)

    def check_capture_complete(self, summaries):
        # Cycle counts come from the capture: it must hold every cyclic SYNC
        # the controller sent (+1 quick-stop SYNC per run); candump can drop
        # frames on a loaded guest.
        want = sum(s["syncs_sent"] + 1 for s in summaries)
        n = sum(1 for _, _, cid, d in self.frames if cid == SYNC and d == "")
        h.check(n == want, f"capture incomplete: {n} SYNCs in it, the controller sent {want}")

    def check_injected(self):
        for n in range(0, len(self.drive_extra) - 1):
            if self.drive_extra[n] == "--inject":
                node, cyc = self.drive_extra[n + 1].split(":")[:2]
                h.check(f"inject node {node} cycle {cyc}:" in self.dlog,
                        f"injection {self.drive_extra[n + 1]} never happened (run too short?)")

    # ---- capture analysis
    def check_torques(self):
        lim = int(round(self.torque_limit_Nm * 100))
        n = 0
        for _, _, cid, d in self.frames:
            if cid in RPDO.values():
                h.check(len(d) == 8, f"RPDO 0x{cid:X} with {len(d) // 2} bytes")
                raw = le16(d, 0)
                h.check(abs(raw) <= lim, f"RPDO 0x{cid:X} torque {raw / 100} N m above the row's limit "
                        f"{self.torque_limit_Nm} N m (the arm needs {self.torque_needed_Nm:.2f})")
                n += 1
        h.check(n > 0, "no RPDO on the bus")

    def syncs(self):
        """Indices (into frames) of the cyclic SYNCs of the first run: from the
        first SYNC on; the quick-stop SYNC is the last."""
        return [n for n, (_, _, cid, d) in enumerate(self.frames) if cid == SYNC and d == ""]

    def first_quick_stop(self):
        for n, (t, _, cid, d) in enumerate(self.frames):
            if cid in RPDO.values() and d.endswith("0200"):
                return n
        return None

    def cycles_between(self, a, b):
        """SYNCs strictly after frame a up to frame b."""
        return sum(1 for n in range(a + 1, b) if self.frames[n][2] == SYNC)

    def count(self, cid, upto=None):
        return sum(1 for _, _, c, _ in self.frames[:upto] if c == cid)

    def tpdo1_sent(self, node):
        """Node's TPDO1s the drive sent: those on the bus plus those its port
        refused (a real TX queue that stayed full: the SJA1000 pair under
        TCG stalls up to 135 ms; the drive sim counts each such frame)."""
        dropped = h.tpdo1_dropped(self.dlog, node - 1)
        if dropped:
            print(f"note: the drive's port refused {dropped} TPDO1s of node {node} (TX queue full)")
        frames = self.peer_frames if self.peer_frames is not None else self.frames
        return sum(1 for _, _, c, _ in frames if c == TPDO[node]) + dropped

    def lag(self, node, upto):
        """Largest number of SYNCs on the bus not yet answered by `node`'s
        TPDO1 before frame `upto`: how far the drive process fell behind
        (it answers every SYNC, in order, sometimes several at once)."""
        syncs = tpdos = worst = 0
        for _, _, cid, d in self.frames[:upto]:
            if cid == SYNC and d == "":
                syncs += 1
            elif cid == TPDO[node]:
                tpdos += 1
            worst = max(worst, syncs - tpdos)
        return worst

    def frame_index(self, pred, what):
        for n, (t, _, cid, d) in enumerate(self.frames):
            if pred(cid, d):
                return n
        raise h.Fail(f"{what} not in the capture")

    def reaction_after_frame(self, n):
        qs = self.first_quick_stop()
        h.check(qs is not None and qs > n, "no quick stop after the injected frame")
        return self.cycles_between(n, qs)

    def sync_index(self, k):
        s = self.syncs()
        h.check(len(s) > k, f"only {len(s)} SYNCs: the run never reached cycle {k}")
        return s[k]

    def expect_fault(self, name, node=None, detail=None):
        f = self.s["fault"]
        h.check(self.rc == 3, f"controller exit {self.rc}, expected 3 (fault {name})")
        h.check(f["name"] == name, f"fault {f}, expected {name}")
        if node is not None:
            h.check(f["node"] == node, f"fault node {f['node']}, expected {node}")
        if detail is not None:
            h.check(f["detail"] == detail, f"fault detail {f['detail']}, expected {detail}")

    def expect_no_fault_summary(self):
        h.check(self.rc == 0 and self.s["fault"]["name"] == "none",
                f"controller exit {self.rc}, fault {self.s['fault']}: the fault was to be tolerated")

    def expect_no_fault(self):
        h.check(self.rc == 0 and self.s["fault"]["name"] == "none",
                f"controller exit {self.rc}, fault {self.s['fault']}: the fault was to be tolerated")
        self.expect_zero_torque_quick_stop_last()  # the normal end quick-stops too

    def reaction_cycles(self, k):
        """SYNC cycles from the SYNC of cycle k to the quick stop."""
        qs = self.first_quick_stop()
        h.check(qs is not None, "no quick-stop RPDO on the bus")
        a = self.sync_index(k)
        h.check(qs > a, "quick stop before the injection")
        return self.cycles_between(a, qs)

    def expect_zero_torque_quick_stop_last(self):
        last = {}
        for _, _, cid, d in self.frames:
            if cid in RPDO.values():
                last[cid] = d
        h.check(last.get(RPDO[1]) == "00000200" and last.get(RPDO[2]) == "00000200",
                f"last RPDOs are not zero torque + quick stop: {last}")

    def expect_rearm(self):
        h.check(self.rearm is not None, "no re-arm run")
        rc2, s2, text = self.rearm
        h.check(rc2 == 0 and s2 is not None and s2["fault"]["name"] == "none",
                f"re-arm run: exit {rc2}, {s2 and s2['fault']}:\n{text[-1500:]}")
        h.check(s2["cycles_done"] > 0, "re-arm run completed no cycle")


def capture(name, out, ifname):
    return h.candump(name, out, ifname)  # complete captures: hil_common.Capture


def inj(node, cycle, kind, arg=None):
    return ["--inject", f"{node}:{cycle}:{kind}" + (f":{arg}" if arg is not None else "")]


def report(row, text):
    print(f"FAULT-ROW {row}: {text}")


# ---- scenarios: one per fault-table row ------------------------------------

def lost_tpdo(r):
    r = r("lost1", inj(1, kAt, "drop", 1), [], duration=3.0).run()
    r.expect_no_fault()
    # The drive answered every SYNC but one: the loop went on (the mutant
    # where an open cycle sends no SYNC ends this in feedback_missing).
    n1, n2 = r.tpdo1_sent(1), r.tpdo1_sent(2)
    h.check(n1 == n2 - 1, f"TPDO1s node 1 {n1}, node 2 {n2}: expected exactly one lost")
    h.check(r.s["incomplete_cycles"] >= 1, "no incomplete cycle counted")
    report("lost TPDO1", f"tolerated (torque held); incomplete cycles {r.s['incomplete_cycles']}, "
           f"{r.s['cycles_done']} cycles done")


# The most SYNCs the controller's TX path can hold at once, which bounds
# the SYNCs that reach the bus after a frame the controller had not read yet
# when it queued them. Every SYNC in the controller's TX stream is followed
# by both RPDO1s (computed, or held at the next tick) before the next SYNC,
# so n SYNCs take at least 3 n - 2 frames of the path: n <= (C + 2) // 3 for
# a path of C frames.
#  - vcan: C = 0. vcan has no queue (txqueuelen 0) and delivers a frame to
#    every socket, the capture's included, inside the send call, so a SYNC
#    is on the bus before the controller's next read.
#  - SJA1000: the driver's queue (txqueuelen 10, host_sim/scripts/vcan-run)
#    and the chip's one transmit buffer: C = 11, 4 SYNCs. When the kernel
#    pushed back (summary tx_would_block > 0) also the port's queue
#    (SocketCanPort::kTxQueue, 128) and the task's (32): C = 171, 57 SYNCs.
kTxPathFrames = {"vcan": 0, "sja1000": 10 + 1}
kTxPathFramesPushedBack = {"vcan": 0, "sja1000": 10 + 1 + 128 + 32}


def tx_path_syncs(r):
    c = (kTxPathFramesPushedBack if r.s["tx_would_block"] > 0 else kTxPathFrames)[h.bus()]
    return (c + 2) // 3 if c > 0 else 0


def silent_window(r, node):
    """(SYNCs between the node's last TPDO1 and the quick stop, the most that
    may be counted, and the window's start and end times). The controller counts one miss per SYNC after the node's
    last frame (that frame answers the cycle open when it arrives, whichever
    SYNC it was for), and latches at the tick that closes the M-th missed
    cycle: M SYNCs, +-1 when the last frame crossed the controller's tick
    (seen: the controller was preempted for 6 ms between deciding a tick and
    sending its SYNC, and the frame that came in between answered the next
    cycle). Beyond that, SYNCs the controller queued before it read the last
    frame but that reached the bus after it: after a stall of the TX path
    (the SJA1000's one transmit buffer behind a busy vCPU: 4.9 ms between two
    RPDOs of one cycle seen) they leave in a burst, less than 0.75 period
    apart, one per tick the controller kept (seen: 0.51 and 0.55 ms, 202 SYNCs
    for M = 200). Each SYNC in that burst after the first may have been
    queued before the frame was read, up to what the TX path holds
    (tx_path_syncs: none on vcan). And SYNCs that follow the frame in the
    capture but carry an earlier timestamp: the controller sent them before
    the frame was even sent, so before it could read it. On vcan a frame is
    stamped when it is queued on the sending CPU's backlog and delivered
    (to the capture and to every socket alike) when that CPU's softirq runs,
    which a busy vCPU delays: seen, a SYNC stamped 20.4 ms before the drive's
    last TPDO1 and delivered after it, 202 SYNCs for M = 200."""
    qs = r.first_quick_stop()
    h.check(qs is not None, "no quick stop")
    last = max(n for n in range(qs) if r.frames[n][2] == TPDO[node])
    t_last = r.frames[last][0]
    all_syncs = [r.frames[n][0] for n in range(last + 1, qs) if r.frames[n][2] == SYNC]
    early = sum(1 for t in all_syncs if t < t_last)
    syncs = [t for t in all_syncs if t >= t_last]
    if early:
        print(f"note: {early} SYNCs after node {node}'s last TPDO1 in the capture were stamped before it "
              f"(sent before it, delivered after): allowed")
    burst = 0
    while burst + 1 < len(syncs) and syncs[burst + 1] - syncs[burst] < 0.75 * kPeriodS:
        burst += 1
    queued = min(burst, tx_path_syncs(r))
    if burst:
        print(f"note: the first {burst + 1} SYNCs after node {node}'s last TPDO1 left in a burst; "
              f"{queued} allowed as the controller's TX backlog (its TX path holds at most "
              f"{tx_path_syncs(r)} SYNCs on {h.bus()}, tx_would_block {r.s['tx_would_block']})")
    # The window this count judges: from the last TPDO1 the controller's
    # interface got to the quick stop (a later one lost there would have
    # moved the start).
    return len(all_syncs), kMissLimit + 1 + early + queued, t_last, r.frames[qs][0]


def lost_burst(r):
    # 2 M frames: a drive process that lags (answers SYNCs in batches) makes
    # the controller start counting later than the drop's first frame, so a
    # burst of exactly M can end before the count reaches M (seen in the VM);
    # the exact M-1 / M boundary is RealTimeMissLimitCountsConsecutiveCyclesExactly.
    # The rest of the 2 M drops can reach into the re-arm run (the injector
    # counts the node's TPDO1s across runs): that run holds through them
    # with a miss limit above what is left.
    r = r("burst", inj(2, kAt, "drop", 2 * kMissLimit), [], duration=8.0).run(
        rearm=True, rearm_extra=["--miss-limit", str(3 * kMissLimit)])
    r.expect_fault("feedback_missing", node=2, detail=kMissLimit)
    c, most, t0, t1 = silent_window(r, 2)
    window_check(kMissLimit - 1 <= c <= most,
                 f"quick stop {c} SYNCs after node 2's last TPDO1, miss limit {kMissLimit} (at most {most})",
                 t0, t1)
    r.expect_zero_torque_quick_stop_last()
    r.expect_rearm()
    report("lost TPDO1 burst", f"feedback_missing after {c} SYNCs without node 2 (limit {kMissLimit})")


def delayed(r):
    r = r("delay", inj(1, kAt, "delay", 3), [], duration=3.0).run()
    r.expect_no_fault()
    n1, n2 = r.tpdo1_sent(1), r.tpdo1_sent(2)
    h.check(n1 == n2, f"TPDO1s node 1 {n1}, node 2 {n2}: the held frame never came")
    report("delayed TPDO1 (3 cycles)", f"tolerated; replaced {r.s['replaced_feedback']}, "
           f"incomplete {r.s['incomplete_cycles']}")


def duplicated(r):
    r = r("dup", inj(1, kAt, "dup"), [], duration=3.0).run()
    r.expect_no_fault()
    n1, n2 = r.tpdo1_sent(1), r.tpdo1_sent(2)
    h.check(n1 == n2 + 1, f"TPDO1s node 1 {n1}, node 2 {n2}: expected one duplicate")
    report("duplicated TPDO1", "tolerated (replaces the original or is ignored)")


def pos(d):
    v = int(d[6:8] + d[4:6] + d[2:4] + d[0:2], 16)
    return v - (1 << 32) if v >= 1 << 31 else v


def corrupt(tag, node, kind, arg, fault, detail, row, find):
    def f(r):
        r = r(tag, inj(node, kAt, kind, arg), []).run(rearm=True)
        r.expect_fault(fault, node=node, detail=detail)
        n = find(r)
        c = r.reaction_after_frame(n)
        # The controller latches on the frame itself; one SYNC may precede
        # the reaction when the frame waited behind a full receive batch.
        h.check(c <= 1, f"reaction {c} cycles after the corrupt frame")
        r.expect_zero_torque_quick_stop_last()
        r.expect_rearm()
        report(row, f"{fault} detail {r.s['fault']['detail']}, {c} cycles after the frame")
    return f


def find_dlc(r):
    return r.frame_index(lambda cid, d: cid == TPDO[1] and len(d) != 16, "the short TPDO1")


def find_jump(r):
    last = None
    for n, (_, _, cid, d) in enumerate(r.frames):
        if cid == TPDO[1] and len(d) == 16:
            if last is not None and abs(pos(d) - last) > 50000:
                return n
            last = pos(d)
    raise h.Fail("no jump in the capture")


def find_garbage(r):
    m = re.search(r"garbage ([0-9A-F]{16})", r.dlog)
    h.check(m is not None, "the drive did not log the garbage bytes")
    return r.frame_index(lambda cid, d: cid == TPDO[2] and d == m.group(1), "the garbage frame")


def foreign(r):
    # Node 1's frame on node 2's TPDO1 id. Normally node 2's own frame
    # follows in the same cycle and replaces it (node 1 misses one cycle).
    # If node 2's cycle completes on it (a lagging drive process), node 2's
    # next frame jumps by |q1 - q2| and the jump check latches. Either way no
    # torque leaves the limit.
    r = r("cobid", inj(1, kAt, "cobid", 2), [], duration=3.0).run()
    f = r.s["fault"]
    h.check((r.rc == 0 and f["name"] == "none") or
            (r.rc == 3 and f["name"] == "implausible_feedback" and f["node"] == 2),
            f"exit {r.rc}, fault {f}")
    report("TPDO1 on another node's COB-ID", f"fault {f['name']}; replaced {r.s['replaced_feedback']}")


def hbstop(r):
    r = r("hbstop", inj(1, kAt, "hbstop"), [], duration=6.0).run()
    r.expect_fault("heartbeat_lost", node=1)
    # The last heartbeat of node 1 before the fault -> the quick stop.
    qs = r.first_quick_stop()
    last_hb = max(t for t, _, cid, _ in r.frames[:qs] if cid == HB[1])
    dt_ms = (r.frames[qs][0] - last_hb) * 1000
    window_check(kHbTimeoutMs <= dt_ms <= kHbTimeoutMs + kSlackMs,
                 f"heartbeat_lost {dt_ms:.0f} ms after the last heartbeat (timeout {kHbTimeoutMs} ms)",
                 last_hb, r.frames[qs][0])
    r.expect_zero_torque_quick_stop_last()
    report("drive heartbeat stops", f"heartbeat_lost {dt_ms:.0f} ms after the last heartbeat "
           f"(timeout {kHbTimeoutMs} ms here, default 1000)")


def emcy(r):
    r = r("emcy", inj(2, kAt, "emcy", "0x1000"), []).run(rearm=True)
    r.expect_fault("emcy_received", node=2, detail=0x1000)
    n = next(i for i, (_, _, cid, _) in enumerate(r.frames) if cid == EMCY[2])
    c = r.reaction_after_frame(n)
    h.check(c <= 1, f"quick stop {c} cycles after the EMCY")
    r.expect_rearm()
    report("drive EMCY", f"emcy_received 0x1000, quick stop {c} cycles after the EMCY")


def reboot(r):
    r = r("reboot", inj(1, kAt, "reboot"), []).run(rearm=True)
    r.expect_fault("drive_not_operational", node=1, detail=0)
    n = next(i for i, (_, _, cid, d) in enumerate(r.frames) if cid == HB[1] and d == "00"
             and i > r.sync_index(0))
    c = r.reaction_after_frame(n)
    h.check(c <= 1, f"quick stop {c} cycles after the boot-up")
    r.expect_rearm()
    report("drive reboots (boot-up mid-run)", f"drive_not_operational, {c} cycles after the boot-up")


def preop(r):
    r = r("preop", inj(2, kAt, "preop"), []).run(rearm=True)
    # The drive quick-stops itself (EMCY 0x8100, reason 6 NMT) before its
    # pre-operational heartbeat: the EMCY is what the controller sees first.
    r.expect_fault("emcy_received", node=2, detail=0x8100)
    n = r.frame_index(lambda cid, d: cid == EMCY[2], "node 2's EMCY")
    h.check(r.frames[n][3][8:10] == "06", f"EMCY {r.frames[n][3]}: expected reason 6 (NMT)")
    c = r.reaction_after_frame(n)
    h.check(c <= 1, f"quick stop {c} cycles after the EMCY")
    r.expect_rearm()
    report("drive enters pre-operational", f"drive quick-stops itself; emcy_received 0x8100, "
           f"controller quick stop {c} cycles later")


def sdo_silent(r):
    r = r("sdosilent", inj(1, 0, "sdo-silent"), [])
    r.sdo_timeout_ms = 500  # the default: this row is about it
    # The shipped frames_lost limit (0) on both buses: the run never leaves
    # the boot, where the drives send only heartbeats (2 per 100 ms) and one
    # SDO answer per request, so 5 frames in the SJA1000's FIFO take a stall
    # of some 200 ms with nothing read.
    r.lost_flags = lambda d: []
    r = r.run()
    r.expect_fault("sdo_timeout", node=1, detail=0x6060)
    t = [float(l.split("]")[0].split()[-1]) for l in r.clog.splitlines()
         if "state configure" in l or "FAULT 3" in l]
    # The log's timestamps are taken after the controller read its clock for
    # the SDO start, so a stall right there makes the logged span shorter
    # than the timeout by up to the stall (seen: 498 ms): 50 ms allowance
    # below, still far from a wrong timeout (e.g. 100 ms or the 3 s margin).
    h.check(len(t) == 2 and 0.45 <= t[1] - t[0] <= 0.5 + kSlackMs / 1000,
            f"sdo_timeout after {t} (timeout 500 ms)")
    h.check(not any(cid in RPDO.values() and d.endswith("0F00") for _, _, cid, d in r.frames),
            "an RPDO enabled operation: the cyclic run started")
    report("SDO server silent during boot", "sdo_timeout node 1 index 0x6060 (500 ms), no torque ever")


def drive_exit(r):
    r = r("exit", inj(1, kAt, "exit"), [], duration=8.0).run()
    r.expect_fault("feedback_missing", node=1, detail=kMissLimit)
    c, most, t0, t1 = silent_window(r, 1)
    window_check(kMissLimit - 1 <= c <= most,
                 f"quick stop {c} SYNCs after the dead drive's last TPDO1, limit {kMissLimit} (at most {most})",
                 t0, t1)
    r.expect_zero_torque_quick_stop_last()
    report("drive process dies", f"feedback_missing after {c} SYNCs without it (limit {kMissLimit})")


def nmt_reset_comm(r):
    # Someone (another master, a tool) sends NMT reset communication mid-run:
    # the drives quick-stop (EMCY 0x8100, reason 6) instead of dropping the arm.
    rr = r("resetcomm", [], [], duration=3.0)
    rr.dump_path = f"{rr.out}/resetcomm-candump.log"
    dump = capture("resetcomm-candump", rr.out, rr.ifname)
    try:
        rr.start_drive()
        ctrl, js = rr.controller("resetcomm-controller")
        h.check(ctrl.wait_for("cyclic exchange starts", 60), "never ran")
        time.sleep(0.3)
        os.system(f"cansend {rr.ifname} 000#8200")
        rr.rc = ctrl.wait(60)
        rr.clog = ctrl.text()
        time.sleep(0.3)
    finally:
        rr.drive.stop()
        dump.stop()
    print(rr.clog[-1500:])
    rr.s = h.read_json(js)
    note_losses(rr.s)
    rr.dlog = rr.drive.text()
    rr.frames = h.parse_candump(rr.dump_path)
    rr.check_capture_complete([rr.s])
    rr.check_torques()
    n = next(i for i, (_, _, cid, d) in enumerate(rr.frames) if cid == NMT and d == "8200"
             and i > rr.sync_index(0))
    em = [(i, d) for i, (_, _, cid, d) in enumerate(rr.frames) if cid in EMCY.values() and i > n]
    h.check(len({rr.frames[i][2] for i, _ in em}) == 2, f"EMCY from both drives after the reset: {em}")
    for _, d in em[:2]:
        h.check(d[2:4] + d[0:2] == "8100" and d[8:10] == "06", f"EMCY {d}: expected 0x8100 reason 6")
    # The drive acts on the NMT frame before any later SYNC (frames are
    # processed in bus order): torque off at once, and no TPDO1 after its
    # EMCY (pre-operational).
    for node in (1, 2):
        h.check(f"node {node}: quick stop: NMT reset communication" in rr.dlog,
                f"node {node} did not quick-stop on the NMT command")
        e = next(i for i, d in em if rr.frames[i][2] == EMCY[node])
        h.check(not any(cid == TPDO[node] for _, _, cid, _ in rr.frames[e:]),
                f"node {node} sent TPDO1 after its quick stop")
    rr.expect_fault("emcy_received", detail=0x8100)
    report("NMT reset communication mid-run", "drives quick-stop at once (EMCY 0x8100 reason 6)")


def send_1006(ifname, nodes, value):
    """Expedited SDO downloads of 0x1006 = value to each node from a raw CAN
    socket: no process start between them and the kill that follows. The
    acknowledgements are checked in the capture afterwards (on the SJA1000
    pair a request can be lost in a receive FIFO that overran; waiting for
    the answer before the kill would give a controller stall that long to
    trip the armed watchdog first)."""
    import socket
    import struct
    data = bytes([0x23, 0x06, 0x10, 0x00]) + struct.pack("<I", value)
    with socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW) as s:
        s.bind((ifname,))
        for node in nodes:
            s.send(struct.pack("=IB3x8s", h.cob("sdo_rx", node), 8, data))


def controller_killed(r):
    # Default drive settings (no TCG margins): the SYNC watchdog, 5 periods
    # of 0x1006 = 1000 us (what ftsmc-drive-sim derives from its default
    # rate). 0x1006 starts at 0 (not used) and the test writes 1000 over SDO,
    # as a CANopen master configures it, right before the kill: under TCG a
    # controller stall of more than 5 ms during the run trips the armed
    # watchdog before the kill (seen in most runs), and such a trip does not
    # count. Measured: last SYNC -> EMCY of both drives.
    kSyncPeriodUs = 1000
    rr = r("ctrlkill", ["--exit-on-stop", "--max-runtime", "120", "--sync-period-us", "0"], [], duration=60,
           drive_args=[])
    rr.dump_path = f"{rr.out}/ctrlkill-candump.log"
    dump = capture("ctrlkill-candump", rr.out, rr.ifname)
    # The drives' view for the timing (SJA1000 pair): the SYNC as they
    # received it on can1, their EMCYs as they left. On can0 a SYNC is
    # stamped when its TX-complete echo is served, which a stalled vCPU
    # delays by milliseconds (seen: "2.6 ms" for a 5 ms watchdog).
    peer = capture("ctrlkill-peer-candump", rr.out, rr.drive_ifname) if rr.drive_ifname != rr.ifname else None
    try:
        rr.start_drive()
        ctrl, js = rr.controller("ctrlkill-controller")
        h.check(rr.drive.wait_for("plant started", 60), "drives never ran:\n" + ctrl.text())
        time.sleep(0.3)
        send_1006(rr.ifname, (1, 2), kSyncPeriodUs)
        rr.t_kill = time.time()
        ctrl.signal(signal.SIGKILL)
        ctrl.stop()
        drc = rr.drive.wait(10)
        time.sleep(0.3)
    finally:
        rr.drive.stop()
        dump.stop()
        if peer:
            peer.stop()
    dlog = rr.dlog = rr.drive.text()
    print(dlog[-1500:])
    rr.frames = h.parse_candump(rr.dump_path)
    rr.check_torques()
    if peer:
        rr.frames = h.parse_candump(f"{rr.out}/ctrlkill-peer-candump.log")
    t_kill = rr.t_kill
    # --exit-on-stop: the drive sim exits 3 once both drives stopped after
    # running; a drive that never stops (or never ran) does not exit.
    h.check(drc == 3, f"drive sim exit {drc}: expected 3 (both drives stopped after running)")
    em = [(t, cid, d) for t, _, cid, d in rr.frames if cid in EMCY.values()]
    h.check({cid for _, cid, _ in em[:2]} == set(EMCY.values()), f"EMCYs {em}")
    t_em = max(t for t, _, _ in em[:2])
    # A trip on a controller stall before the kill is a reaction to a SYNC
    # gap, but not to the kill: it does not pass (the capture and the kill
    # time are on the guest's one realtime clock).
    h.check(min(t for t, _, _ in em[:2]) >= t_kill,
            f"the drives quick-stopped {(t_kill - min(t for t, _, _ in em[:2])) * 1000:.1f} ms before the "
            f"kill (a controller stall): the kill was not what stopped them")
    for node in (1, 2):
        h.check(any(cid == h.cob("sdo_tx", node) and d.upper().startswith("60061000") for _, _, cid, d in rr.frames),
                f"node {node} did not acknowledge 0x1006 = {kSyncPeriodUs} (the request lost: not armed)")
        h.check(f"node {node}: quick stop: SYNC lost" in dlog, f"node {node} did not quick-stop on SYNC loss")
    for _, _, d in em[:2]:
        h.check(d[2:4] + d[0:2] == "8100" and d[8:10] == "07", f"EMCY {d}: expected 0x8100 reason 7 (SYNC lost)")
    syncs = [t for t, _, cid, _ in rr.frames if cid == SYNC and t < t_em]
    # The drives answer every SYNC they process, in order, with one TPDO1
    # each (operational from before the first SYNC): the n-th TPDO1 answers
    # the n-th SYNC, so with n TPDO1s before the EMCY (plus any the port
    # refused) the n-th SYNC is the last one they had when they decided; the
    # EMCY leaves at or after the decision. SYNCs after it reached the
    # socket too late (a stall between the drive's read and its check, or
    # its flush: seen 0.3-2 ms before the EMCY).
    n_tpdo = sum(1 for t, _, cid, _ in rr.frames if cid == TPDO[1] and t < t_em)
    n_tpdo += h.tpdo1_dropped(dlog, 0)
    first_tpdo = min(t for t, _, cid, _ in rr.frames if cid == TPDO[1])
    h.check(syncs and syncs[0] < first_tpdo, "a TPDO1 before the first SYNC")
    dt_ms = (t_em - syncs[-1]) * 1000
    h.check(1 <= n_tpdo <= len(syncs), f"{n_tpdo} TPDO1s for {len(syncs)} SYNCs")
    gap_ms = (t_em - syncs[n_tpdo - 1]) * 1000
    # The watchdog compares `now - last SYNC > 5 ms` at each poll of the
    # drive sim, which wakes at least every kDrivePollMs: by its own clock a
    # drive trips in (5, 5 + kDrivePollMs] ms, later only while the guest
    # does not schedule it (kStallMs: the longest process stall seen in the
    # loaded guest). The exact value is ShippedTimeouts.DeadController...
    # (label unit); this row shows the kill over real sockets.
    kDrivePollMs, kStallMs = 1.0, 440.0
    high_ms = 5.0 + kDrivePollMs + kStallMs
    gaps = [int(g) / 1000 for g in re.findall(r"quick stop: SYNC lost \(no SYNC for (\d+) us", dlog)]
    h.check(len(gaps) == 2 and all(5.0 < g <= high_ms for g in gaps),
            f"SYNC gaps the drives measured: {gaps} ms (watchdog 5 ms, expected in (5, {high_ms}])")
    # From the capture: at least 5 periods after the last SYNC they answered,
    # and at most high_ms after the last SYNC on the bus, plus on the SJA1000
    # pair the drives' TX path (the EMCY waits behind the driver's 10-frame
    # queue; 0.7-1 s stalls seen, HilSja1000TxQueueFull...: kTxStallMs; vcan
    # sends inside the call). There a frame is also stamped as the chip's
    # interrupt thread reads it, which can precede its delivery by
    # milliseconds: that only lengthens both.
    kTxStallMs = 1000.0 if h.bus() == "sja1000" else 0.0
    h.check(gap_ms >= 5.0 and dt_ms <= high_ms + kTxStallMs,
            f"quick stop {gap_ms:.1f} ms after the last SYNC the drives answered, {dt_ms:.1f} ms after "
            f"the last on the bus (expected >= 5 and <= {high_ms + kTxStallMs})")
    report("controller dies (kill -9), default settings",
           f"both drives quick-stop {gap_ms:.1f} ms after the last SYNC they answered ({dt_ms:.1f} ms "
           f"after the last on the bus, {(t_em - t_kill) * 1000:.1f} ms after the kill), gaps "
           f"{gaps[0]:.1f} / {gaps[1]:.1f} ms by their own clocks (EMCY 0x8100 reason 7)")


def sigterm(r):
    # SIGTERM (and SIGINT, the same handler) mid-run: the drives are
    # quick-stopped and the CSV and the summary are whole: every completed
    # cycle is a full row, the summary parses and says why it stopped.
    for sig, tag in ((signal.SIGTERM, "sigterm"), (signal.SIGINT, "sigint")):
        rr = r(tag, [], [], duration=30)
        dump = capture(f"{tag}-candump", rr.out, rr.ifname)
        csv_path = f"{rr.out}/{tag}.csv"
        try:
            rr.start_drive()
            ctrl, js = rr.controller(f"{tag}-controller", extra=["--csv", csv_path])
            h.check(ctrl.wait_for("cyclic exchange starts", 60), "never ran")
            time.sleep(0.5)
            ctrl.signal(sig)
            rc = ctrl.wait(60)
            time.sleep(0.3)
        finally:
            rr.drive.stop()
            dump.stop()
        h.check(rc == 0, f"{tag}: exit {rc}, expected 0")
        rr.s = h.read_json(js)
        h.check(rr.s["stopped_by_signal"] is True and rr.s["state"] == "stopped", f"{tag}: {rr.s['state']}")
        with open(csv_path) as f:
            lines = f.read().split("\n")
        h.check(lines[-1] == "", f"{tag}: the CSV does not end with a newline")
        rows = [l.split(",") for l in lines[1:-1]]
        h.check(len(rows) == rr.s["cycles_done"] and all(len(x) == 14 for x in rows),
                f"{tag}: {len(rows)} CSV rows for {rr.s['cycles_done']} cycles, or a short row")
        rr.frames = h.parse_candump(f"{rr.out}/{tag}-candump.log")
        rr.check_torques()
        rr.expect_zero_torque_quick_stop_last()
        report(f"{tag} mid-run", f"exit 0, drives quick-stopped, CSV {len(rows)} whole rows, summary whole")


# ---- bus flood (cangen on the same bus) ----------------------------------

def bus_frames(ifname):
    with open(f"/sys/class/net/{ifname}/statistics/rx_packets") as f:
        return int(f.read())


class Flood:
    """cangen processes on the drives' interface (can1 on the SJA1000 pair,
    so the flood crosses the wire to the controller; vcan0 otherwise), no
    gap between frames; -i: ENOBUFS is a retry for it too."""

    # vcan: no gap at all (as fast as the CPU sends). The SJA1000 pair has no
    # bit timing (QEMU passes frames at CPU speed), so there the gap is a
    # saturated 1 Mbit/s bus: 0.125 ms per frame = 8,000 frames/s (an 8-byte
    # frame is 111-135 bit).
    kGapMs = {"vcan": "0", "sja1000": "0.125"}

    def __init__(self, rr, tag, variants, gap=None):
        gap = gap or self.kGapMs[h.bus()]
        self.procs = [h.Proc(f"{tag}-cangen{k}", ["cangen", rr.drive_ifname, "-g", gap, "-i", *v], rr.out)
                      for k, v in enumerate(variants)]
        self.ifname, self.t0, self.n0 = rr.ifname, time.monotonic(), bus_frames(rr.ifname)

    def stop(self):
        self.rate = (bus_frames(self.ifname) - self.n0) / (time.monotonic() - self.t0)
        for p in self.procs:
            h.check(p.p.poll() is None, f"cangen exited early: {p.text()[-300:]}")
            p.stop()
        return self.rate


def flood_run(r, tag, variants, ctrl_extra, duration, drive_extra=(), gap=None, after_start=False,
              dump=False, lost_flags=None):
    """The controller runs while cangen floods (from before its boot, or from
    the start of the cyclic exchange); its CSV (every torque it commanded)
    and summary are returned with the flood's frame rate. dump: a candump
    capture of the controller's interface (not for floods without a gap)."""
    rr = r(tag, list(drive_extra), ctrl_extra, duration=duration)
    # The shipped limit (0) by default: the flood is about lost frames too.
    rr.lost_flags = lost_flags or (lambda d: [])
    csv_path = f"{rr.out}/{tag}.csv"
    cap = capture(f"{tag}-candump", rr.out, rr.ifname) if dump else None
    flood = None
    try:
        rr.start_drive()
        if not after_start:
            flood = Flood(rr, tag, variants, gap)
        ctrl, js = rr.controller(f"{tag}-controller", extra=["--csv", csv_path])
        if after_start:
            h.check(ctrl.wait_for("cyclic exchange starts", 60), "never ran:\n" + ctrl.text())
            flood = Flood(rr, tag, variants, gap)
        rr.rc = ctrl.wait(240)
        rr.clog = ctrl.text()
        time.sleep(0.2)  # the quick stop's frames reach the drives
    finally:
        rate = flood.stop() if flood else 0.0
        rr.drive.stop()
        if cap:
            cap.stop()
    if cap:
        rr.frames = h.parse_candump(f"{rr.out}/{tag}-candump.log")
    rr.dlog = rr.drive.text()
    print(rr.clog[-2000:])
    h.check(rr.rc in (0, 3), f"controller exit {rr.rc} under the flood (a crash?)")
    h.check(os.path.exists(js), "no summary")
    rr.s = h.read_json(js)
    with open(csv_path) as f:
        lines = f.read().split("\n")
    rows = [l.split(",") for l in lines[1:-1]]
    h.check(len(rows) == rr.s["cycles_done"], f"{len(rows)} CSV rows for {rr.s['cycles_done']} cycles")
    lim = rr.torque_limit_Nm
    h.check(rr.s["torque_limit_Nm"] == lim, f"controller ran with limit {rr.s['torque_limit_Nm']}, not {lim}")
    for row in rows:  # u1, u2: what went into the RPDOs
        for u in (float(row[9]), float(row[10])):
            h.check(abs(u) <= lim, f"commanded torque {u} (row's limit {lim}, finite; the arm needs "
                    f"{rr.torque_needed_Nm:.2f} N m)")
    h.check(abs(rr.s["max_abs_u"]) <= lim, f"max |u| {rr.s['max_abs_u']}")
    check_drives_stopped(rr)
    return rr, rows, csv_path, rate


def check_drives_stopped(rr):
    # Neither drive is left applying torque when the controller is gone:
    # the drive sim's exit line names both nodes' CiA 402 states.
    e = h.drive_exit(rr.dlog)
    states = (e.get("node1"), e.get("node2"))
    h.check(None not in states, f"no node states in the drive sim's exit line: {e}")
    h.check("operation_enabled" not in states, f"a drive is still enabled at the end: {states}")


kForeign = [["-e", "-I", "r", "-L", "r", "-D", "r"],      # 29-bit ids, random length and bytes
            ["-I", "7F0", "-L", "r", "-D", "r"]]          # an 11-bit id nothing in the rig uses


def receiver_overran(rr):
    """The SJA1000 pair only: the flood overran the controller's receiver
    (the chip's 5-frame FIFO behind a vCPU the host stalled, or its socket)
    and the controller latched frames_lost with the losses counted. That is
    the defined reaction to a receiver that drops frames; on vcan nothing
    can overrun (the kernel's id filter drops foreign frames before any
    queue) and the flood must be ridden through."""
    lost = rr.s.get("rx_controller_overflows", 0) + rr.s.get("rx_socket_drops", 0)
    if h.bus() == "sja1000" and rr.rc == 3 and rr.s["fault"]["name"] == "frames_lost":
        # Exact where it is exact: the detail is the port's count at the
        # poll that latched (the shipped limit 0: the first poll that saw a
        # loss), which the controller reads in on_fault (rx_lost_at_fault).
        # The summary's counts are final and go on after the latch (the
        # quick stop's polls, the drain): the latched count is at most them.
        at = rr.s["rx_lost_at_fault"]
        h.check(rr.s["fault"]["detail"] == at and 1 <= at <= lost,
                f"frames_lost detail {rr.s['fault']['detail']}: the port had counted {at} losses when it "
                f"latched, {lost} by the end")
        return True
    return False


def flood_foreign(r):
    # Ride through: frames on ids that are not the rig's are dropped by the
    # kernel's CAN_RAW filter (the controller is never woken for them). In
    # lockstep the trajectory must stay bit-identical to ftsmc-sim's through
    # tf = 5 s: the flood changes nothing the controller computes.
    rr, rows, csv_path, rate = flood_run(r, "floodls", kForeign, ["--lockstep", "--feedback-timeout-ms", "10000"],
                                         duration=5.5, drive_extra=["--lockstep", "--position-limit", "1000",
                                                                    "--velocity-limit", "1000"])
    # An overrun receiver (SJA1000 pair only) latches frames_lost and stops:
    # what the controller computed up to there must still be ftsmc-sim's,
    # bit for bit (compared as a prefix); otherwise the whole run.
    overran = receiver_overran(rr)
    if not overran:
        rr.expect_no_fault_summary()
    sim_csv, sim_json = f"{rr.out}/floodls-sim.csv", f"{rr.out}/floodls-sim.json"
    bin_dir = os.path.dirname(os.path.dirname(rr.ctrl_bin))
    rc = os.system(f"{bin_dir}/sim/ftsmc-sim --delay-samples 1 --wire --duration 5.5 --csv {sim_csv} "
                   f"--summary-json {sim_json} {' '.join(rr.law_flags)} > {rr.out}/floodls-sim.log 2>&1")
    h.check(rc == 0, f"ftsmc-sim exit {rc >> 8}")
    if rows:  # an overrun before the first cycle (seen in wait_boot) leaves nothing to compare
        cmp = os.system(f"{sys.executable} {os.path.dirname(os.path.abspath(__file__))}/../hil/compare_csv.py "
                        f"{csv_path} {sim_csv}" + (" --prefix" if overran else ""))
        h.check(cmp == 0, "the flooded lockstep run differs from ftsmc-sim")
    else:
        h.check(overran, "no cycle in the flooded lockstep run")
    if overran:
        report("bus flood, foreign ids", f"SJA1000 at {rate:.0f} frames/s: the controller's receiver "
               f"overran ({rr.s['rx_controller_overflows']} FIFO overruns): frames_lost at cycle "
               f"{rr.s['fault']['cycle']}, " + (f"bit-identical to ftsmc-sim for its {len(rows)} cycles"
               if rows else "before the first cycle") + ", torque within the limit")
        return
    # (The summaries' tracking figures differ by design: the controller's come
    # from its wire measurements, ftsmc-sim's from the true state.)
    ls_rate = rate
    # Real time under the same flood: no fault (TCG margins as elsewhere),
    # the deadline misses are what the flood costs.
    rt, _, _, rate = flood_run(r, "floodrt", kForeign, [], duration=2.0)
    if not receiver_overran(rt):
        rt.expect_no_fault_summary()
    report("bus flood, foreign ids (29-bit random + an unused 11-bit id, no gap)",
           f"ridden through: lockstep bit-identical to ftsmc-sim through tf at {ls_rate:.0f} frames/s "
           f"on the bus, rms e after tf {rr.s['rms_e_after_tf']:.3g} rad; real time at {rate:.0f} frames/s: "
           f"no fault, {rt.s['deadline_misses']} deadline misses in {rt.s['cycles_done']} cycles")


# Faults a frame on one of the rig's own ids can cause: each is a frame the
# controller cannot tell from the drive's own (CANopen has no sender
# authentication), so it stops rather than act on it.
# (law_fault: a plausible but false position can take the error out of the
# law's range.) Not in the set: none of these is invalid_config.
kFloodFaults = {"boot_timeout", "sdo_timeout", "sdo_abort", "mode_not_accepted", "enable_timeout",
                "feedback_missing", "heartbeat_lost", "emcy_received", "malformed_feedback",
                "implausible_feedback", "law_fault", "bus_off", "send_failed", "drive_not_operational",
                "drive_left_operation_enabled", "frames_lost"}


def flood_random(r):
    # Random 11-bit ids, lengths and bytes hit the rig's own COB-IDs (NMT,
    # SYNC, EMCY, TPDOs, heartbeats): the controller latches a fault and
    # quick-stops, or (if no hit mattered) finishes; never a torque above the
    # limit, never a crash.
    faults = []
    for k in range(3):
        rr, rows, _, rate = flood_run(r, f"floodrnd{k}", [["-I", "r", "-L", "r", "-D", "r"]], [], duration=2.0)
        name = rr.s["fault"]["name"]
        h.check(rr.rc == 0 or name in kFloodFaults, f"fault {rr.s['fault']} not one a flood can explain")
        if rr.rc == 3:
            h.check(f"FAULT {rr.s['fault']['code']}" in rr.clog, "fault not logged")
        faults.append(f"{name} at cycle {rr.s['fault']['cycle']}" if rr.rc == 3 else "none")
    report("bus flood, random 11-bit ids (no gap)",
           f"3 runs at ~{rate:.0f} frames/s: {', '.join(faults)}; torque always within the limit")


def flood_spoofed_tpdo(r):
    # Someone else sends on node 1's TPDO1 id (random bytes, the right
    # length), 1,000 frames/s from the start of the cyclic exchange: each is
    # indistinguishable from the drive's frame. A frame that is implausible
    # (a position jump, an impossible speed) latches at once: expected
    # implausible_feedback for node 1 within a cycle of the first such frame
    # in the capture. (Plausible ones the drive's own frame replaces in the
    # cycle, as in the COB-ID row.) The volume of a flood on the rig's own
    # ids is the random-id row's; so this row runs with the mechanism's
    # frames_lost bound (hil_common.frames_lost_flags) with the spoofed
    # frames counted in, as the fault rows.
    rr, rows, _, rate = flood_run(r, "floodspoof", [["-I", "181", "-L", "8", "-D", "r"]], [], duration=3.0,
                                  gap="1", after_start=True, dump=True,
                                  lost_flags=lambda d: h.frames_lost_flags(d, other_frames_per_s=1000.0))
    rr.expect_fault("implausible_feedback", node=1)
    n = find_jump(rr)
    c = rr.reaction_after_frame(n)
    h.check(c <= 1, f"reaction {c} cycles after the first implausible spoofed frame")
    report("spoofed TPDO1 of node 1 (random bytes, 1,000 frames/s)",
           f"implausible_feedback node 1 (detail {rr.s['fault']['detail']}), {c} cycles after the first "
           f"implausible frame")


# The fault matrix, one entry per row: scenario -> (test name, row). CMake
# registers one test of label fault per entry from `hil_fault.py --list` at
# configure time; FaultTableRowsAreTheFaultMatrixScenarios checks the table
# in docs/faults.md against it.
SCENARIOS = {
    "lost_tpdo": ("FaultOneLostTpdoIsHeldThroughByTheNextSync", lost_tpdo),
    "lost_burst": ("FaultLostTpdosUpToTheMissLimitLatchFeedbackMissing", lost_burst),
    "delayed": ("FaultDelayedTpdoIsReplacedByTheOnTimeOne", delayed),
    "duplicated": ("FaultDuplicatedTpdoIsTolerated", duplicated),
    "wrong_dlc": ("FaultTpdoWithWrongDlcIsMalformedFeedbackInItsCycle",
                  corrupt("dlc", 1, "dlc", 4, "malformed_feedback", 2, "TPDO1 with wrong DLC", find_dlc)),
    "garbage": ("FaultTpdoWithGarbageBytesIsImplausibleFeedbackInItsCycle",
                corrupt("garbage", 2, "garbage", None, "implausible_feedback", None,
                        "TPDO1 garbage bytes", find_garbage)),
    "position_jump": ("FaultPositionJumpIsImplausibleFeedbackInItsCycle",
                      corrupt("jump", 1, "jump", 100000, "implausible_feedback", 1,
                              "TPDO1 position jump", find_jump)),
    "foreign_cobid": ("FaultTpdoOnAnotherNodesCobIdIsReplacedByTheOwnFrame", foreign),
    "heartbeat_stop": ("FaultDriveHeartbeatStopIsHeartbeatLostAfterTheTimeout", hbstop),
    "emcy": ("FaultDriveEmcyQuickStopsWithinOneCycle", emcy),
    "reboot": ("FaultDriveRebootIsDriveNotOperationalWithinOneCycle", reboot),
    "preop": ("FaultDriveEnteringPreOperationalQuickStopsItself", preop),
    "sdo_silent": ("FaultSilentSdoServerDuringBootIsAnSdoTimeout", sdo_silent),
    "drive_exit": ("FaultDriveProcessDeathIsFeedbackMissingAfterTheMissLimit", drive_exit),
    "nmt_reset_comm": ("FaultNmtResetCommunicationMidRunQuickStopsTheDrives", nmt_reset_comm),
    "controller_killed": ("FaultDeadControllerIsQuickStoppedBySyncWatchdogWithDefaults", controller_killed),
    "sigterm": ("SignalMidRunQuickStopsAndLeavesWholeCsvAndSummary", sigterm),
    "flood_foreign": ("FaultForeignFloodIsRiddenThroughBitIdenticallyUnlessTheReceiverOverruns", flood_foreign),
    "flood_random": ("FaultFloodOfRandomFramesLatchesAFaultWithTorqueInLimits", flood_random),
    "flood_spoofed_tpdo": ("FaultFloodOfSpoofedTpdo1IsImplausibleFeedbackAtOnce", flood_spoofed_tpdo),
}


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    name = sys.argv[3]
    h.check(name in SCENARIOS, f"no scenario {name!r} (hil_fault.py --list)")
    out = os.path.join(out, "fault")
    os.makedirs(out, exist_ok=True)

    def make(tag, drive_extra, ctrl_extra, duration=2.0, drive_args=None):
        return Run(tag, out, ifname, (ctrl_bin, drive_bin), drive_extra, ctrl_extra, duration,
                   drive_args)
    # The SJA1000 pair loses received frames when the host stalls a vCPU
    # (QEMU fills the chip's 5-frame FIFO without bit timing; the controller
    # counts each overrun). A check that counts the drives' frames in a
    # window (WindowFail) cannot be judged when a frame inside that window
    # was lost: only then is the row run again, up to 3 attempts, and each
    # retry prints a HIL-RETRY line and appends it to OUT/retries.log, which
    # tests/run-all counts per stage against its budget. Any other failure,
    # a loss outside the window, or a loss no capture locates fails at once,
    # and so does the last attempt.
    attempts = 3 if h.bus() == "sja1000" else 1
    for k in range(attempts):
        RX_LOSSES[0] = 0
        LOST_AT[0] = []
        try:
            SCENARIOS[name][1](make)
            return
        except WindowFail as e:
            located = LOST_AT[0]
            inside = losses_in_window(e, located)
            if not inside or k == attempts - 1:
                if located is None:
                    print(f"note: {RX_LOSSES[0]} frames lost at the controller's receiver, not located")
                elif located:
                    print(f"note: frames lost at {', '.join(f'{t:.4f}' for t, _ in located)} s, none in the "
                          f"window")
                raise
            line = (f"HIL-RETRY {name}: attempt {k + 1} failed ({e}) with {len(inside)} of the drives' "
                    f"frames lost inside its window (at {', '.join(f'{t:.4f}' for t in inside)} s)")
            print(line)
            with open(os.path.join(out, "retries.log"), "a") as f:
                f.write(line + "\n")


if __name__ == "__main__":
    if sys.argv[1:] == ["--list"]:
        for scenario, (test, _) in SCENARIOS.items():
            print(f"{scenario}:{test}")
        sys.exit(0)
    h.run_main(main)
