#!/usr/bin/python3
"""Compares two trajectory CSVs (ftsmc-controller vs ftsmc-sim) row by row.

usage: compare_csv.py A.csv B.csv [--tol X] [--prefix]
  --tol X    largest accepted |a - b| per value (default 0: bit-identical,
             both tools print floats with %.9g, which round-trips a float)
  --prefix   A may be shorter than B (the controller stops at a fault; the
             in-process simulator keeps going with zero torque)
Prints the number of rows compared and the largest difference per column.
Exit 0 when equal within tolerance. A non-finite value (nan, inf) in a
compared row is a difference whatever the other file holds there: neither
tool may print one (the controller never commands a non-finite torque, and
a NaN state means the loop is broken), and NaN compares false with
everything, so "abs(a - b) > tol" alone would let it pass. A row with
another number of fields than the header is a difference too.
"""
import csv
import math
import sys


def load(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        return header, [[float(x) for x in row] for row in r]


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    tol = 0.0
    if "--tol" in argv:
        tol = float(argv[argv.index("--tol") + 1])
        args.remove(argv[argv.index("--tol") + 1])
    if not (math.isfinite(tol) and tol >= 0.0):
        print(f"--tol {tol}: expected a finite value >= 0")
        return 2
    prefix = "--prefix" in argv
    ha, a = load(args[0])
    hb, b = load(args[1])
    if ha != hb:
        print(f"columns differ: {ha} vs {hb}")
        return 1
    if not prefix and len(a) != len(b):
        print(f"row counts differ: {len(a)} vs {len(b)}")
        return 1
    if len(a) > len(b) or len(a) == 0:
        print(f"row counts: {len(a)} vs {len(b)}")
        return 1
    worst = [0.0] * len(ha)
    first_bad = None
    for k, (ra, rb) in enumerate(zip(a, b)):
        for name, row in ((args[0], ra), (args[1], rb)):
            if len(row) != len(ha):
                print(f"row {k} of {name}: {len(row)} fields, header has {len(ha)}")
                return 1
        for j, (x, y) in enumerate(zip(ra, rb)):
            if not (math.isfinite(x) and math.isfinite(y)):
                print(f"row {k} column {ha[j]}: non-finite value: {x!r} vs {y!r}")
                return 1
            d = abs(x - y)
            if d > worst[j]:
                worst[j] = d
            if not d <= tol and first_bad is None:
                first_bad = (k, ha[j], x, y)
    print(f"compared {len(a)} rows (of {len(b)}), tolerance {tol}")
    print("max |diff| per column: " + ", ".join(f"{h}={w:.3g}" for h, w in zip(ha, worst)))
    if first_bad:
        k, col, x, y = first_bad
        print(f"first difference: row {k} column {col}: {x!r} vs {y!r}")
        return 1
    print("equal" + (" (bit-identical)" if tol == 0 else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
