#!/usr/bin/python3
"""A commanded run over the bus and its in-process twin: ftsmc-drive-sim
--lockstep and ftsmc-controller --service --lockstep --csv --script-out on
one bus, commanded by a CANopen master in this process (host_sim/client's
Controller, imported once: no process start between commands):

1. a move, and a second move that re-targets it mid-move (issued once the
   first has less than half its duration left);
2. a hold while the second move runs, then a configuration write at rest
   (law-parameters.v, which re-arms the hold with the new law);
3. a move refused by admission (q1 outside the joint limits: 0x06090031);
4. a move that arrives (waited for);
5. SIGINT: the controller exits 0, its CSV and its recorded script written.

Then ftsmc-sim --script on the recorded script with the rig's flags
(--delay-samples 1 --wire, the bus tuning the controller defaults to):
its CSV equals the controller's bit for bit (compare_csv.py, tolerance 0)
over every cycle, the supervisor's columns included; its summary gives the
refused move 0x06090031 and the others accepted. The same script with the
re-targeting move one cycle later must differ (the comparison can fail).
usage: hil_service_script.py BIN_DIR OUT_DIR
"""
import json
import os
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "host_sim", "client"))
from ftsmc_client import motion  # noqa: E402
from ftsmc_client.controller import Controller  # noqa: E402
from ftsmc_client.sdo import SdoAbort  # noqa: E402

COMPARE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "compare_csv.py")
# SYNCs per second of wall time the drive sim answers at most: leaves the
# guest CPUs to this process's SDO polling (see hil_client.py). Law time is
# one period per SYNC (lockstep) whatever this rate.
kLockstepMaxRateHz = 250
# The moves (q1, q2, D): within the joint limits (+-3.5 rad) and the bus
# tuning's torque limit; the refused one has q1 above joint[0].max_rad.
MOVE_1 = (0.3, -0.2, 2.0)
MOVE_2 = (-0.2, 0.3, 1.5)
REFUSED = (4.0, 0.0, 1.0)
MOVE_3 = (0.1, 0.15, 1.0)
# A configuration write at rest; 18.0 is exact in float32 (the read-back
# equals it) and differs from the bus tuning's 19.5.
kSetName, kSetValue = "law-parameters.v", 18.0
kAbortTooHigh = 0x06090031  # docs/motion.md, "SDO abort codes": outside the joint limits


def wait_until(what, cond, ctrl, timeout_s=120):
    end = time.monotonic() + timeout_s
    while not cond():
        h.check(time.monotonic() < end and ctrl.p.poll() is None,
                f"{what}: not within {timeout_s} s\n{ctrl.text()[-2000:]}")
        time.sleep(0.02)


def run_sim(bin_dir, script, csv, js, law):
    r = subprocess.run([f"{bin_dir}/sim/ftsmc-sim", "--script", script, "--delay-samples", "1", "--wire",
                        "--csv", csv, "--summary-json", js, *law], capture_output=True, text=True, timeout=120)
    h.check(r.returncode == 0, f"ftsmc-sim --script {script}: exit {r.returncode}\n{r.stderr[-1500:]}")


