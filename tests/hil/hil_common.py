"""Helpers shared by the HIL tests (python3 stdlib only).

Every test runs where $FTSMC_CAN_IFACE is a real (v)CAN interface: under
host_sim/scripts/vcan-run, or on a workstation with vcan. Processes are
started with their output in files under OUT (the build tree), so that a
failing test leaves its logs and candump captures behind.

Two kinds of bus ($FTSMC_CAN_BUS, set by the runner):
  vcan     controller, drives and captures all on vcan0;
  sja1000  (vcan-run --sja1000) a real CAN controller driver: the
           controller on can0 ($FTSMC_CAN_IFACE), the drive sim on can1
           ($FTSMC_CAN_PEER_IFACE), two emulated SJA1000 on one bus. The
           captures run on can0, which sees the controller's own frames
           (the driver echoes them after transmission) and what arrives
           from can1. Logs then go to OUT/sja1000/.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time


class Fail(Exception):
    pass


def check(cond, msg):
    if not cond:
        raise Fail(msg)


# The rig's COB-IDs, made of a CiA 301 function code and a node id: the
# one place the Python tests take them from. check_ids() holds them against
# the firmware's (ftsmc-controller --print-defaults), and setup() runs it.
FUNCTION_CODE = {"nmt": 0x000, "sync": 0x080, "emcy": 0x080, "tpdo1": 0x180, "tpdo2": 0x280,
                 "rpdo1": 0x200, "sdo_tx": 0x580, "sdo_rx": 0x600, "heartbeat": 0x700}
DRIVE_NODES = (1, 2)
CONTROLLER_NODE = 127


def cob(function, node=0):
    """The COB-ID of `function` (a FUNCTION_CODE key) for `node`."""
    return FUNCTION_CODE[function] + node


_DEFAULTS = {}


def defaults(bin_dir):
    """ftsmc-controller --print-defaults (BIN_DIR is the build's host_sim/):
    the bus tuning as law flags, the node ids, the telemetry divider and the
    function codes, from the sources that set them."""
    if bin_dir not in _DEFAULTS:
        p = subprocess.run([f"{bin_dir}/controller/ftsmc-controller", "--print-defaults"],
                           capture_output=True, text=True)
        check(p.returncode == 0, f"ftsmc-controller --print-defaults: exit {p.returncode}: {p.stderr[-300:]}")
        _DEFAULTS[bin_dir] = json.loads(p.stdout)
    return _DEFAULTS[bin_dir]


def bus_tuning(bin_dir):
    """The law flags that take ftsmc-sim's defaults (the paper's) to
    ftsmc-controller's (law::kBusTuning)."""
    return list(defaults(bin_dir)["bus_tuning_flags"])


def check_ids(bin_dir):
    d = defaults(bin_dir)
    check(d["function_codes"] == FUNCTION_CODE, f"function codes {d['function_codes']} != {FUNCTION_CODE}")
    check(tuple(d["drive_nodes"]) == DRIVE_NODES and d["controller_node"] == CONTROLLER_NODE,
          f"nodes {d['drive_nodes']} / {d['controller_node']} != {DRIVE_NODES} / {CONTROLLER_NODE}")


def setup():
    """The command line every HIL script takes (BIN_DIR OUT_DIR): returns
    (bin_dir, out, ifname, controller binary, drive-sim binary), with OUT
    created and the CAN interface from the runner (exit 77 without one).
    The COB-IDs above are checked against the firmware's first."""
    bin_dir, out = sys.argv[1], sys.argv[2]
    name = iface()
    check_ids(bin_dir)
    if bus() != "vcan":
        out = os.path.join(out, bus())
    os.makedirs(out, exist_ok=True)
    return (bin_dir, out, name, f"{bin_dir}/controller/ftsmc-controller",
            f"{bin_dir}/drive_sim/ftsmc-drive-sim")


def bus():
    """'vcan' or 'sja1000' (vcan-run --sja1000); vcan when unset (a
    workstation with vcan0 and FTSMC_CAN_IFACE set by hand)."""
    b = os.environ.get("FTSMC_CAN_BUS", "vcan")
    if b not in ("vcan", "sja1000"):
        print(f"FTSMC_CAN_BUS={b!r}: expected vcan or sja1000", file=sys.stderr)
        sys.exit(2)
    return b


