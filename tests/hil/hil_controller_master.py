#!/usr/bin/python3
"""The generic CiA 301 master of hil_conformance.py (plain AF_CAN socket,
expedited SDO, nothing known but the EDS) against the controller, node 127,
in service mode (ftsmc-controller --service --lockstep, its configuration
record in memory) with ftsmc-drive-sim --lockstep: every object of
host_sim/controller/ftsmc-controller.eds.

Reads: every entry answers with the size of its DataType. Its value is the
EDS's DefaultValue except where the EDS's value cannot hold at boot:
- PDO-mappable entries (process data: what the PDOs carry this cycle);
- 0x2001:1.. (motion status): the supervisor's state, holding (1) once it
  runs, and what the last command left;
- 0x2102:1..2 (configuration source): what start() found in the store
  (here the in-memory store, empty: 1), not a configuration value;
- the law parameters that ftsmc-controller's default law changes: the EDS
  carries ControlConfig{}'s law (the paper's parameters), ftsmc-controller
  starts from law::kBusTuning, which `--print-defaults` lists as law flags
  (--v, --eps, --layer-dt, --ntsmc-layer). Those entries must equal the
  flags' values (a numeric flag), every other 0x2100 entry the EDS.
A ro/const entry refuses a write with 0x06010002, the sub-index past the
last aborts 0x06090011, a missing object 0x06020000.

Writes, in an order that leaves the law and the state as they were:
1. The configuration (0x2100, 0x2101) while holding: each REAL32 is written
   with a valid neighbour (x (1 + 2^-8), or x (1 - 2^-8) when that one is
   refused) and read back, then its own value back; an INTEGER32/UNSIGNED8
   gets its own value back. Then each gets an invalid value: NaN for every
   REAL32 (non-finite: 0x06090030, NAN_ABORT for the two fields whose
   status covers non-finite values) and, per entry, the out-of-range value
   of OUT_OF_RANGE with the abort code docs/motion.md's tables give; after
   each refusal the value reads back unchanged.
2. The command arguments 0x2000:2..4: a value read back; NaN refused with
   0x06090030 (CommandRefusal 2), the value unchanged.
3. 0x1010:1 "save" and 0x1011:1 "load" accepted, another signature refused
   with 0x08000020; both read 1.
4. 0x2000:1 last (it executes commands): an unknown command 0xFFFF refused
   with 0x06090030 (CommandRefusal 1); "hold" (2) accepted, the statusword
   still holding.
usage: hil_controller_master.py BIN_DIR OUT_DIR
"""
import math
import os
import struct
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h
import hil_conformance as conf

HERE = os.path.dirname(os.path.abspath(__file__))
EDS = os.path.join(HERE, "..", "..", "host_sim", "controller", "ftsmc-controller.eds")
NODE = h.CONTROLLER_NODE
REAL32 = 0x8
SIZES = dict(conf.SIZES)
SIZES[REAL32] = 4
kSdoTimeoutS = 5.0  # a write of 0x2000:1 is answered once the cycle decided (lockstep under TCG)
kLockstepMaxRateHz = 250  # as hil_client.py: leaves the guest CPUs to the master
# TCG margins on the drives (--watchdog-ms, --hb-timeout-ms 5000) and the
# lockstep cycle (--feedback-timeout-ms 5000, as hil_client.py): a loaded
# guest stalled a process for 1.6 s, which the 500 ms RPDO watchdog and the
# 1000 ms heartbeat consumer latch. The controller's own heartbeat consumer
# keeps its default: --hb-timeout-ms is 0x1016, which this test compares
# with the EDS (with 5000 it fails on 0x1016:1).

kAbortReadOnly = 0x06010002
kAbortNoSub = 0x06090011
kAbortNoObject = 0x06020000
kAbortInvalid = 0x06090030      # invalid value (non-finite, unknown command, ...)
kAbortHigh = 0x06090031
kAbortLow = 0x06090032
kAbortMaxBelowMin = 0x06090036
kAbortIncompatible = 0x06040043
kAbortNotStored = 0x08000020    # 0x1010 / 0x1011 wrong signature
kSave, kLoad = 0x65766173, 0x64616F6C  # "save", "load" (CiA 301)
kHold = 2                       # motion::Command::kHold
kHolding = 1                    # motion::MotionState::kHolding