def compare(a, b):
    r = subprocess.run(["/usr/bin/python3", COMPARE, a, b], capture_output=True, text=True, timeout=120)
    print(r.stdout.strip())
    return r.returncode


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    bus_csv = os.path.join(out, "service-script-controller.csv")
    script = os.path.join(out, "service-script.txt")
    for p in (bus_csv, script):
        if os.path.exists(p):
            os.remove(p)
    drive = h.Proc("service-script-drive", [drive_bin, "--iface", h.peer_iface(), "--lockstep",
                                            "--lockstep-max-rate-hz", str(kLockstepMaxRateHz),
                                            "--position-limit", "1000", "--velocity-limit", "1000",
                                            "--max-runtime", "600"], out)
    ctrl = None
    c = None
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start:\n" + drive.text())
        ctrl = h.Proc("service-script-controller", [ctrl_bin, "--iface", ifname, "--lockstep", "--service",
                                                    "--feedback-timeout-ms", "5000", "--csv", bus_csv,
                                                    "--script-out", script], out)
        c = Controller(h.iface(), timeout_s=2.0)

        def state():
            try:
                return c.get(motion.STATUSWORD)
            except Exception:  # noqa: BLE001 - not booted yet: no answer
                return None

        def left():
            return c.get(motion.TIME_LEFT)

        wait_until("holding after the boot", lambda: state() == motion.STATE["holding"], ctrl)
        r = c.move_to(MOVE_1[:2], MOVE_1[2])
        h.check(r["state"] == "moving", f"move 1: {r}")
        wait_until("move 1 past half its duration", lambda: left() < MOVE_1[2] / 2, ctrl)
        r = c.move_to(MOVE_2[:2], MOVE_2[2])
        h.check(r["state"] == "moving", f"move 2 (re-target): {r}")
        h.check(left() > MOVE_1[2] / 2, "move 2 did not re-arm: its time left is move 1's")
        wait_until("move 2 past half its duration", lambda: left() < MOVE_2[2] / 2, ctrl)
        c.hold()
        h.check(state() == motion.STATE["holding"], f"state after hold: {state()}")
        c.set(kSetName, kSetValue)
        h.check(c.get(kSetName) == kSetValue, f"{kSetName} after the write: {c.get(kSetName)}")
        try:
            c.move_to(REFUSED[:2], REFUSED[2])
            h.check(False, "the move outside the joint limits was accepted")
        except SdoAbort as e:
            h.check(e.code == kAbortTooHigh, f"refused move: abort 0x{e.code:08X}, expected 0x{kAbortTooHigh:08X}")
        r = c.move_to(MOVE_3[:2], MOVE_3[2], wait=True)
        h.check(r["arrived"] is True, f"move 3: {r}")
        ctrl.signal(signal.SIGINT)
        crc = ctrl.wait(60)
        h.check(crc == 0, f"controller after SIGINT: exit {crc}\n{ctrl.text()[-2000:]}")
    except h.Fail:
        h.print_log_tails(ctrl, drive)
        raise
    finally:
        if c is not None:
            c.close()
        if ctrl is not None:
            ctrl.stop()
        drive.stop()

    with open(script) as f:
        text = f.read()
    print("recorded script:\n" + text)
    lines = [ln.split() for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    ops = [ln[1] for ln in lines]
    h.check(ops == ["move", "move", "hold", "set", "move", "move", "end"], f"recorded commands {ops}")

    sim_csv = os.path.join(out, "service-script-sim.csv")
    sim_json = os.path.join(out, "service-script-sim.json")
    law = h.bus_tuning(bin_dir)
    run_sim(bin_dir, script, sim_csv, sim_json, law)
    h.check(compare(bus_csv, sim_csv) == 0, "ftsmc-sim --script differs from the controller's run")
    with open(sim_json) as f:
        outcomes = [o["outcome"] + ("" if o["outcome"] != "refused" else " " + o["abort"])
                    for o in json.load(f)["commands"]]
    h.check(outcomes == ["accepted"] * 4 + [f"refused 0x{kAbortTooHigh:08X}", "accepted"],
            f"ftsmc-sim's outcomes {outcomes}")

    # The comparison can fail: the re-targeting move one cycle later.
    shifted = os.path.join(out, "service-script-shifted.txt")
    moves = 0
    with open(shifted, "w") as f:
        for ln in text.splitlines():
            w = ln.split()
            if len(w) > 1 and w[1] == "move":
                moves += 1
                if moves == 2:
                    w[0] = str(int(w[0]) + 1)
                    ln = " ".join(w)
            f.write(ln + "\n")
    shifted_csv = os.path.join(out, "service-script-shifted.csv")
    run_sim(bin_dir, shifted, shifted_csv, os.path.join(out, "service-script-shifted.json"), law)
    h.check(compare(bus_csv, shifted_csv) != 0, "a script with the re-target one cycle later compares equal")


h.run_main(main)
