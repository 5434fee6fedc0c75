#!/usr/bin/env bash
# ftsmc-study on the command line: the same seed gives the same CSV bytes
# for 1 and 2 threads (and another seed other bytes); design --check-v
# exits 1 for a v below the bound and 0 above it; bad flags exit 2.
set -u
study=$1
d=$(mktemp -d); trap 'rm -rf "$d"' EXIT
fail=0
common=(mc --runs 6 --duration 3 --rates 500 --no-progress)
"$study" "${common[@]}" --seed 5 --threads 1 --csv "$d/a.csv" || { echo "FAIL: mc exit $?" >&2; fail=1; }
"$study" "${common[@]}" --seed 5 --threads 2 --csv "$d/b.csv" || fail=1
"$study" "${common[@]}" --seed 6 --threads 2 --csv "$d/c.csv" || fail=1
[ "$(wc -l < "$d/a.csv")" -eq 7 ] || { echo "FAIL: want header + 6 rows" >&2; fail=1; }
cmp -s "$d/a.csv" "$d/b.csv" || { echo "FAIL: 1 and 2 threads differ" >&2; fail=1; }
cmp -s "$d/a.csv" "$d/c.csv" && { echo "FAIL: seeds 5 and 6 gave the same bytes" >&2; fail=1; }
bound=$("$study" design | sed -nE 's/.*"v_bound": ([0-9.eE+-]+).*/\1/p')
[ -n "$bound" ] || { echo "FAIL: design printed no v_bound" >&2; fail=1; }
low=$(python3 -c "print($bound * 0.9)"); high=$(python3 -c "print($bound * 1.1)")
"$study" design --check-v "$low" >/dev/null 2>"$d/err"; rc=$?
[ $rc -eq 1 ] && grep -q FAILS "$d/err" || { echo "FAIL: v = $low below $bound: exit $rc, $(cat "$d/err")" >&2; fail=1; }
"$study" design --check-v "$high" >/dev/null 2>"$d/err"; rc=$?
[ $rc -eq 0 ] && grep -q meets "$d/err" || { echo "FAIL: v = $high above $bound: exit $rc" >&2; fail=1; }
"$study" mc --m1 0.5:0.1 >/dev/null 2>&1; rc=$?
[ $rc -eq 2 ] || { echo "FAIL: an empty interval: exit $rc, want 2" >&2; fail=1; }
"$study" mc --law ctc-pd --ctc-wn 0 >/dev/null 2>&1; rc=$?
[ $rc -eq 2 ] || { echo "FAIL: an invalid gain: exit $rc, want 2" >&2; fail=1; }
[ $fail -eq 0 ] && echo "ftsmc-study cli ok (v_bound $bound)"
exit $fail