# ParameterName -> (an out-of-range value, the abort docs/motion.md's
# ParamStatus / LimitsStatus tables give for it), at the defaults of the
# other fields.
OUT_OF_RANGE = {
    "n": (0.5, kAbortLow),                    # 2/3 n not above 1/2
    "T_s": (-1.0, kAbortLow),                 # 4 T not positive
    "tf_s": (2000.0, kAbortHigh),             # 18 tf above 1000 s
    "beta_p1": (2, kAbortInvalid),            # 6 beta p1 not positive odd
    "beta_p2": (4, kAbortInvalid),            # 7 beta p2 not positive odd
    "K": (-1.0, kAbortLow),                   # 9
    "eps": (-1.0, kAbortLow),                 # 10
    "v": (-1.0, kAbortLow),                   # 11 v not positive
    "ntsmc_layer": (200, kAbortInvalid),      # 17 unknown NTSMC layer
    "ntsmc_eps": (-1.0, kAbortLow),           # 21 ntsmc_eps negative
    "delay_periods": (1000, kAbortHigh),      # 19 above the range
    "nominal.m1_kg": (-1.0, kAbortLow),       # 12 nominal model
    "nominal.m2_kg": (0.0, kAbortLow),
    "nominal.l1_m": (-1.0, kAbortLow),
    "nominal.l2_m": (0.0, kAbortLow),
    "nominal.g_mps2": (-1.0, kAbortLow),
    "max_abs_velocity_radps": (-1.0, kAbortLow),  # 15
    "tau_min_s": (100.0, kAbortIncompatible),     # 13 tau_min not in (0, tf - T)
    "joint[0].min_rad": (3.6, kAbortMaxBelowMin),  # 2 joint range empty (max 3.5)
    "joint[0].max_rad": (20.0, kAbortHigh),        # 3 beyond +10 rad
    "joint[1].min_rad": (-20.0, kAbortLow),        # 3 beyond -10 rad
    "joint[1].max_rad": (-3.6, kAbortMaxBelowMin),
    "duration_min_s": (0.01, kAbortLow),           # 4 D_min below 0.05 s
    "duration_max_s": (2000.0, kAbortHigh),        # 6 D_max above 1000 s
    "torque_limit_Nm": (-1.0, kAbortLow),          # 7
    "arrival_tolerance_rad": (0.0, kAbortLow),     # 8 tolerance not positive
}


# NaN gives ParamStatus 1 (non-finite: 0x06090030) except where law.hpp
# gives the field a status of its own "also when not finite": period_s
# (20) and ntsmc_eps (21), whose abort goes by the side of the value
# written (motion_aborts.hpp side_of: NaN is neither above nor below 0, the
# side of 0): 21 has one code, 0x06090032; 20 at zero is the docs' "period
# 0 with delay compensation", 0x06040043.
NAN_ABORT = {"period_s": kAbortIncompatible, "ntsmc_eps": kAbortLow}


def f32_bits(x):
    return struct.unpack("<I", struct.pack("<f", x))[0]


def bits_f32(b):
    return struct.unpack("<f", struct.pack("<I", b))[0]


def eds_default(sec, dt):
    """The DefaultValue as raw bits of its DataType (REAL32: decimal text)."""
    text = sec["DefaultValue"]
    if dt == REAL32:
        return f32_bits(float(text))
    return conf.eds_num(text, NODE) & ((1 << (8 * SIZES[dt])) - 1)


def raw_of(value, dt):
    if dt == REAL32:
        return f32_bits(value)
    return int(value) & ((1 << (8 * SIZES[dt])) - 1)


def tuned(bin_dir):
    """{ParameterName: value or None} of the law flags --print-defaults
    lists (--layer-dt names layer_dt_s: the flag is the name without its
    unit suffix)."""
    flags = h.bus_tuning(bin_dir)
    out = {}
    for flag, value in zip(flags[::2], flags[1::2]):
        try:
            v = float(value)
        except ValueError:
            v = None  # an enum by name (--ntsmc-layer bumpless): changed, value not compared
        out[flag[2:].replace("-", "_")] = v
    return out


def tuned_value(name, tuning):
    for k, v in tuning.items():
        if name == k or name == k + "_s":
            return True, v
    return False, None