# The SJA1000's receive FIFO (64 bytes, QEMU's model as the chip) holds 5
# frames of 8 data bytes (3 bytes of header each) and more of shorter ones:
# at least 5 frames fill it.
kSja1000FifoFrames = 5
# Frames the drives send per cycle: TPDO1 + TPDO2 of each of the two.
kDriveFramesPerCycle = 4


def frames_lost_flags(duration_s, rate_hz=1000, other_frames_per_s=0.0):
    """The controller's --frames-lost-limit for a run of duration_s that is
    not about lost frames.

    vcan: none, the shipped ControlConfig::frames_lost_limit (0): nothing
    in these rows fills a vcan socket's queue, and any drop is a fault.

    SJA1000 pair: a vCPU that the host stalls overruns the chip's 5-frame
    receive FIFO (QEMU delivers frames without bit timing; measured 30-119
    overruns per row on a loaded host), which the shipped 0 latches as
    frames_lost. The limit is the most overruns the mechanism can produce in
    the run: the driver drains the FIFO before it clears the overrun, so
    each overrun it counts takes a full FIFO plus the frame that found it
    full, kSja1000FifoFrames + 1 frames received since the previous one. The
    frames the chip can receive: kDriveFramesPerCycle per cycle, the two
    heartbeats per 100 ms and other_frames_per_s (a flood) over the run's
    wall time (at most 10x duration_s in the guest, plus 10 s of boot), and
    64 frames of boot (boot-ups, SDO answers). Above it the port counts
    losses that did not happen (one per frame received, say: 6x the limit),
    and the row fails on frames_lost. Below it a loss does not stop the run;
    the fault rows then judge their injection only when no frame the drives
    sent was lost in its window (hil_fault.Run.check_injection_received)."""
    if bus() != "sja1000":
        return []
    wall_s = 10.0 * duration_s + 10.0
    frames = (kDriveFramesPerCycle * rate_hz * duration_s + (20.0 + other_frames_per_s) * wall_s + 64)
    limit = int(frames) // (kSja1000FifoFrames + 1) + 1
    return ["--frames-lost-limit", str(limit)]


def peer_iface():
    """The drives' interface: can1 on the SJA1000 pair, else the
    controller's own (vcan0)."""
    return os.environ.get("FTSMC_CAN_PEER_IFACE", "") or iface()


def iface():
    name = os.environ.get("FTSMC_CAN_IFACE", "")
    if not name:
        print("FTSMC_CAN_IFACE is not set: run under host_sim/scripts/vcan-run", file=sys.stderr)
        sys.exit(77)  # ctest SKIP_RETURN_CODE
    return name


def pinned_fifo():
    """The prefix that runs a rig process on vCPU 0 under SCHED_FIFO 10, as
    docs/hil.md recommends for the VM (the guest's threads otherwise wait
    for the host to schedule the vCPU that was woken: 3-6x fewer cycles in
    tests/bench/run-bench). Empty where taskset/chrt or the privilege is
    missing (then the run is merely slower)."""
    if os.geteuid() != 0 or not shutil.which("taskset") or not shutil.which("chrt"):
        return []
    return ["taskset", "-c", "0", "chrt", "-f", "10"]


class Proc:
    """A background process with stdout+stderr in a log file."""

    def __init__(self, name, argv, out_dir):
        self.name = name
        self.log_path = os.path.join(out_dir, name + ".log")
        self.log = open(self.log_path, "wb")
        self.p = subprocess.Popen(argv, stdout=self.log, stderr=subprocess.STDOUT)

    def text(self):
        if not self.log.closed:
            self.log.flush()
        with open(self.log_path, "rb") as f:
            return f.read().decode(errors="replace")

    def wait_for(self, needle, timeout_s):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if needle in self.text():
                return True
            if self.p.poll() is not None:
                return needle in self.text()
            time.sleep(0.05)
        return False

    def wait(self, timeout_s):
        try:
            return self.p.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return None

    def signal(self, sig):
        if self.p.poll() is None:
            self.p.send_signal(sig)

    def stop(self, timeout_s=10):
        """SIGTERM, then SIGKILL; returns the exit status."""
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGTERM)
            if self.wait(timeout_s) is None:
                self.p.kill()
                self.p.wait()
        self.log.close()
        return self.p.returncode


