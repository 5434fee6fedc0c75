#!/usr/bin/python3
"""tests/hil/compare_csv.py (the bit-identity oracle of the lockstep and
flood rows) against hand-made CSVs: equal files pass; a NaN or inf in one
column fails, also where both files hold it; a difference above --tol
fails and one at it passes; a short row fails; --prefix accepts a shorter
first file and still checks its rows.
usage: compare_csv_test.py PATH/TO/compare_csv.py"""
import os
import subprocess
import sys
import tempfile

HEADER = "t,q1,u1"
ROWS = ["0,0.5,1.25", "0.001,0.500012,-3.5", "0.002,0.500049,2"]


def write(d, name, rows, header=HEADER):
    path = os.path.join(d, name)
    with open(path, "w") as f:
        f.write(header + "\n" + "".join(r + "\n" for r in rows))
    return path


def run(tool, *args):
    p = subprocess.run([sys.executable, tool, *args], capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def main():
    tool = sys.argv[1]
    failures = []

    def expect(what, rc_want, args, needle=None):
        rc, text = run(tool, *args)
        ok = rc == rc_want and (needle is None or needle in text)
        print(f"{'ok  ' if ok else 'FAIL'} {what}: exit {rc} (want {rc_want})")
        if not ok:
            failures.append(what)
            print(text)

    with tempfile.TemporaryDirectory() as d:
        ref = write(d, "ref.csv", ROWS)
        expect("identical files are bit-identical", 0, [ref, write(d, "same.csv", ROWS)], "bit-identical")
        # NaN in one column (u1 of row 1): NaN - y is NaN, "NaN > tol" is false.
        nan_u = write(d, "nan.csv", [ROWS[0], "0.001,0.500012,nan", ROWS[2]])
        expect("NaN in one column of the first file fails", 1, [nan_u, ref], "column u1")
        expect("NaN in one column of the second file fails", 1, [ref, nan_u], "column u1")
        expect("NaN in the same place in both files fails", 1, [nan_u, nan_u], "non-finite")
        expect("NaN fails under a tolerance too", 1, [nan_u, ref, "--tol", "1e9"], "non-finite")
        inf_q = write(d, "inf.csv", [ROWS[0], "0.001,inf,-3.5", ROWS[2]])
        expect("inf in one column fails", 1, [inf_q, ref], "column q1")
        # q1 of row 2 off by 1e-6: the exact check fails, --tol at the
        # difference (with float rounding margin) passes, below it fails.
        off = write(d, "off.csv", [ROWS[0], ROWS[1], "0.002,0.500050,2"])
        expect("a difference fails the exact comparison", 1, [off, ref], "row 2 column q1")
        expect("a difference within --tol passes", 0, [off, ref, "--tol", "1.000001e-6"])
        expect("a difference above --tol fails", 1, [off, ref, "--tol", "0.99e-6"], "row 2 column q1")
        short = write(d, "short.csv", [ROWS[0], "0.001,0.500012", ROWS[2]])
        expect("a row with a missing field fails", 1, [short, ref], "fields")
        head = write(d, "head.csv", ROWS[:2])
        expect("a shorter file fails without --prefix", 1, [head, ref], "row counts")
        expect("a shorter file passes as a prefix", 0, [head, ref, "--prefix"])
        nan_head = write(d, "nanhead.csv", [ROWS[0], "0.001,nan,-3.5"])
        expect("NaN in a prefix fails", 1, [nan_head, ref, "--prefix"], "non-finite")
        expect("a longer first file fails as a prefix", 1, [ref, head, "--prefix"], "row counts")
        expect("other columns fail", 1, [write(d, "cols.csv", ROWS, "t,q2,u1"), ref], "columns differ")
    if failures:
        print(f"{len(failures)} case(s) failed: {failures}")
        return 1
    print("all cases passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
