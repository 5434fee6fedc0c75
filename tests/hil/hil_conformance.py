#!/usr/bin/python3
"""CANopen conformance over real SocketCAN.

Part A: a generic CiA 301 master that knows the drives only through their
EDS (host_sim/drive_sim/ftsmc-drive.eds) checks ftsmc-drive-sim: every
listed object and sub-index over SDO (size = DataType, DefaultValue for
configuration entries, access, sub-index past the last aborts 0x06090011),
the producer heartbeat period of 0x1017, NMT reset node per node (boot-up
from that node only, the other keeps its state), the CiA 402 walk by SDO,
and the cyclic PDOs as the EDS maps them (TPDO lengths and contents from
0x1800/0x1A00.., RPDO from 0x1400/0x1600), plus a SYNC with a counter byte
while 0x1019 = 0 (EMCY 0x8240, no PDO). The EDS and the SDO server are also
checked against tests/protocol/cia_objects.txt, the CiA 301 / CiA 402-2
object descriptions written by hand (access types, PDO mapping), so that the
drive is judged by the standard and not only by its own table.

Part B: slow-resetting drives against ftsmc-controller: the drive sim
answers an NMT reset only after --boot-delay-ms (50, 200, 300 ms) and has
been up (heartbeats on the bus) before the controller starts. Every boot
must succeed.

Plain AF_CAN sockets (python3 stdlib). usage: hil_conformance.py BIN_DIR OUT_DIR"""
import os
import socket
import struct
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h

HERE = os.path.dirname(os.path.abspath(__file__))
EDS = os.path.join(HERE, "..", "..", "host_sim", "drive_sim", "ftsmc-drive.eds")
NODES = h.DRIVE_NODES
FMT = "=IB3x8s"
SIZES = {0x1: 1, 0x2: 1, 0x3: 2, 0x4: 4, 0x5: 1, 0x6: 2, 0x7: 4}
SIGNED = {0x2, 0x3, 0x4}


def read_eds(path):
    secs, cur = {}, None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith(";"):
                continue
            if line.startswith("["):
                cur = line[1:line.index("]")].upper()
                secs[cur] = {}
            elif "=" in line and cur is not None:
                k, v = line.split("=", 1)
                secs[cur][k.strip()] = v.strip()
    return secs


def eds_num(v, node):
    v = v.strip()
    add = 0
    if "$NODEID" in v.upper():
        add = node
        v = v.upper().replace("$NODEID", "").lstrip("+") or "0"
    return int(v, 0) + add


class Bus:
    def __init__(self, ifname):
        self.s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        self.s.bind((ifname,))
        self.s.settimeout(0.05)
        self.log = []  # (t, id, data) of everything received

    def send(self, cid, data=b""):
        self.s.send(struct.pack(FMT, cid, len(data), data.ljust(8, b"\0")))

    def recv(self, timeout):
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return None
            self.s.settimeout(left)
            try:
                raw = self.s.recv(16)
            except socket.timeout:
                return None
            cid, dlc, data = struct.unpack(FMT, raw)
            fr = (time.monotonic(), cid & 0x1FFFFFFF, data[:dlc])
            self.log.append(fr)
            return fr

    def collect(self, dur):
        out = []
        end = time.monotonic() + dur
        while True:
            fr = self.recv(end - time.monotonic())
            if fr is None:
                return out
            out.append(fr)

    def wait(self, pred, timeout):
        end = time.monotonic() + timeout
        while True:
            fr = self.recv(end - time.monotonic())
            if fr is None:
                return None
            if pred(fr):
                return fr

    def sdo(self, node, write, index, sub, value=0, size=0, timeout=2.0):
        """('ok', value, size) or ('abort', code, 0)."""
        if write:
            cmd = 0x23 | ((4 - size) << 2)
            data = struct.pack("<BHBI", cmd, index, sub, value & 0xFFFFFFFF)
        else:
            data = struct.pack("<BHBI", 0x40, index, sub, 0)
        self.send(h.cob("sdo_rx", node), data)
        fr = self.wait(lambda f: f[1] == h.cob("sdo_tx", node) and len(f[2]) == 8
                       and struct.unpack("<H", f[2][1:3])[0] == index and f[2][3] == sub, timeout)
        h.check(fr is not None, f"no SDO answer from node {node} for 0x{index:04X}:{sub}")
        cmd, _, _, val = struct.unpack("<BHBI", fr[2])
        if cmd == 0x80:
            return ("abort", val, 0)
        if write:
            h.check(cmd == 0x60, f"0x{index:04X}:{sub}: bad download response 0x{cmd:02X}")
            return ("ok", 0, 0)
        h.check(cmd & 0xE3 == 0x43, f"0x{index:04X}:{sub}: not an expedited upload 0x{cmd:02X}")
        n = 4 - ((cmd >> 2) & 3)
        return ("ok", val & ((1 << (8 * n)) - 1), n)