class Master:
    def __init__(self, bus):
        self.bus = bus
        self.n_reads = self.n_writes = 0

    def read(self, idx, sub):
        self.n_reads += 1
        return self.bus.sdo(NODE, False, idx, sub, timeout=kSdoTimeoutS)

    def write(self, idx, sub, raw, dt):
        self.n_writes += 1
        return self.bus.sdo(NODE, True, idx, sub, raw, SIZES[dt], timeout=kSdoTimeoutS)

    def value(self, idx, sub, dt, what):
        r = self.read(idx, sub)
        h.check(r[0] == "ok" and r[2] == SIZES[dt], f"{what}: read gave {r}")
        return r[1]


def check_reads(m, eds, tuning):
    compared, skipped, rw = 0, [], []
    for idx in conf.listed_objects(eds):
        subs = conf.entries(eds, idx)
        for sub, sec in subs:
            dt = int(sec["DataType"], 0)
            acc = sec["AccessType"].lower()
            name = sec["ParameterName"]
            what = f"0x{idx:04X}:{sub} {name}"
            got = m.value(idx, sub, dt, what)
            want = eds_default(sec, dt)
            is_tuned, tv = tuned_value(name, tuning) if idx == 0x2100 else (False, None)
            if sec.get("PDOMapping", "0") == "1" or (idx in (0x2001, 0x2102) and sub > 0):
                skipped.append(f"0x{idx:04X}:{sub}")
            elif is_tuned:
                if tv is not None:
                    h.check(got == f32_bits(tv), f"{what}: {bits_f32(got)}, the default law's (bus tuning) is {tv}")
                else:
                    h.check(got != want, f"{what}: the EDS's {want}, but the default law changes it")
                skipped.append(f"0x{idx:04X}:{sub} (bus tuning)")
            else:
                h.check(got == want, f"{what}: 0x{got:X} != DefaultValue 0x{want:X}")
                compared += 1
            if acc in ("ro", "const"):
                w = m.write(idx, sub, got, dt)
                h.check(w == ("abort", kAbortReadOnly, 0), f"{what}: write to {acc} gave {w}")
            else:
                rw.append((idx, sub, dt, name))
        past = subs[-1][0] + 1
        if past < 256:
            r = m.read(idx, past)
            h.check(r == ("abort", kAbortNoSub, 0), f"0x{idx:04X}:{past}: {r}")
    r = m.read(0x2FFF, 0)
    h.check(r == ("abort", kAbortNoObject, 0), f"0x2FFF: {r}")
    h.check(m.value(0x2001, 1, 0x5, "statusword") == kHolding, "the supervisor is not holding")
    print(f"reads: {m.n_reads} (every entry, past sub-indices, a missing object); {compared} equal their "
          f"DefaultValue; not compared: {', '.join(skipped)}")
    return rw


def expect_abort(m, idx, sub, dt, raw, code, what, before):
    w = m.write(idx, sub, raw, dt)
    h.check(w == ("abort", code, 0), f"{what}: expected abort 0x{code:08X}, got {w}")
    after = m.value(idx, sub, dt, what)
    h.check(after == before, f"{what}: 0x{after:X} after the refused write, was 0x{before:X}")


