#!/usr/bin/env python3
"""docs/motion.md quotes the motion core's instruction counts on the M4F as
toolchain/bench-motion.sh measures them (QEMU -icount: deterministic counts
for a given image). Fails when the code or the compiler changed them and the
document was not updated; exit 77 (skip) without the image or QEMU.
Usage: motion_doc_figures.py BENCH_SCRIPT MCU_BUILD DOC"""
import os
import re
import shutil
import subprocess
import sys


def main():
    script, build, doc = sys.argv[1:4]
    elf = os.path.join(build, "toolchain", "ftsmc-mcu-motion-bench.elf")
    if not os.path.exists(elf) or shutil.which("qemu-system-arm") is None:
        print("SKIP: %s or qemu-system-arm missing" % elf)
        return 77
    out = subprocess.run(["sh", script, build], capture_output=True, text=True, check=True).stdout
    rows = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) == 5 and f[1].isdigit():
            rows[f[0]] = {"min": int(f[2]), "mean": int(f[3]), "max": int(f[4])}
    total = int(re.search(r"in total: (\d+) instructions", out).group(1))
    begin = int(re.search(r"admission_begin: (\d+) instructions", out).group(1))
    text = open(doc).read()

    def number(s):
        return int(s.replace(" ", ""))

    expected = [
        (r"\| one sample of the check \| (\d+) \| (\d+) \|",
         [rows["admission_sample"]["mean"], rows["admission_sample"]["max"]], "one sample of the check"),
        (r"\| the whole check \(257 samples\) \| ([\d ]+) \|", [total], "the whole check"),
        (r"\| `begin\(\)` \(screen, model constants\) \| (\d+) \|", [begin], "begin()"),
        (r"costs a mean of (\d+)\s+instructions on the M4F, and at most (\d+)",
         [rows["following_cycle"]["mean"], rows["following_cycle"]["max"]], "following"),
        (r"Holding costs (\d+) and moving (\d+)",
         [rows["holding_cycle"]["mean"], rows["moving_cycle"]["mean"]], "holding, moving"),
    ]
    bad = 0
    for pattern, want, what in expected:
        m = re.search(pattern, text)
        if not m:
            print("FAIL: %s: the sentence is not in %s" % (what, doc))
            bad += 1
            continue
        got = [number(g) for g in m.groups()]
        if got != want:
            print("FAIL: %s: %s quotes %s, the bench measures %s" % (what, doc, got, want))
            bad += 1
        else:
            print("ok: %s %s" % (what, got))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