def listed_objects(eds):
    out = []
    for sec in ("MANDATORYOBJECTS", "OPTIONALOBJECTS", "MANUFACTUREROBJECTS"):
        s = eds.get(sec, {})
        for k in range(1, int(s.get("SupportedObjects", "0"), 0) + 1):
            out.append(int(s[str(k)], 0))
    return out


def entries(eds, idx):
    """[(sub, section)] of one object, as the EDS declares it."""
    name = f"{idx:04X}"
    obj = eds[name]
    if int(obj.get("ObjectType", "0x7"), 0) == 0x7:
        return [(0, obj)]
    subs = [(s, eds[f"{name}SUB{s:X}"]) for s in range(256) if f"{name}SUB{s:X}" in eds]
    h.check(len(subs) == int(obj["SubNumber"], 0), f"{name}: SubNumber does not match")
    return subs


def check_sdo_objects(bus, eds):
    n = 0
    for node in NODES:
        for idx in listed_objects(eds):
            subs = entries(eds, idx)
            for sub, sec in subs:
                what = f"node {node} 0x{idx:04X}:{sub}"
                dt = int(sec["DataType"], 0)
                acc = sec["AccessType"].lower()
                mappable = sec.get("PDOMapping", "0") == "1"
                default = eds_num(sec["DefaultValue"], node) & ((1 << (8 * SIZES[dt])) - 1)
                r = bus.sdo(node, False, idx, sub)
                if acc == "wo":
                    h.check(r == ("abort", 0x06010001, 0), f"{what}: read of wo gave {r}")
                else:
                    h.check(r[0] == "ok", f"{what}: read aborted 0x{r[1]:08X}")
                    h.check(r[2] == SIZES[dt], f"{what}: {r[2]} bytes for DataType 0x{dt:04X}")
                    if not mappable:
                        h.check(r[1] == default, f"{what}: value 0x{r[1]:X} != DefaultValue 0x{default:X}")
                if acc in ("ro", "const"):
                    w = bus.sdo(node, True, idx, sub, default, SIZES[dt])
                    h.check(w == ("abort", 0x06010002, 0), f"{what}: write to {acc} gave {w}")
                n += 1
            past = subs[-1][0] + 1
            if past < 256:
                r = bus.sdo(node, False, idx, past)
                h.check(r == ("abort", 0x06090011, 0), f"node {node} 0x{idx:04X}:{past}: {r}")
        r = bus.sdo(node, False, 0x2FFF, 0)
        h.check(r == ("abort", 0x06020000, 0), f"node {node}: missing object gave {r}")
    print(f"SDO: {n} EDS entries checked on nodes {NODES} (size, default, access, sub-index range)")


SPEC = os.path.join(HERE, "..", "protocol", "cia_objects.txt")
SPEC_OBJECTS = {"VAR": 0x7, "ARRAY": 0x8, "RECORD": 0x9}
SPEC_TYPES = {"INTEGER8": 0x2, "INTEGER16": 0x3, "INTEGER32": 0x4,
              "UNSIGNED8": 0x5, "UNSIGNED16": 0x6, "UNSIGNED32": 0x7}


def read_spec(path):
    """{(index, sub): (object, data type, {accesses}, pdo, source)} from the
    hand-written list of the CiA 301 / CiA 402-2 object descriptions (the
    same file the unit test reads; not generated from the drive's table)."""
    out = {}
    with open(path) as f:
        for line in f:
            w = line.split("#", 1)[0].split()
            if not w:
                continue
            h.check(len(w) >= 7, f"{path}: short line {line.strip()}")
            out[(int(w[0], 0), int(w[1], 0))] = (SPEC_OBJECTS[w[2]], SPEC_TYPES[w[3]],
                                                 set(w[4].split("|")), w[5], w[6])
    h.check(len(out) > 40, f"{path}: {len(out)} entries")
    return out


