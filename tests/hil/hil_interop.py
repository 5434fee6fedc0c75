#!/usr/bin/python3
"""Interop: a candump -L capture of a short run replays with canplayer onto
a second vcan (vcan1) frame for frame, and Wireshark's tshark decodes the
capture (converted to pcap, LINKTYPE_CAN_SOCKETCAN) as CANopen with the
NMT, SYNC, PDO, SDO and heartbeat types intended.
usage: hil_interop.py BIN_DIR OUT_DIR"""
import os
import shutil
import struct
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h


def to_pcap(frames, path):
    # pcap global header, LINKTYPE_CAN_SOCKETCAN = 227; each record is a
    # struct can_frame with the id in network byte order.
    with open(path, "wb") as f:
        f.write(struct.pack("<IHHiIII", 0xA1B2C3D4, 2, 4, 0, 0, 65535, 227))
        for t, _, cid, data in frames:
            rtr = data.startswith("R")
            payload = b"" if rtr else bytes.fromhex(data)
            flags = (0x80000000 if cid > 0x7FF else 0) | (0x40000000 if rtr else 0)
            rec = struct.pack(">IBBBB", cid | flags, len(payload), 0, 0, 0) + payload.ljust(8, b"\0")
            sec = int(t)
            f.write(struct.pack("<IIII", sec, int(round((t - sec) * 1e6)), len(rec), len(rec)))
            f.write(rec)


def main():
    bin_dir, out, ifname, ctrl_bin, drive_bin = h.setup()
    cap = f"{out}/interop-candump.log"
    dump = h.candump("interop-candump", out, ifname)
    drive = h.Proc("interop-drive", [f"{bin_dir}/drive_sim/ftsmc-drive-sim", "--iface", ifname,
                                     "--lockstep", "--max-runtime", "60"], out)
    try:
        h.check(drive.wait_for("boot-up sent", 20), "drive sim did not start")
        ctrl = h.Proc("interop-controller", [f"{bin_dir}/controller/ftsmc-controller", "--iface",
                                             ifname, "--lockstep", "--duration", "0.02",
                                             "--feedback-timeout-ms", "5000"], out)
        h.check(ctrl.wait(60) == 0, "controller failed:\n" + ctrl.text())
        time.sleep(0.3)
    finally:
        drive.stop()
        dump.stop()
    frames = h.parse_candump(cap)
    print(f"captured {len(frames)} frames")
    h.check(len(frames) > 50, "capture too short")

    # Replay onto vcan1.
    if subprocess.run(["ip", "link", "show", "vcan1"], capture_output=True).returncode != 0:
        r = subprocess.run("ip link add dev vcan1 type vcan && ip link set up vcan1", shell=True,
                           capture_output=True, text=True)
        h.check(r.returncode == 0, f"cannot create vcan1 (run as root inside the VM): {r.stderr}")
    rep = f"{out}/interop-replay.log"
    rdump = h.candump("interop-replay", out, "vcan1")
    r = subprocess.run(["canplayer", "-I", cap, f"vcan1={ifname}"], capture_output=True, text=True,
                       timeout=120)
    time.sleep(0.5)
    rdump.stop()
    h.check(r.returncode == 0, f"canplayer failed: {r.stderr}")
    replayed = h.parse_candump(rep)
    a = [(cid, d) for _, _, cid, d in frames]
    b = [(cid, d) for _, _, cid, d in replayed]
    h.check(a == b, f"replay differs: {len(a)} frames captured, {len(b)} replayed")
    print(f"canplayer replayed {len(b)} frames onto vcan1, identical ids and data, same order")

    # Decode with tshark.
    if shutil.which("tshark") is None:
        print("tshark not installed: decode check skipped")
        sys.exit(77)
    pcap = f"{out}/interop.pcap"
    to_pcap(frames, pcap)
    r = subprocess.run(["tshark", "-r", pcap, "-d", "can.subdissector,canopen", "-T", "fields",
                        "-e", "frame.number", "-e", "can.id", "-e", "_ws.col.Info"],
                       capture_output=True, text=True, timeout=120)
    h.check(r.returncode == 0, f"tshark failed: {r.stderr}")
    lines = r.stdout.splitlines()
    with open(f"{out}/interop-tshark.txt", "w") as f:
        f.write(r.stdout)
    h.check(len(lines) == len(frames), f"tshark saw {len(lines)} of {len(frames)} frames")
    info = "\n".join(lines)
    expected = {
        "NMT reset communication": "Reset communication",
        "NMT start": "Start remote node",
        "boot-up": "Boot-up",
        "heartbeat operational": "Operational",
        "SYNC": "SYNC",
        "TPDO1": "PDO1 (tx)",
        "RPDO1": "PDO1 (rx)",
        "SDO request": "SDO (rx)",
        "SDO response": "SDO (tx)",
    }
    missing = [k for k, v in expected.items() if v not in info]
    # The controller's telemetry (its TPDO1 and TPDO2) decode as PDOs
    # (tshark prints can.id in decimal).
    for cid, want in ((h.cob("tpdo1", h.CONTROLLER_NODE), "PDO1 (tx)"),
                      (h.cob("tpdo2", h.CONTROLLER_NODE), "PDO2 (tx)")):
        rows = [ln for ln in lines if ln.split("\t")[1:2] == [str(cid)]]
        h.check(rows, f"no telemetry frame 0x{cid:03X} in the capture")
        h.check(all(ln.endswith(want) for ln in rows), f"telemetry 0x{cid:03X} not decoded as {want}: {rows[:2]}")
    print("tshark decodes the controller telemetry TPDO1 / TPDO2 as PDO1 (tx) / PDO2 (tx)")

    # host_sim/scripts/telemetry-plot is checked on the host (unit label,
    # TelemetryPlotDecodesACandumpLogOfTheRig): matplotlib under TCG takes minutes.
    print("tshark decode (first cycle):")
    for ln in lines:
        if "SYNC" in ln:
            i = lines.index(ln)
            print("\n".join(lines[i:i + 5]))
            break
    h.check(not missing, f"tshark did not show {missing}; see {out}/interop-tshark.txt")
    print("tshark decodes: " + ", ".join(expected))


h.run_main(main)
