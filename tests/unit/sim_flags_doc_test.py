#!/usr/bin/python3
"""docs/ftsmc-sim.md's defaults are ftsmc-sim's: a run given every flag of
the table at its documented default writes the same summary, byte for byte,
as the run given none, for the paper's law (with the printed v and with
v = 20, which reaches the NTSMC phase) and for each baseline (whose
gains only act with --law; the summary of a faulted run, exit 1, as well).
Flags documented as "off", "none" or "stdout"
are switches or outputs, not values, and are left out.
usage: sim_flags_doc_test.py FTSMC_SIM SOURCE_DIR"""
import math
import os
import re
import struct
import subprocess
import sys

sim, src = sys.argv[1], sys.argv[2]
rows = [l for l in open(os.path.join(src, "docs", "ftsmc-sim.md")).read().splitlines() if l.startswith("| `--")]
flags, bad = [], []
for row in rows:
    cells = [c.strip() for c in row.strip().strip("|").split(" | ")]
    names = re.findall(r"`(--[A-Za-z0-9-]+(?:/\d)?)(?: [^`]*)?`", cells[0])
    defaults = [d.strip() for d in cells[-1].split(",")]
    if defaults[0] in ("off", "none", "stdout"):
        continue
    # `--ud-amp1/2 X` stands for --ud-amp1 and --ud-amp2.
    expanded = []
    for n in names:
        m = re.fullmatch(r"(--[a-z-]+)(\d)/(\d)", n)
        expanded += [m.group(1) + m.group(2), m.group(1) + m.group(3)] if m else [n]
    if len(expanded) != len(defaults):
        bad.append(f"row {cells[0]}: {len(expanded)} flags, {len(defaults)} defaults")
        continue
    for n, d in zip(expanded, defaults):
        d = {"pi/6": repr(math.pi / 6), "pi/3": repr(math.pi / 3)}.get(d, d)
        if n in ("--true-m1", "--true-m2"):
            # The plant's default masses are the firmware's float model
            # (kPaperTrueModel) widened to double: 0.8 there is the float
            # nearest 0.8, which the table prints as 0.8.
            d = repr(struct.unpack("f", struct.pack("f", float(d)))[0])
        if n == "--ntsmc-layer" or n == "--law":
            d = d.split("|")[0]
        flags += [n, d]


def summary(args):
    p = subprocess.run([sim, *args, "--summary-json", "-"], capture_output=True, text=True)
    if p.returncode not in (0, 1):  # 1: the law faulted (the printed v = 5 does)
        bad.append(f"ftsmc-sim {' '.join(args)}: exit {p.returncode}: {p.stderr.strip()[:300]}")
    return p.stdout


if len(flags) < 2 * 30:
    bad.append(f"only {len(flags) // 2} documented defaults parsed")
given = [f for i in range(0, len(flags), 2) if flags[i] != "--law" for f in flags[i:i + 2]]
# The printed v = 5 faults before tf, where the NTSMC's flags would act:
# the law also runs with v = 20 (given after the defaults, so it wins).
for case in (["--law", "ftsmc"], ["--law", "ftsmc", "--v", "20"], ["--law", "ctc-pd"], ["--law", "bl-smc"],
             ["--law", "ntsmc"]):
    if summary(case) != summary(["--law", case[1], *given, *case[2:]]):
        bad.append(f"{' '.join(case)}: the documented defaults change the summary")
for b in bad:
    print("FAIL:", b)
print(f"{len(flags) // 2} documented defaults: {' '.join(flags)}")
sys.exit(1 if bad else 0)
