#!/usr/bin/python3
"""The docs quote the bus tuning the controller runs. A quote is the first
backticked span that starts with a flag within 60 characters after the words
"bus tuning" in README.md or docs/*.md and sets the gain `--v` (a span
without it, such as `--delay-comp 1`, is a change on top of the tuning); it
may wrap across lines and carry other flags (`--wire`); its law flags must be
exactly the ones
ftsmc-controller --print-defaults derives from law::kBusTuning, in any order.
The docs must quote it at least twice (docs/paper-reproduction.md, section 4,
and docs/hil.md).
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
want = dict(zip(flags[::2], flags[1::2]))
# Every law flag of ftsmc-sim / ftsmc-controller (cli::parse_law_flag), so
# that a quote stating one the tuning does not set fails too.
law_flags = {"--n", "--T", "--tf", "--K", "--eps", "--v", "--ntsmc-layer", "--layer-dt", "--beta-p1",
             "--beta-p2", "--tau-min", "--max-error", "--ntsmc-eps", "--delay-comp", "--nominal-m1",
             "--nominal-m2"}
quote = re.compile(r"[Bb]us tuning[^`]{0,60}?`(--[^`]+)`", re.S)
bad, seen = [], 0
for path in [os.path.join(src, "README.md")] + sorted(glob.glob(os.path.join(src, "docs", "*.md"))):
    for m in quote.finditer(open(path).read()):
        words = m.group(1).split()
        got = {w: words[i + 1] for i, w in enumerate(words[:-1]) if w in law_flags}
        if "--v" not in got:
            continue
        seen += 1
        if got != want:
            bad.append(f"{os.path.relpath(path, src)}: `{' '.join(words)}`, the controller runs {want}")
if seen < 2:
    bad.append(f"{seen} quotes of the bus tuning, expected docs/paper-reproduction.md and docs/hil.md")
for b in bad:
    print("FAIL:", b)
print(f"bus tuning {want}: {seen} quotes")
sys.exit(1 if bad else 0)