def write_config(m, entries):
    n_bad = 0
    for idx, sub, dt, name in entries:
        what = f"0x{idx:04X}:{sub} {name}"
        x = m.value(idx, sub, dt, what)
        if dt == REAL32:
            fx = bits_f32(x)
            done = False
            for k in (1.0 + 2.0 ** -8, 1.0 - 2.0 ** -8):
                y = f32_bits(fx * k)
                w = m.write(idx, sub, y, dt)
                if w[0] == "ok":
                    got = m.value(idx, sub, dt, what)
                    h.check(got == y, f"{what}: wrote {bits_f32(y)}, read {bits_f32(got)}")
                    done = True
                    break
            h.check(done, f"{what}: neither neighbour of {fx} accepted")
        w = m.write(idx, sub, x, dt)
        h.check(w[0] == "ok", f"{what}: writing its own value back gave {w}")
        h.check(m.value(idx, sub, dt, what) == x, f"{what}: not its value after the write back")
        if dt == REAL32:
            expect_abort(m, idx, sub, dt, f32_bits(math.nan), NAN_ABORT.get(name, kAbortInvalid), what + " = NaN", x)
            n_bad += 1
        if name in OUT_OF_RANGE:
            bad, code = OUT_OF_RANGE[name]
            expect_abort(m, idx, sub, dt, raw_of(bad, dt), code, f"{what} = {bad}", x)
            n_bad += 1
    names = {n for _, _, _, n in entries}
    h.check(set(OUT_OF_RANGE) <= names, f"OUT_OF_RANGE names no EDS entry: {set(OUT_OF_RANGE) - names}")
    print(f"configuration: {len(entries)} entries written with a valid value and read back, {n_bad} invalid "
          "values refused with the docs' abort code, each value unchanged")


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    eds = conf.read_eds(EDS)
    bus = conf.Bus(ifname)
    m = Master(bus)
    drive = h.Proc("master-drive", [drive_bin, "--iface", h.peer_iface(), "--lockstep", "--lockstep-max-rate-hz",
                                    str(kLockstepMaxRateHz), "--watchdog-ms", "5000",
                                    "--hb-timeout-ms", "5000", "--max-runtime", "900"], out)
    ctrl = None
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start:\n" + drive.text())
        ctrl = h.Proc("master-controller", [ctrl_bin, "--iface", ifname, "--lockstep", "--service",
                                            "--feedback-timeout-ms", "5000"], out)
        end = time.monotonic() + 60
        while True:
            try:
                r = bus.sdo(NODE, False, 0x2001, 1, timeout=1.0)
            except h.Fail:  # no answer yet: the controller is still booting the drives
                r = None
            if r is not None and r[0] == "ok" and r[1] == kHolding:
                break
            h.check(time.monotonic() < end and ctrl.p.poll() is None,
                    f"the controller never answered holding\n{ctrl.text()[-2000:]}")
            time.sleep(0.2)
        rw = check_reads(m, eds, tuned(bin_dir))
        config = [e for e in rw if e[0] in (0x2100, 0x2101)]
        write_config(m, config)
        args = [e for e in rw if e[0] == 0x2000 and e[1] >= 2]
        h.check(len(args) == 3, f"0x2000:2..4: {args}")
        for (idx, sub, dt, name), v in zip(args, (0.25, -0.25, 2.0)):
            what = f"0x{idx:04X}:{sub} {name}"
            h.check(m.write(idx, sub, f32_bits(v), dt)[0] == "ok", f"{what} = {v} refused")
            h.check(m.value(idx, sub, dt, what) == f32_bits(v), f"{what}: not {v} after the write")
            expect_abort(m, idx, sub, dt, f32_bits(math.nan), kAbortInvalid, what + " = NaN", f32_bits(v))
        for idx, sig in ((0x1010, kSave), (0x1011, kLoad)):
            what = f"0x{idx:04X}:1"
            w = m.write(idx, 1, sig, 0x7)
            h.check(w[0] == "ok", f"{what} = 0x{sig:08X}: {w}")
            expect_abort(m, idx, 1, 0x7, 0x12345678, kAbortNotStored, what + " wrong signature", 1)
        h.check({(i, s) for i, s, _, _ in rw} == {(e[0], e[1]) for e in config} | {(i, s) for i, s, _, _ in args}
                | {(0x1010, 1), (0x1011, 1), (0x2000, 1)}, f"writable entries not covered: {rw}")
        w = m.write(0x2000, 1, 0xFFFF, 0x6)
        h.check(w == ("abort", kAbortInvalid, 0), f"0x2000:1 = 0xFFFF (unknown command): {w}")
        w = m.write(0x2000, 1, kHold, 0x6)
        h.check(w[0] == "ok", f"0x2000:1 = hold: {w}")
        h.check(m.value(0x2000, 1, 0x6, "controlword") == kHold, "0x2000:1 does not read back hold")
        h.check(m.value(0x2001, 1, 0x5, "statusword") == kHolding, "not holding after the hold")
        print(f"writes: {m.n_writes} in all; every rw entry of the EDS written and read back "
              "(0x1010 save, 0x1011 load, 0x2000 arguments, unknown command refused, hold accepted)")
        h.check(ctrl.p.poll() is None, f"the controller exited\n{ctrl.text()[-2000:]}")
    except h.Fail:
        h.print_log_tails(ctrl)
        raise
    finally:
        if ctrl is not None:
            ctrl.stop()
        drive.stop()


h.run_main(main)
