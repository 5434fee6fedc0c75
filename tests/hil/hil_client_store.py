#!/usr/bin/python3
"""Store and restore across a controller restart, with the host client's
library (host_sim/client/ftsmc_client: the calls behind `ftsmc-client get`,
`set`, `store`, `restore`, made from this process, since each ftsmc-client
start costs seconds to tens of seconds of Python start-up in the VM; the
command itself runs in HilClientCommands... and in the docs walk-through)
against ftsmc-controller --service --lockstep --store FILE and one ftsmc-drive-sim --lockstep that stays up
while three controller processes in turn boot it, each with the same FILE
(an empty file to begin with) and each ended by SIGINT (exit 0):

1. First start: 0x2102:1 (the configuration source) is 1, the defaults
   because the record is empty, and `get law-parameters.v` gives the
   default (the bus tuning's v, as ftsmc-controller --print-defaults
   says). `set law-parameters.v` to another value, `store`.
2. Second start: 0x2102:1 is 0 (the stored record), `get` gives the stored
   v. `restore` (0x1011 "load": the defaults go to the record, in use from
   the next start): v in use is still the stored one.
3. Third start: 0x2102:1 is 0 (the record 0x1011 wrote) and v is the
   default again.

A store that does nothing (no --store on the restarts, or a save that
writes nothing) fails step 2: 0x2102:1 is 1 and v the default.
usage: hil_client_store.py BIN_DIR OUT_DIR
"""
import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_client as c
import hil_common as h

sys.path.insert(0, os.path.join(c.ROOT, "host_sim", "client"))
from ftsmc_client import Controller, SdoError  # noqa: E402
from ftsmc_client import motion  # noqa: E402

# ConfigSource (motion/config.hpp), the value of 0x2102:1.
kSourceStored = 0
kSourceDefaultsEmpty = 1
# The v this test stores: exact in float32 (the read-back equals it) and
# valid (v > 0, ParamStatus 11), not the default.
kStoredV = 21.0
# TCG margins: in a loaded guest (load average 12 on the 2 host cores) a
# process stalled for 1.6-2 s, which tripped the drives' RPDO watchdog
# (500 ms) and the heartbeat consumers of both sides (1000 ms). A cycle waits
# 5 s for both TPDOs before it counts as missed (hil_client.py).
kCtrlMargins = ["--feedback-timeout-ms", "5000", "--hb-timeout-ms", "5000", "--sdo-timeout-ms", "3000"]
kDriveMargins = ["--watchdog-ms", "5000", "--hb-timeout-ms", "5000"]


def default_v(bin_dir):
    """The v ftsmc-controller starts with when no record is loaded: the bus
    tuning's (law::kBusTuning, --print-defaults' flags), not the EDS's
    DefaultValue of 0x2100:8, which is ControlConfig{}'s (the paper's) law."""
    flags = h.bus_tuning(bin_dir)
    return float(flags[flags.index("--v") + 1]) if "--v" in flags else None


def start_controller(cl, name, ctrl_bin, ifname, out, store_args):
    # TCG margins (kCtrlMargins): this test is about the record, not
    # about the timeouts.
    ctrl = h.Proc(name, [ctrl_bin, "--iface", ifname, "--lockstep", "--service", *kCtrlMargins, *store_args], out)
    # The SDO server answers once the CiA 402 walk is done and the first
    # step holds the pose (a few s under TCG).
    end = time.monotonic() + 60
    while True:
        try:
            state = cl.get(motion.STATUSWORD)
        except SdoError as e:
            state = e
        if state == motion.STATE["holding"]:
            return ctrl
        h.check(time.monotonic() < end and ctrl.p.poll() is None,
                f"{name}: the statusword never read holding: {state!r}\n{ctrl.text()[-2000:]}")
        time.sleep(0.2)


def end_controller(ctrl):
    ctrl.signal(signal.SIGINT)
    rc = ctrl.wait(30)
    h.check(rc == 0, f"{ctrl.name} after SIGINT: exit {rc}, expected 0\n{ctrl.text()[-2000:]}")




def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    store = os.path.join(out, "client-store.rec")
    if os.path.exists(store):
        os.remove(store)
    # FTSMC_HIL_STORE_MUTANT=no-store-on-restart: the restarts without
    # --store (what a store that does nothing looks like); the test must fail.
    mutant = os.environ.get("FTSMC_HIL_STORE_MUTANT", "") == "no-store-on-restart"
    v0 = default_v(bin_dir)
    h.check(v0 is not None and v0 != kStoredV, f"the default v is {v0}: expected one, not {kStoredV}")
    drive = h.Proc("store-drive", [drive_bin, "--iface", h.peer_iface(), "--lockstep", "--lockstep-max-rate-hz",
                                   str(c.kLockstepMaxRateHz), *kDriveMargins, "--max-runtime", "900"], out)
    ctrl = None
    cl = Controller(ifname, timeout_s=float(c.kSdoTimeoutS))
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start:\n" + drive.text())
        # 1. Empty record: the defaults; set v and store it.
        ctrl = start_controller(cl, "store-controller-1", ctrl_bin, ifname, out, ["--store", store])
        src = cl.get("0x2102:1")
        h.check(src == kSourceDefaultsEmpty, f"first start on an empty file: 0x2102:1 = {src}, expected 1")
        v = cl.get("law-parameters.v")
        h.check(v == v0, f"first start: v {v}, expected the default {v0}")
        cl.set("law-parameters.v", kStoredV)
        h.check(cl.get("law-parameters.v") == kStoredV, "set v: not read back")
        cl.store()
        end_controller(ctrl)
        print(f"start 1: source 1 (empty), v {v} (the default); set v {kStoredV}, stored")

        # 2. The stored record is loaded; restore writes the defaults.
        ctrl = start_controller(cl, "store-controller-2", ctrl_bin, ifname, out,
                                [] if mutant else ["--store", store])
        src = cl.get("0x2102:1")
        v = cl.get("law-parameters.v")
        h.check(src == kSourceStored, f"restart: 0x2102:1 = {src}, expected 0 (the stored record); v {v}")
        h.check(v == kStoredV, f"restart: v {v}, expected the stored {kStoredV}")
        detail = cl.get("0x2102:2")
        h.check(detail == 0, f"restart: 0x2102:2 = {detail}, expected 0 (the record passed its checks)")
        cl.restore()
        v_after = cl.get("law-parameters.v")
        h.check(v_after == kStoredV, f"after restore: v in use {v_after}, expected {kStoredV} until the next start")
        end_controller(ctrl)
        print(f"start 2: source 0 (stored), v {v}; restore: v in use still {v_after}")

        # 3. The defaults that 0x1011 stored.
        ctrl = start_controller(cl, "store-controller-3", ctrl_bin, ifname, out, ["--store", store])
        src = cl.get("0x2102:1")
        v = cl.get("law-parameters.v")
        h.check(src == kSourceStored, f"after restore and restart: 0x2102:1 = {src}, expected 0 (the defaults' record)")
        h.check(v == v0, f"after restore and restart: v {v}, expected the default {v0}")
        end_controller(ctrl)
        ctrl = None
        print(f"start 3: source 0 (the record 0x1011 wrote), v {v} (the default)")
    except Exception as e:  # a Fail, or the client's SdoError / EdsError
        h.print_log_tails(ctrl, drive)
        if isinstance(e, h.Fail):
            raise
        raise h.Fail(f"{type(e).__name__}: {e}") from e
    finally:
        cl.close()
        if ctrl is not None:
            ctrl.stop()
        drive.stop()


h.run_main(main)
