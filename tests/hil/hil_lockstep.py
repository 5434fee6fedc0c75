#!/usr/bin/python3
"""Lockstep equivalence: ftsmc-controller --lockstep + ftsmc-drive-sim
--lockstep over vcan produce the trajectory of ftsmc-sim --delay-samples 1
--wire on the paper's scenario, bit for bit (tolerance 0: both print every
float with %.9g, which round-trips; the same law, codec and plant code run
on the same machine, so any difference is a protocol/timing bug).

The paper's parameters diverge under a one-sample delay (ftsmc-sim reports
error_out_of_range near t = 2.54 s): the controller then latches law_fault
at that very cycle and stops, so its CSV is compared as a prefix and its
fault cycle must equal ftsmc-sim's first_fault_sample.

The drive sim integrates each period ahead of its SYNC (DriveSim::speculate):
every scenario checks from the drive's exit line that the speculated
periods were the ones used (so the identity covers that path), and the bus
tuning runs a second time with --spin-us on both tools (the fastest
configuration in the VM, docs/benchmarks.md): timing must not change a bit.
usage: hil_lockstep.py BIN_DIR OUT_DIR
"""
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h

LAW_FAULT_CODES = {"error_out_of_range": 7, "velocity_out_of_range": 8, "non_finite_torque": 9}


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    # The paper's parameters as printed (diverge under the delay: prefix +
    # fault cycle), v = 20 (meets Theorem 2's bound: all 10001 rows), and the
    # tuning docs/paper-reproduction.md recommends for a bus with one sample
    # of delay (all rows; no chattering).
    # (tag, controller law flags, ftsmc-sim law flags). ftsmc-controller's
    # defaults are the bus tuning (ftsmc-sim's are the paper's): the "bus"
    # scenario gives the controller no law flag at all, so its bit-identity
    # with ftsmc-sim run with the bus tuning proves the controller's defaults.
    spin = ["--spin-us", "1000"]
    bus_tuning = h.bus_tuning(bin_dir)  # law::kBusTuning, from the controller binary
    for tag, claw, slaw, extra in (("paper", ["--paper-params"], [], []),
                                   ("v20", ["--paper-params", "--v", "20"], ["--v", "20"], []),
                                   ("bus", [], bus_tuning, []),
                                   ("bus-spin", [], bus_tuning, spin),
                                   # Delay compensation for the bus's one period: the
                                   # controller's prediction (period from its --rate-hz) is
                                   # ftsmc-sim's (period from its rate), bit for bit.
                                   ("bus-dc", ["--delay-comp", "1"], bus_tuning + ["--delay-comp", "1"], [])):
        scenario(bin_dir, out, ifname, tag, claw, slaw, extra)