def check_against_spec(bus, eds):
    """The EDS and the SDO server against the standard's object descriptions:
    every CiA 301 / 402 entry the EDS lists is in the list with its object
    code, data type, an access and a PDO mapping the standard allows; over
    SDO a read-only object refuses a write with 0x06010002 and an object the
    standard makes rw accepts its present value back."""
    spec = read_spec(SPEC)
    seen = set()
    for idx in listed_objects(eds):
        if not (0x1000 <= idx <= 0x1FFF or 0x6000 <= idx <= 0x9FFF):
            continue
        ot = int(eds[f"{idx:04X}"].get("ObjectType", "0x7"), 0)
        for sub, sec in entries(eds, idx):
            what = f"0x{idx:04X}:{sub}"
            h.check((idx, sub) in spec, f"{what} is in the EDS but not in {SPEC}")
            obj, dt, acc, pdo, src = spec[(idx, sub)]
            seen.add((idx, sub))
            h.check(ot == obj, f"{what}: ObjectType 0x{ot:X}, {src} says 0x{obj:X}")
            h.check(int(sec["DataType"], 0) == dt, f"{what}: DataType {sec['DataType']}, {src} says 0x{dt:04X}")
            h.check(sec["AccessType"].lower() in acc, f"{what}: AccessType {sec['AccessType']} not in {src}'s {acc}")
            if sec.get("PDOMapping", "0") == "1":
                h.check(pdo != "no", f"{what}: PDO-mappable in the EDS, {src} forbids it")
    h.check(seen == set(spec), f"in the list but not in the EDS: {sorted(set(spec) - seen)}")
    n = 0
    for node in NODES:
        for (idx, sub), (_, dt, acc, _, src) in sorted(spec.items()):
            what = f"node {node} 0x{idx:04X}:{sub} ({src})"
            r = bus.sdo(node, False, idx, sub)
            h.check(r[0] == "ok" and r[2] == SIZES[dt], f"{what}: read gave {r}")
            w = bus.sdo(node, True, idx, sub, r[1], SIZES[dt])
            if not acc & {"rw", "wo"}:
                h.check(w == ("abort", 0x06010002, 0), f"{what}: write to a read-only object gave {w}")
            elif not acc & {"ro", "const"}:
                h.check(w[0] == "ok", f"{what}: the standard makes it rw, write gave {w}")
            n += 1
    print(f"standard: {len(spec)} CiA 301/402 entries agree with the EDS; {n} checked over SDO")


def heartbeat_period(bus, eds):
    want = eds_num(eds["1017"]["DefaultValue"], 0)
    for node in NODES:
        t = []
        while len(t) < 3:
            fr = bus.wait(lambda f: f[1] == h.cob("heartbeat", node), 2.0)
            h.check(fr is not None, f"node {node}: no heartbeat")
            t.append(fr[0])
        period_ms = (t[2] - t[0]) / 2 * 1000
        # The guest is slow: allow 50 % either way, but catch 'every SYNC' or 'never'.
        h.check(0.5 * want <= period_ms <= 1.5 * want,
                f"node {node}: heartbeat every {period_ms:.0f} ms, 0x1017 = {want}")
        print(f"node {node}: heartbeat period {period_ms:.0f} ms (0x1017 = {want} ms)")


def statusword(bus, node):
    r = bus.sdo(node, False, 0x6041, 0)
    h.check(r[0] == "ok", f"node {node}: statusword read aborted")
    return r[1]


def state_of(sw):
    if sw & 0x4F == 0x40:
        return "switch_on_disabled"
    return {0x21: "ready", 0x23: "switched_on", 0x27: "enabled", 0x07: "quick_stop",
            0x0F: "fault_reaction", 0x08: "fault"}.get(sw & 0x6F, f"0x{sw:04X}")


def walk_402(bus, node):
    bus.send(h.cob("nmt"), bytes([0x01, node]))
    r = bus.sdo(node, True, 0x6060, 0, 10, 1)
    h.check(r[0] == "ok", f"node {node}: 0x6060 = 10 aborted 0x{r[1]:08X}")
    h.check(bus.sdo(node, False, 0x6061, 0)[1] == 10, f"node {node}: 0x6061 != 10")
    for cw, want in ((0x06, "ready"), (0x07, "switched_on"), (0x0F, "enabled")):
        h.check(bus.sdo(node, True, 0x6040, 0, cw, 2)[0] == "ok", f"node {node}: cw 0x{cw:02X}")
        st = state_of(statusword(bus, node))
        h.check(st == want, f"node {node}: after cw 0x{cw:02X} state {st}, expected {want}")


