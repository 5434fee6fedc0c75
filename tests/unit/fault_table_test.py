#!/usr/bin/python3
"""The fault table (docs/faults.md) and the fault matrix agree: every test
that hil_fault.py --list registers (one per SCENARIOS entry, which CMake
reads) is named in the table's test column, and every name in that column
that reads as a fault-matrix test (Fault...) is one of them. The rows the
matrix does not inject (unit, protocol and other HIL tests) name their own
tests, which this does not check.
usage: fault_table_test.py SOURCE_DIR"""
import os
import re
import subprocess
import sys

src = sys.argv[1]
listed = subprocess.run([sys.executable, os.path.join(src, "tests", "fault", "hil_fault.py"), "--list"],
                        capture_output=True, text=True, check=True).stdout.split()
matrix = {line.split(":")[1] for line in listed}
rows = [l for l in open(os.path.join(src, "docs", "faults.md")).read().splitlines()
        if l.startswith("| ") and not l.startswith("| fault ")]
named = set()
for row in rows:
    cells = [c.strip() for c in row.strip("|").split(" | ")]
    named |= set(re.findall(r"`([A-Za-z0-9_.*]+)`", cells[-1]))
bad = []
if len(matrix) != len(listed) or not matrix:
    bad.append(f"hil_fault.py --list: {len(listed)} lines, {len(matrix)} distinct tests")
bad += [f"{t}: in the fault matrix, not in docs/faults.md" for t in sorted(matrix - named)]
bad += [f"{t}: in docs/faults.md, not in the fault matrix (hil_fault.py SCENARIOS)"
        for t in sorted(n for n in named - matrix if n.startswith("Fault"))]
for b in bad:
    print("FAIL:", b)
print(f"{len(matrix)} fault-matrix tests, {len(rows)} table rows, {len(named)} test names in them")
sys.exit(1 if bad else 0)