def scenario(bin_dir, out, ifname, tag, claw, law, extra):
    dump = h.candump(f"lockstep-{tag}-candump", out, ifname)
    # Drive-side limits wide open: the comparison is about the loop, and
    # ftsmc-sim has no drive limits.
    drive = h.Proc(f"lockstep-{tag}-drive", [f"{bin_dir}/drive_sim/ftsmc-drive-sim", "--iface",
                                      h.peer_iface(),
                                      "--lockstep", "--position-limit", "1000", "--velocity-limit",
                                      "1000", "--max-runtime", "400", *extra], out)
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start:\n" + drive.text())
        bus_csv, bus_json = f"{out}/lockstep-{tag}-bus.csv", f"{out}/lockstep-{tag}-bus.json"
        ctrl = h.Proc(f"lockstep-{tag}-controller", [f"{bin_dir}/controller/ftsmc-controller", "--iface",
                                               ifname, "--lockstep", "--duration", "10",
                                               # TCG margin: a cycle waits 5 s before it counts
                                               # as missed (default 200 ms; a miss breaks the
                                               # bit-identity this test is about)
                                               "--feedback-timeout-ms", "5000", "--csv",
                                               bus_csv, "--summary-json", bus_json, *claw, *extra], out)
        rc = ctrl.wait(300)
        h.check(rc is not None, "controller did not finish in 300 s")
    finally:
        drive.stop()
        dump.stop()
    # exit: syncs=N steps=S (speculated A, redone B): every period was
    # integrated ahead (the first right after the SYNC that started the
    # plant) and none redone (nothing changes the inputs mid-period here).
    e = h.drive_exit(drive.text())
    h.check("speculated" in e, "no speculation counts in the drive sim's exit line")
    steps, spec, redone = int(e["steps"]), int(e["speculated"]), int(e["redone"])
    print(f"drive sim: {steps} plant periods, {spec} speculated, {redone} redone")
    h.check(steps > 0 and spec == steps and redone == 0,
            f"speculation not used for every period: steps {steps}, speculated {spec}, redone {redone}")
    sim_csv, sim_json = f"{out}/lockstep-{tag}-sim.csv", f"{out}/lockstep-{tag}-sim.json"
    for stale in (sim_csv, sim_json):  # a failed run must not leave an old file to compare
        if os.path.exists(stale):
            os.remove(stale)
    sim_log = f"{out}/lockstep-{tag}-sim.log"
    with open(sim_log, "w") as log:
        r = subprocess.run([f"{bin_dir}/sim/ftsmc-sim", "--delay-samples", "1", "--wire", "--duration",
                            "10", "--csv", sim_csv, "--summary-json", sim_json, *law],
                           stdout=log, stderr=subprocess.STDOUT).returncode
    with open(sim_log) as log:
        sim_text = log.read()
    h.check(os.path.exists(sim_json) and os.path.exists(sim_csv),
            f"ftsmc-sim exit {r} without its CSV and summary:\n{sim_text[-1500:]}")
    sim = h.read_json(sim_json)
    bus = h.read_json(bus_json)
    print(f"scenario {tag} {law}:")
    print(f"controller: exit {rc}, cycles {bus['cycles_done']}, fault {bus['fault']}")
    print(f"ftsmc-sim: exit {r}, samples {sim['samples']}, first fault {sim['fault']} "
          f"at sample {sim['first_fault_sample']}")
    # ftsmc-sim exits 0 for a run without a law fault and 1 for one with
    # (after it wrote both files, naming the fault and its sample on stderr);
    # 1 without that line, or any other status, is a run that went wrong.
    if sim["fault"] == "none":
        h.check(r == 0, f"ftsmc-sim exit {r} for a run without a fault:\n{sim_text[-1500:]}")
    else:
        said = f"controller fault '{sim['fault']}' at sample {sim['first_fault_sample']}"
        h.check(r == 1 and said in sim_text, f"ftsmc-sim exit {r}, expected 1 with \"{said}\":\n"
                f"{sim_text[-1500:]}")
    if sim["fault"] == "none":
        h.check(rc == 0 and bus["fault"]["name"] == "none", "controller faulted, ftsmc-sim did not")
        prefix = []
    else:
        h.check(rc == 3, f"controller exit {rc}, expected 3 (law fault latched)")
        h.check(bus["fault"]["name"] == "law_fault", f"controller fault {bus['fault']}")
        h.check(bus["fault"]["detail"] == LAW_FAULT_CODES.get(sim["fault"]),
                f"law fault {bus['fault']['detail']} vs ftsmc-sim {sim['fault']}")
        h.check(bus["fault"]["cycle"] == sim["first_fault_sample"],
                f"fault at cycle {bus['fault']['cycle']}, ftsmc-sim at {sim['first_fault_sample']}")
        h.check(bus["cycles_done"] == sim["first_fault_sample"], "row count != fault sample")
        prefix = ["--prefix"]
    cmp = subprocess.run([sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                       "compare_csv.py"), bus_csv, sim_csv, *prefix])
    h.check(cmp.returncode == 0, "trajectories differ (see above)")


h.run_main(main)