class Capture(Proc):
    """candump -L into the guest's tmpfs (/tmp), copied to OUT/name.log when
    stopped. Written straight into OUT (a 9p share in the VM) every line was
    a slow write, candump fell behind and the kernel dropped frames from its
    socket (seen: half of a 2 s run's frames missing). -r: 16 MiB socket
    buffer (SO_RCVBUFFORCE as root)."""

    def __init__(self, name, argv, out_dir):
        import shutil
        import tempfile
        self.dest = os.path.join(out_dir, name + ".log")
        tmp = tempfile.mkdtemp(prefix="candump-")
        super().__init__(name, argv, tmp)
        self._shutil = shutil

    def stop(self, timeout_s=10):
        rc = super().stop(timeout_s)
        self._shutil.copyfile(self.log_path, self.dest)
        return rc


def print_log_tails(ctrl=None, drive=None):
    """On a failure: what the controller and the drive sim said last, on
    stderr, so that the test's own output names the cause (a fault, an
    exit, a runtime bound) without the stage's logs. None: not started."""
    if ctrl is not None:
        print("--- controller log (tail)\n" + ctrl.text()[-3000:], file=sys.stderr)
    if drive is not None:
        print("--- drive sim log (tail)\n" + drive.text()[-1500:], file=sys.stderr)


def candump(name, out_dir, ifname, extra=()):
    """candump -L on ifname into OUT/name.log (complete once stopped)."""
    # stdbuf -oL: candump's stdout to a file is block-buffered and the tail
    # is lost when it is terminated.
    p = Capture(name, ["stdbuf", "-oL", "candump", "-L", "-r", str(16 << 20), *extra, ifname], out_dir)
    wait_capturing(p, ifname)
    return p


kMarkerId = 0x7EE  # a COB-ID nothing in the rig uses; parse_candump drops it


def wait_capturing(p, ifname, timeout_s=30):
    # A fixed sleep was not enough in a loaded guest (a capture began 90
    # cycles into the run): send a marker frame until it shows up.
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        subprocess.run(["cansend", ifname, f"{kMarkerId:03X}#"], capture_output=True)
        time.sleep(0.1)
        if f" {kMarkerId:03X}#" in p.text():
            return
        if p.p.poll() is not None:
            raise Fail(f"candump exited: {p.text()}")
    raise Fail(f"candump on {ifname} captured nothing in {timeout_s} s")


def wait_can_socket_ready(n_before=None):
    # candump's raw socket appears in /proc/net/can/raw once bound; without
    # procfs support fall back to a fixed 1 s (the guest is ~10x slower).
    path = "/proc/net/can/raw"
    if not os.access(path, os.R_OK):
        time.sleep(1.0)
        return
    time.sleep(0.3)


def drive_exit(log_text):
    """The fields of ftsmc-drive-sim's exit line (host_sim/drive_sim/main.cpp),
    as strings: syncs, steps, speculated, redone, emcy, tx_dropped,
    tpdo1_dropped ("a,b"), tx_would_block, node<id> (CiA 402 state), t."""
    lines = [l.split("] exit: ", 1)[1] for l in log_text.splitlines() if "] exit: " in l]
    check(lines, "no exit line in the drive sim's log:\n" + log_text[-2000:])
    fields = dict(re.findall(r"(\w+)=(\S+)", lines[-1]))
    m = re.search(r"\(speculated (\d+), redone (\d+)\)", lines[-1])
    if m:
        fields["speculated"], fields["redone"] = m.groups()
    return fields


def tpdo1_dropped(log_text, node_index):
    """TPDO1s of the drive's node_index-th node (0 or 1) that its port refused."""
    e = drive_exit(log_text)
    check("tpdo1_dropped" in e, "no tpdo1_dropped in the drive sim's exit line")
    return int(e["tpdo1_dropped"].split(",")[node_index])


def read_json(path):
    with open(path) as f:
        return json.load(f)


def parse_candump(path):
    """[(t, iface, id, data_hex)] from a candump -L log."""
    frames = []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) != 3 or "#" not in parts[2]:
                continue
            cid, data = parts[2].split("#", 1)
            if int(cid, 16) == kMarkerId:
                continue
            frames.append((float(parts[0].strip("()")), parts[1], int(cid, 16), data))
    return frames


def run_main(fn):
    try:
        fn()
    except Fail as e:
        print("FAIL:", e, file=sys.stderr)
        sys.exit(1)
    print("PASS")
    sys.exit(0)
