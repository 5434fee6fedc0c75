#!/usr/bin/python3
"""The host client (host_sim/client/ftsmc-client) against the real
controller: ftsmc-drive-sim --lockstep and ftsmc-controller --service
--lockstep on one bus, one controller process for every step:

1. `status` answers with the state holding (exit 0, one JSON line).
2. Three moves of different amplitudes and durations with `move --wait`:
   each exits 0 with arrived true and |e_at_tf| within the controller's
   arrival tolerance (read with `get limits.arrival-tolerance-rad`); the
   drives' own TPDO1 position counts in a candump capture put both joints
   within that tolerance of the target at the SYNC of tf (the same SYNC for
   both joints, see syncs_and_move_answers()).
3. A move to a target outside the joint limits: exit 4, the abort decoded
   to its sentence on stderr, the state unchanged.
4. `set law-parameters.v` while the arm rests is accepted and reads back
   with `get`; the same write during a move is refused (exit 4, 0x08000022).
5. `stop`: the controller stays alive, parked (`status` answers stopped,
   also after twice the heartbeat timeout), and the drives quick-stop
   (quick stop active, or switch on disabled once the quick stop
   completed); then SIGTERM ends it with exit status 0.
usage: hil_client.py BIN_DIR OUT_DIR
"""
import json
import math
import os
import signal
import struct
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLIENT = os.path.join(ROOT, "host_sim", "client", "ftsmc-client")

# The wire's position unit: 0x6064 in counts of an encoder of 65536 counts
# per turn (WireUnits::encoder_cpr in wire_units.hpp, the drive sim's and
# the controller's default), 2 pi / 65536 = 9.6e-5 rad per count.
kEncoderCpr = 65536
kCountRad = 2.0 * math.pi / kEncoderCpr
# The controller's rate (ControlConfig::rate_hz, the default of both tools):
# the supervisor's period is the float 1/1000.
kRateHz = 1000
# The controller decides arrival in float32 on the same counts (counts times
# the float LSB, minus the float target); this test recomputes it in double.
# The two differ by the float rounding of q and q* (half an ulp each, 2.4e-7
# rad at |q| < 4 rad), so 1e-6 rad covers it and is 1 % of a count: a joint
# one count outside the tolerance still fails.
kFloatSlackRad = 1e-6
# SDO timeout of each client call: the deferred answer to a move comes once
# its torque check ended (51 samples at 8 per cycle: 7 cycles), measured
# 0.2 s after the write under TCG with the client polling (the default
# 0.5 s is close to that); 2 s is well above it and still fails a lost
# answer quickly.
kSdoTimeoutS = "2.0"

# (q1, q2, D): different amplitudes (0.2 .. 0.8 rad from the previous pose)
# and durations, within the joint limits (+-3.5 rad) and the bus tuning's
# torque limit (the admission check accepts them).
MOVES = ((0.3, -0.2, 1.0), (-0.5, 0.4, 2.0), (0.1, 0.15, 1.5))
# SYNCs per second of wall time the drive sim answers at most (see main()).
kLockstepMaxRateHz = 250


def client(*args):
    """Runs ftsmc-client; returns (exit status, its JSON line parsed or None,
    stderr, the number of stdout lines)."""
    p = subprocess.run(["/usr/bin/python3", CLIENT, "--iface", h.iface(), "--timeout", kSdoTimeoutS, *args],
                       capture_output=True, text=True, timeout=120)
    lines = p.stdout.splitlines()
    doc = None
    if len(lines) == 1:
        doc = json.loads(lines[0])
    print(f"ftsmc-client {' '.join(args)}: exit {p.returncode} {p.stdout.strip()} {p.stderr.strip()}")
    return p.returncode, doc, p.stderr, len(lines)


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def tf_cycles(D):
    """Cycles from the arming cycle to the cycle of tf: the supervisor's
    first n with float(n) * period >= tf_s = D, in float32 as it computes
    law_t (supervisor.cpp)."""
    period, tf = f32(1.0 / kRateHz), f32(D)
    n = 0
    while f32(f32(float(n)) * period) < tf:
        n += 1
    return n


