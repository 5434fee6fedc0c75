#!/usr/bin/python3
"""One move in real time: ftsmc-drive-sim and ftsmc-controller --service
without --lockstep (1 kHz from the monotonic clock, the plant integrating
the measured time between SYNCs), both on vCPU 0 under SCHED_FIFO as
hil_realtime.py runs them, and the client's `move --wait` (the library's
Controller.move_to(q, D, wait=True), from this process: an ftsmc-client
start costs seconds of Python start-up in the VM):

- exit 0, arrived true, state "arrived", and |e_at_tf| of both joints
  within the controller's arrival tolerance (0x2101:8, read with `get`):
  the controller judges arrival on its own cycle of tf, so this is its
  claim;
- the drives' own TPDO1 positions (a candump capture), the last ones
  before the status read after the move said arrived (not those after
  SIGINT: the quick stop drops the torque and the arm falls), within the
  same tolerance of the
  target (plus the float rounding of the comparison, see hil_client.py):
  the arm is where the controller says; a controller that reports arrival
  without moving (error 0.5 rad) fails here;
- the controller is still running without a fault, and SIGINT ends it
  with exit 0.

Why the controller's tolerance holds in real time (not loosened): once
the NTSMC holds q* at rest, the error sits at the boundary layer's
equilibrium against the model error, which hil_realtime.py measures at
1.6e-3 / 2.4e-3 rad on the moving paper trajectory; real time adds the
drive's integration of the wall time between SYNCs (jitter, 2.6 % of it
there) and the ringing after a guest stall (decays in 30 ms), both below
the 0.01 rad tolerance on a quiet host. A stall near tf is what can take
the error at tf past it (the drive integrates the whole stall on one held
torque): then the move is reported deadline missed and the test fails, a
real-time failure from load, not a loosened bound. A lost cycle does not move tf (the supervisor's
time is the cycle index times the period).
usage: hil_client_realtime.py BIN_DIR OUT_DIR
"""
import os
import re
import signal
import struct
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_client as c
import hil_common as h

sys.path.insert(0, os.path.join(c.ROOT, "host_sim", "client"))
from ftsmc_client import Controller, SdoError  # noqa: E402
from ftsmc_client import motion  # noqa: E402

# (q1, q2, D): 0.3 / 0.2 rad from the rest pose in 1 s, within the joint
# limits and the admission check's torque limit (the lockstep test's first
# move).
MOVE = (0.3, -0.2, 1.0)


def last_positions(frames, t_end):
    """The last TPDO1 position (rad) of each drive in the capture up to
    t_end (candump's timestamps and time.time() are the same guest clock)."""
    tpdo = {h.cob("tpdo1", n): i for i, n in enumerate(h.DRIVE_NODES)}
    q = [None, None]
    for f in frames:
        if f[2] in tpdo and f[0] <= t_end:
            q[tpdo[f[2]]] = struct.unpack("<i", bytes.fromhex(f[3])[:4])[0] * c.kCountRad
    return q


def starvation(log):
    """What the controller's last line says of the guest: the periods it
    completed against those it missed (a tick without a cycle)."""
    m = re.search(r"(\d+) cycles; .*missed ticks (\d+)\)", log)
    if not m:
        return "the controller's cycle counts: not in its log"
    done, missed = int(m.group(1)), int(m.group(2))
    return (f"the controller completed {done} of {done + missed} periods ({done / max(1, done + missed):.0%}); "
            "hil_realtime.py judges no tracking below 50 % (a starved guest)")


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    dump = h.candump("client-rt-candump", out, ifname)
    pin = h.pinned_fifo()
    # TCG margins as in hil_realtime.py: wide watchdogs and miss limit (this
    # test is about the move; the fault matrix is about the timeouts).
    drive = h.Proc("client-rt-drive", [*pin, drive_bin, "--iface", h.peer_iface(), "--sync-timeout-periods", "3000",
                                       "--watchdog-ms", "3000", "--hb-timeout-ms", "3000", "--position-limit", "1000", "--velocity-limit",
                                       "1000", "--max-runtime", "300"], out)
    ctrl = None
    q1, q2, D = MOVE
    cl = Controller(ifname, timeout_s=float(c.kSdoTimeoutS))
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start:\n" + drive.text())
        ctrl = h.Proc("client-rt-controller", [*pin, ctrl_bin, "--iface", ifname, "--service", "--rate-hz",
                                               str(c.kRateHz), "--miss-limit", "200", "--hb-timeout-ms", "3000",
                                               "--sdo-timeout-ms", "3000"], out)
        end = time.monotonic() + 60
        while True:
            try:
                state = cl.get(motion.STATUSWORD)
            except SdoError as e:
                state = e
            if state == motion.STATE["holding"]:
                break
            h.check(time.monotonic() < end and ctrl.p.poll() is None,
                    f"the statusword never read holding: {state!r}\n{ctrl.text()[-2000:]}")
            time.sleep(0.2)
        tol = cl.get("limits.arrival-tolerance-rad")
        h.check(0 < tol < 0.1, f"arrival tolerance {tol}")
        r = cl.move_to((q1, q2), D, wait=True)
        h.check(r["arrived"] is True and r["state"] == "arrived", f"move {q1} {q2} in {D}: {r}")
        e = r["e_at_tf"]
        h.check(all(abs(x) <= tol for x in e), f"e_at_tf {e} beyond {tol} rad")
        st = cl.status()
        t_arrived = time.time()
        h.check(st["state"] == "arrived" and st["motion-status.fault-code"] == 0, f"status after the move: {st}")
        h.check(ctrl.p.poll() is None, f"the controller exited\n{ctrl.text()[-2000:]}")
        ctrl.signal(signal.SIGINT)
        crc = ctrl.wait(30)
        h.check(crc == 0, f"controller after SIGINT: exit {crc}\n{ctrl.text()[-2000:]}")
        print(f"real time: move to ({q1}, {q2}) in {D} s arrived, e_at_tf {e[0]:+.6f} {e[1]:+.6f} rad "
              f"(tolerance {tol} rad), t_tf {r['t_tf']:.3f} s on the host clock")
    except Exception as e:  # a Fail, or the client's SdoError / Refused
        if ctrl is not None:
            # SIGTERM first: the controller's last lines say how many cycles
            # the guest lost (deadline misses, missed ticks, latency).
            ctrl.stop()
            print(starvation(ctrl.text()), file=sys.stderr)
        h.print_log_tails(ctrl, drive)
        if isinstance(e, h.Fail):
            raise
        raise h.Fail(f"{type(e).__name__}: {e}") from e
    finally:
        cl.close()
        if ctrl is not None:
            ctrl.stop()
        drive.stop()
        dump.stop()
    q = last_positions(h.parse_candump(os.path.join(out, "client-rt-candump.log")), t_arrived)
    h.check(None not in q, f"no TPDO1 of a drive in the capture: {q}")
    err = [q[0] - q1, q[1] - q2]
    h.check(all(abs(x) <= tol + c.kFloatSlackRad for x in err),
            f"the drives' last positions {q}: error {err} beyond {tol} rad; {starvation(ctrl.text())}")
    print(f"the drives' last TPDO1 before the status read arrived: error {err[0]:+.6f} {err[1]:+.6f} rad")
    # What real time did to the run (the controller's log line, if any).
    for line in ctrl.text().splitlines()[-6:]:
        print("controller:", line)


h.run_main(main)
