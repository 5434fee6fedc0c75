#!/usr/bin/python3
"""telemetry-plot on a candump log of the in-process rig: it decodes the
controller telemetry and the drives' PDOs through the EDS files and writes
two PNGs. The log (ControlTask.WritesACandumpLogOfALockstepRunForTheTelemetryPlotTool)
has >= 500 cycles at divider 20 and ends with fault 16 on node 2, so the
counts and the last fault code are known.
usage: telemetry_plot_test.py TOOL LOG OUTDIR"""
import os
import re
import subprocess
import sys

tool, log, outdir = sys.argv[1:4]
r = subprocess.run(["/usr/bin/python3", tool, log, outdir], capture_output=True, text=True, timeout=110)
print(r.stdout, r.stderr)
fail = []
if r.returncode != 0:
    fail.append(f"exit {r.returncode}")
m = re.search(r"telemetry: (\d+) cycle frames \(0x1FF\), (\d+) status frames \(0x2FF\)", r.stdout)
if not m:
    fail.append("no telemetry summary line")
else:
    ncyc, nst = int(m.group(1)), int(m.group(2))
    # >= 500 cycles: >= 25 cycle frames (k % 20 == 0) and >= 25 status frames
    # (k % 20 == 10) plus the one sent when the fault latched.
    if ncyc < 25 or nst < 26:
        fail.append(f"too few telemetry frames: {ncyc} / {nst}")
# A run without service mode: the motion state nibble is 0 (idle), the bus
# state nibble alone is the bus state.
if "telemetry: motion states idle\n" not in r.stdout:
    fail.append("the motion state nibble was not decoded as idle")
if "last fault code 16 (drive_left_operation_enabled) node 2" not in r.stdout:
    fail.append("the fault frame was not decoded as code 16 node 2")
for n in (1, 2):
    m = re.search(rf"drive {n}: (\d+) feedback, (\d+) statusword, (\d+) torque frames", r.stdout)
    if not m or min(int(x) for x in m.groups()) < 500:
        fail.append(f"drive {n}: feedback/statusword/torque not decoded for every cycle")
for png in ("telemetry.png", "drives.png"):
    p = os.path.join(outdir, png)
    if not os.path.exists(p) or os.path.getsize(p) < 10000:
        fail.append(f"{png} missing or empty")
if fail:
    print("FAIL: " + "; ".join(fail), file=sys.stderr)
    sys.exit(1)
print("PASS")