def syncs_and_move_answers(frames):
    """Indices into frames of every SYNC and of every accepted answer of the
    controller to a write of 0x2000:1 (the download response 60 00 20 01).

    How the cycle of tf is found: the controller answers the write of
    0x2000:1 in the cycle whose step accepted the move (its torque check
    ended and the law is armed that cycle: answer_command in running.hpp),
    after that cycle's SYNC and TPDOs and before its RPDOs and the next
    SYNC. So the arming cycle k_arm is the last SYNC before the answer; the
    supervisor's tf is the cycle k_arm + tf_cycles(D), one SYNC per cycle
    in lockstep, and it judges arrival on the TPDO1s that answer that
    SYNC."""
    sync, sdo_tx = h.cob("sync"), h.cob("sdo_tx", h.CONTROLLER_NODE)
    syncs = [i for i, f in enumerate(frames) if f[2] == sync]
    answers = [i for i, f in enumerate(frames) if f[2] == sdo_tx and f[3].upper().startswith("60002001")]
    return syncs, answers


def positions_after(frames, syncs, k):
    """Positions (rad) of both drives' TPDO1 between SYNC k and SYNC k+1."""
    tpdo = {h.cob("tpdo1", n): i for i, n in enumerate(h.DRIVE_NODES)}
    end = syncs[k + 1] if k + 1 < len(syncs) else len(frames)
    q = [None, None]
    for f in frames[syncs[k] + 1:end]:
        if f[2] in tpdo:
            counts = struct.unpack("<i", bytes.fromhex(f[3])[:4])[0]
            q[tpdo[f[2]]] = counts * kCountRad
    return q


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    dump = h.candump("client-candump", out, ifname)
    # Wide drive-side limits: the drives' own position/velocity clamps are
    # not what this test is about; the controller's joint limits are.
    # --lockstep-max-rate-hz: unthrottled, the lockstep pair keeps both
    # guest CPUs busy and every ftsmc-client start (Python reading its
    # modules over 9p) took 3 to 78 s, so the test ran 400 s in the
    # sanitized build. At 250 SYNCs/s the pair leaves the CPUs idle most of
    # the time; law time is still one period per SYNC (lockstep), so what
    # is checked does not change, only how fast it runs.
    # --max-runtime 900: above the test's ctest TIMEOUT (600 s,
    # tests/hil/CMakeLists.txt), so the drives never leave before ctest
    # would end the test.
    drive = h.Proc("client-drive", [drive_bin, "--iface", h.peer_iface(), "--lockstep", "--lockstep-max-rate-hz",
                                    str(kLockstepMaxRateHz), "--position-limit", "1000", "--velocity-limit", "1000",
                                    "--max-runtime", "900"], out)
    ctrl = None
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start:\n" + drive.text())
        # TCG margin: a cycle waits 5 s for both TPDOs before it counts as missed
        # (a missed cycle would advance k without a SYNC's measurement).
        ctrl = h.Proc("client-controller", [ctrl_bin, "--iface", ifname, "--lockstep", "--service",
                                            "--feedback-timeout-ms", "5000"], out)
        # The supervisor's first step holds the measured pose: wait for the
        # status to say so (the boot takes a few s under TCG).
        end = time.monotonic() + 60
        while True:
            rc, st, err, nlines = client("status")
            if rc == 0 and st and st["state"] == "holding":
                break
            h.check(time.monotonic() < end and ctrl.p.poll() is None,
                    f"status never answered holding: exit {rc} {st} {err}\n{ctrl.text()[-2000:]}")
            time.sleep(0.5)
        # 1. status: exit 0, one JSON line, holding.
        h.check(nlines == 1, f"status printed {nlines} lines")
        h.check(st["motion-status.statusword"] == 1, f"statusword {st['motion-status.statusword']} != 1 (holding)")

        rc, tol_doc, err, _ = client("get", "limits.arrival-tolerance-rad")
        h.check(rc == 0, f"get tolerance: exit {rc} {err}")
        tol = tol_doc["value"]
        h.check(0 < tol < 0.1, f"arrival tolerance {tol} rad")
        print(f"arrival tolerance {tol} rad ({tol / kCountRad:.1f} counts)")

        # 2. Moves.
        e_at_tf = []
        for q1, q2, D in MOVES:
            rc, r, err, _ = client("move", repr(q1), repr(q2), "--in", repr(D), "--wait")
            h.check(rc == 0, f"move {q1} {q2} in {D}: exit {rc} {err}")
            h.check(r["arrived"] is True and r["state"] == "arrived", f"move {q1} {q2} in {D}: {r}")
            h.check(all(abs(e) <= tol for e in r["e_at_tf"]), f"e_at_tf {r['e_at_tf']} beyond {tol} rad")
            e_at_tf.append(r["e_at_tf"])

        # 3. Refused: q1 above joint[0].max_rad (3.5 rad): 0x06090031.
        rc, before, err, _ = client("status")
        h.check(rc == 0 and before["state"] == "arrived", f"status before the refused move: {before}")
        rc, r, err, _ = client("move", "4.0", "0.0", "--in", "1.0", "--wait")
        h.check(rc == 4, f"move outside the joint limits: exit {rc}, expected 4")
        h.check("refused: 0x06090031 value of parameter written too high (object 0x2000:1)" in err,
                f"refusal on stderr: {err!r}")
        rc, after, err, _ = client("status")
        h.check(rc == 0 and after["state"] == before["state"],
                f"state after the refused move {after['state'] if after else None} != {before['state']}")
        h.check(after["motion-status.last-move-refusal"] == 3,
                f"last move refusal {after['motion-status.last-move-refusal']}, expected 3 (outside the limits)")

        # 4. A law parameter at rest, then during a move. 18.0 is exact in
        # float32, so the read-back equals it.
        rc, r, err, _ = client("set", "law-parameters.v", "18.0")
        h.check(rc == 0 and r["value"] == 18.0, f"set v at rest: exit {rc} {r} {err}")
        rc, r, err, _ = client("get", "law-parameters.v")
        h.check(rc == 0 and r["value"] == 18.0, f"get v: exit {rc} {r} {err}")
        # 60 s (duration_max_s): lockstep runs up to kLockstepMaxRateHz
        # cycles/s, and each ftsmc-client start under TCG takes seconds, so
        # a shorter move could arrive before the set lands.
        rc, r, err, _ = client("move", "0.2", "0.2", "--in", "60")
        h.check(rc == 0 and r["state"] == "moving", f"long move: exit {rc} {r} {err}")
        rc, r, err, _ = client("set", "law-parameters.v", "17.0")
        h.check(rc == 4 and "refused: 0x08000022 data cannot be transferred or stored to the application "
                "because of the present device state (object 0x2100:8)" in err,
                f"set v during a move: exit {rc}, {err!r}")
        # The refusal was the supervisor's "configuration while moving"
        # (CommandRefusal 5), not another state's.
        rc, st, err, _ = client("status")
        h.check(rc == 0 and st["motion-status.last-command-refusal"] == 5 and st["state"] == "moving",
                f"status after the refused set: {st}")
        rc, r, err, _ = client("get", "law-parameters.v")
        h.check(rc == 0 and r["value"] == 18.0, f"v after the refused write: {r}")
        rc, r, err, _ = client("hold")
        h.check(rc == 0, f"hold: exit {rc} {err}")
        rc, st, err, _ = client("status")
        h.check(rc == 0 and st["state"] == "holding", f"status after hold: {st}")

        # 5. Stop: the run goes on, parked; SIGTERM ends it.
        rc, r, err, _ = client("stop")
        h.check(rc == 0 and r == {"done": "stop"}, f"stop: exit {rc} {r} {err}")
        # Longer than the controller's heartbeat timeout (1 s) twice over: a
        # parked task that stopped watching or answering would show by then.
        time.sleep(2.5)
        h.check(ctrl.p.poll() is None, f"controller exited after stop: {ctrl.p.poll()}\n{ctrl.text()[-2000:]}")
        rc, st, err, _ = client("status")
        h.check(rc == 0 and st["state"] == "stopped", f"status after stop: exit {rc} {st} {err}")
        h.check(ctrl.p.poll() is None, f"controller exited after stop: {ctrl.p.poll()}\n{ctrl.text()[-2000:]}")
        ctrl.signal(signal.SIGTERM)
        crc = ctrl.wait(60)
        h.check(crc == 0, f"controller after SIGTERM: exit {crc}, expected 0\n{ctrl.text()[-2000:]}")
    except h.Fail:
        # What both processes said last: a failure names its cause (a fault,
        # an exit, the drives' runtime bound) without the logs of the stage.
        h.print_log_tails(ctrl, drive)
        raise
    finally:
        if ctrl is not None:
            ctrl.stop()
        drive.stop()
        dump.stop()

    frames = h.parse_candump(os.path.join(out, "client-candump.log"))
    syncs, answers = syncs_and_move_answers(frames)
    # The accepted controlword writes, in order: the three moves, the long
    # move, the hold, the stop (the refused move answered with an abort).
    h.check(len(answers) == len(MOVES) + 3, f"{len(answers)} accepted answers to 0x2000:1, expected {len(MOVES) + 3}")
    for (q1, q2, D), a, e_ctrl in zip(MOVES, answers, e_at_tf):
        k_arm = max(i for i, s in enumerate(syncs) if s < a)
        k_tf = k_arm + tf_cycles(D)
        h.check(k_tf < len(syncs), f"the capture ends before the SYNC of tf of the move to {q1} {q2}")
        q = positions_after(frames, syncs, k_tf)
        h.check(None not in q, f"SYNC {k_tf}: TPDO1 missing: {q}")
        e = [q[0] - q1, q[1] - q2]
        print(f"move to ({q1}, {q2}) in {D} s: armed at SYNC {k_arm}, tf at SYNC {k_tf} "
              f"(+{tf_cycles(D)}), error at tf from the drives' TPDO1 {e[0]:+.6f} {e[1]:+.6f} rad")
        h.check(all(abs(x) <= tol + kFloatSlackRad for x in e),
                f"move to ({q1}, {q2}): at the SYNC of tf the drives are at {q}, error {e} beyond {tol} rad")
        # The controller's e_at_tf is the error it measured at that SYNC:
        # the same counts, so equal to the float rounding. Near tf the joints
        # creep by one count (9.6e-5 rad) every few cycles, so this pins the
        # cycle to within a few SYNCs only (on a passing run's capture: the
        # SYNC 5 before or after fails it, the one next to it does not).
        h.check(all(abs(x - y) <= kFloatSlackRad for x, y in zip(e, e_ctrl)),
                f"move to ({q1}, {q2}): the error at SYNC {k_tf} {e} is not the controller's e_at_tf {e_ctrl}")
    # The stop quick-stops the drives: the controller's last RPDO1 to each
    # carries zero torque and the CiA 402 quick stop command (0x6040 with
    # bit 1 set and bit 2 clear: 0x0002); each drive went from operation
    # enabled to quick stop active at the stop (its log), and ended with
    # torque off: still quick stop active, or switch on disabled once its
    # quick stop completed (CiA 402 transition 12: the parked controller's
    # stop() at SIGTERM sends the quick stop again with a SYNC). Its exit
    # line says which; no TPDO2 reports it on the bus.
    e = h.drive_exit(drive.text())
    dlog = drive.text()
    for n in h.DRIVE_NODES:
        rp = [bytes.fromhex(f[3]) for f in frames if f[2] == h.cob("rpdo1", n)]
        h.check(rp, f"node {n}: no RPDO1 captured")
        torque = int.from_bytes(rp[-1][:2], "little", signed=True)
        cw = int.from_bytes(rp[-1][2:4], "little")
        h.check(torque == 0 and (cw & 0x0006) == 0x0002,
                f"node {n}: last RPDO1 torque {torque}, controlword 0x{cw:04X}: not a quick stop")
        h.check(f"node {n}: operation_enabled -> quick_stop_active" in dlog,
                f"node {n}: the drive never entered quick stop active from operation enabled")
        h.check(e.get(f"node{n}") in ("quick_stop_active", "switch_on_disabled"),
                f"node {n} ended in {e.get(f'node{n}')}, not quick stop active or switch on disabled")
        print(f"node {n}: last RPDO1 torque 0 controlword 0x{cw:04X}; drive quick-stopped, ended {e.get(f'node{n}')}")


if __name__ == "__main__":
    h.run_main(main)