def pdo_layout(eds, comm, mapping, node):
    """(cob_id, [(index, sub, bits)]) from the EDS, or None when absent."""
    c, m = f"{comm:04X}", f"{mapping:04X}"
    if c not in eds or m not in eds:
        return None
    cob = eds_num(eds[c + "SUB1"]["DefaultValue"], node)
    n = eds_num(eds[m + "SUB0"]["DefaultValue"], node)
    fields = []
    for k in range(1, n + 1):
        v = eds_num(eds[f"{m}SUB{k:X}"]["DefaultValue"], node)
        fields.append((v >> 16, (v >> 8) & 0xFF, v & 0xFF))
    return cob, fields


def field(data, fields, index):
    off = 0
    for i, _, bits in fields:
        if i == index:
            return int.from_bytes(data[off // 8:(off + bits) // 8], "little")
        off += bits
    return None


def check_cyclic(bus, eds):
    tpdos = {n: [l for l in (pdo_layout(eds, 0x1800 + k, 0x1A00 + k, n) for k in range(4)) if l]
             for n in NODES}
    rpdos = {n: [l for l in (pdo_layout(eds, 0x1400 + k, 0x1600 + k, n) for k in range(4)) if l]
             for n in NODES}
    for n in NODES:
        h.check(tpdos[n] and rpdos[n], f"node {n}: EDS maps no TPDO/RPDO")
        h.check(any(field(bytes(8), f, 0x6041) is not None for _, f in tpdos[n]),
                f"node {n}: the EDS maps no statusword into a TPDO")
    cycles = 20
    for k in range(cycles):
        bus.send(h.cob("sync"))
        want = {cob: f for n in NODES for cob, f in tpdos[n]}
        got = {}
        end = time.monotonic() + 2.0
        while len(got) < len(want) and time.monotonic() < end:
            fr = bus.recv(end - time.monotonic())
            if fr and fr[1] in want:
                got[fr[1]] = fr[2]
        h.check(len(got) == len(want), f"SYNC {k}: TPDOs {sorted(want)} expected, got {sorted(got)}")
        for cob, data in got.items():
            bits = sum(b for _, _, b in want[cob])
            h.check(len(data) * 8 == bits, f"TPDO 0x{cob:03X}: {len(data)} bytes, EDS maps {bits} bits")
            sw = field(data, want[cob], 0x6041)
            if sw is not None:
                h.check(state_of(sw) == "enabled", f"SYNC {k}: TPDO 0x{cob:03X} statusword 0x{sw:04X}")
        for n in NODES:
            for cob, f in rpdos[n]:
                out = b""
                for idx, _, b in f:
                    v = {0x6040: 0x000F, 0x6071: 0}.get(idx, 0)
                    out += v.to_bytes(b // 8, "little")
                bus.send(cob, out)
    print(f"cyclic: {cycles} SYNCs, every TPDO the EDS maps arrived with its mapped length, "
          "statusword operation enabled")


def check_nmt_per_node(bus):
    bus.collect(0.1)
    bus.send(h.cob("nmt"), bytes([0x81, 1]))  # reset node 1 only
    t0 = time.monotonic()
    fr = bus.wait(lambda f: f[1] == h.cob("heartbeat", 1) and f[2] == b"\x00", 3.0)
    h.check(fr is not None, "reset node 1: no boot-up from node 1")
    rest = bus.collect(0.5)
    h.check(not any(f[1] == h.cob("heartbeat", 2) and f[2] == b"\x00" for f in bus.log if f[0] >= t0),
            "reset node 1: node 2 sent a boot-up")
    h.check(state_of(statusword(bus, 2)) == "enabled", "reset node 1 changed node 2's 402 state")
    h.check(bus.sdo(2, False, 0x6061, 0)[1] == 10, "reset node 1 changed node 2's mode")
    h.check(state_of(statusword(bus, 1)) == "switch_on_disabled", "node 1 was not reset")
    hb2 = [f for f in rest if f[1] == h.cob("heartbeat", 2)]
    h.check(all(f[2] == b"\x05" for f in hb2), "node 2 left operational")
    print(f"NMT reset node 1: boot-up from node 1 after {(fr[0] - t0) * 1000:.0f} ms, "
          "node 2 still operational + operation enabled + CST")


def check_sync_counter(bus):
    bus.send(h.cob("nmt"), bytes([0x01, 0]))
    bus.collect(0.1)
    bus.send(h.cob("sync"), b"\x01")
    got = bus.collect(0.5)
    emcy = [f for f in got if f[1] in (0x81, 0x82) and len(f[2]) == 8]
    codes = {(f[1], struct.unpack("<H", f[2][:2])[0]) for f in emcy}
    h.check({(0x81, 0x8240), (0x82, 0x8240)} <= codes, f"SYNC with counter: EMCY {codes}")
    h.check(not any(f[1] in {h.cob(t, n) for t in ("tpdo1", "tpdo2") for n in NODES} for f in got), "SYNC with counter: a TPDO went out")
    bus.send(h.cob("sync"))
    got = bus.collect(0.5)
    codes = {(f[1], struct.unpack("<H", f[2][:2])[0]) for f in got if f[1] in (0x81, 0x82)}
    h.check({(0x81, 0x0000), (0x82, 0x0000)} <= codes, f"correct SYNC: no EMCY 0x0000 ({codes})")
    print("SYNC with a counter byte while 0x1019 = 0: EMCY 0x8240, no TPDO; next plain SYNC: EMCY 0x0000")


def part_a(bin_dir, out, ifname, drive_bin):
    eds = read_eds(EDS)
    bus = Bus(ifname)
    drive = h.Proc("conf-drive", [drive_bin, "--iface", ifname, "--lockstep", "--max-runtime", "200",
                                  # the master pauses between SYNCs; these change no EDS value
                                  "--watchdog-ms", "0", "--watchdog-syncs", "1000000"], out)
    try:
        for n in NODES:
            fr = bus.wait(lambda f, n=n: f[1] == h.cob("heartbeat", n) and f[2] == b"\x00", 20)
            h.check(fr is not None, f"no boot-up from node {n}")
        check_sdo_objects(bus, eds)
        check_against_spec(bus, eds)
        heartbeat_period(bus, eds)
        for n in NODES:
            walk_402(bus, n)
        print("CiA 402 walk by SDO: shutdown -> switch on -> enable operation on both nodes")
        check_cyclic(bus, eds)
        check_nmt_per_node(bus)
        check_sync_counter(bus)
    finally:
        drive.stop()


def part_b(bin_dir, out, ifname, ctrl_bin, drive_bin):
    bus = Bus(ifname)
    for delay in (100, 200, 300):
        drive = h.Proc(f"conf-slow-drive-{delay}", [drive_bin, "--iface", ifname, "--lockstep",
                                                     "--boot-delay-ms", str(delay),
                                                     "--max-runtime", "120"], out)
        try:
            h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start")
            time.sleep(0.35)  # the drives' heartbeats (100 ms) are on the bus
            bus.collect(0.01)
            js = f"{out}/conf-slow-{delay}.json"
            ctrl = h.Proc(f"conf-slow-controller-{delay}",
                          [ctrl_bin, "--iface", ifname, "--lockstep", "--duration", "0.2",
                           *h.bus_tuning(os.path.dirname(os.path.dirname(ctrl_bin))),
                           "--summary-json", js], out)
            fr = bus.wait(lambda f: f[1] == 0 and f[2][:1] == b"\x82", 30)
            h.check(fr is not None, "the controller sent no NMT reset communication")
            # Heartbeats queued before the drives heard the reset, leaving
            # their CAN controllers after it (the stale frames of defect 1).
            for n in NODES:
                bus.send(h.cob("heartbeat", n), b"\x7f")
            t_reset = fr[0]
            boot = [bus.wait(lambda f, n=n: f[1] == h.cob("heartbeat", n) and f[2] == b"\x00", 5) for n in NODES]
            start = bus.wait(lambda f: f[1] == 0 and f[2][:1] == b"\x01", 10)
            rc = ctrl.wait(60)
            log = ctrl.text()
        finally:
            drive.stop()
        h.check(rc == 0, f"boot-delay {delay} ms: controller exit {rc}\n{log}")
        h.check(all(boot), f"boot-delay {delay} ms: boot-ups missing")
        h.check(start is not None and all(start[0] >= b[0] for b in boot),
                f"boot-delay {delay} ms: NMT start before the boot-ups")
        late = min(b[0] for b in boot) - t_reset
        h.check(late >= delay / 1000 * 0.9, f"boot-up only {late * 1000:.0f} ms after the reset")
        print(f"drives resetting in {delay} ms (boot-up {late * 1000:.0f} ms after the reset, stale "
              f"heartbeats injected): boot ok in {h.read_json(js)['boot_ms']} ms, NMT start after the boot-ups")


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    part_a(bin_dir, out, ifname, drive_bin)
    part_b(bin_dir, out, ifname, ctrl_bin, drive_bin)


if __name__ == "__main__":
    h.run_main(main)
