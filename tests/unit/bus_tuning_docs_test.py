#!/usr/bin/python3
"""The docs quote the bus tuning the controller runs: every backticked
`--v X --ntsmc-layer L --eps E --layer-dt D` in README.md and docs/*.md (a
quote may wrap across lines) equals the law flags ftsmc-controller
--print-defaults derives from law::kBusTuning, and the docs quote it at
least once (docs/paper-reproduction.md, section 4, defines it).
usage: bus_tuning_docs_test.py SOURCE_DIR FTSMC_CONTROLLER"""
import glob
import json
import os
import re
import subprocess
import sys

src, ctrl = sys.argv[1], sys.argv[2]
flags = json.loads(subprocess.run([ctrl, "--print-defaults"], capture_output=True, text=True,
                                  check=True).stdout)["bus_tuning_flags"]
want = " ".join(flags)
quote = re.compile(r"`(--v\s+\S+\s+--ntsmc-layer\s+\S+\s+--eps\s+\S+\s+--layer-dt\s+[^\s`]+)")
bad, seen = [], 0
for path in [os.path.join(src, "README.md")] + sorted(glob.glob(os.path.join(src, "docs", "*.md"))):
    for m in quote.finditer(open(path).read()):
        seen += 1
        got = " ".join(m.group(1).split())
        if got != want:
            bad.append(f"{os.path.relpath(path, src)}: `{got}`, the controller runs `{want}`")
if seen == 0:
    bad.append("no doc quotes the bus tuning")
for b in bad:
    print("FAIL:", b)
print(f"bus tuning `{want}`: {seen} quotes")
sys.exit(1 if bad else 0)
