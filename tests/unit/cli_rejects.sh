#!/usr/bin/env bash
# ftsmc-sim rejects each invalid parameter: exit status 2, a one-line error
# naming the flag and the violated condition, and no output files.
set -u
sim=$1
d=$(mktemp -d); trap 'rm -rf "$d"' EXIT
fail=0
expect_reject() {  # expected-flag-in-message, args...
  local want=$1; shift
  rm -f "$d"/*
  "$sim" "$@" --csv "$d/out.csv" --summary-json "$d/out.json" --duration 0.01 2>"$d/err" >/dev/null
  local rc=$?
  local msg; msg=$(cat "$d/err")
  local lines; lines=$(wc -l < "$d/err")
  if [ $rc -ne 2 ]; then echo "FAIL [$*]: exit $rc, want 2" >&2; fail=1; fi
  if ! grep -qF -- "$want" "$d/err"; then echo "FAIL [$*]: message '$msg' does not name $want" >&2; fail=1; fi
  if [ "$lines" -ne 1 ]; then echo "FAIL [$*]: $lines lines of error, want 1" >&2; fail=1; fi
  if ls "$d"/out.* >/dev/null 2>&1 || ls "$d"/*.tmp >/dev/null 2>&1; then echo "FAIL [$*]: wrote output" >&2; fail=1; fi
  [ $fail -eq 0 ] && echo "ok: [$*] -> $msg"
}
expect_reject --n --n 1
expect_reject --n --n 2
expect_reject --n --n nan
expect_reject --T --T 0
expect_reject --T --T 6
expect_reject --tf --tf 5000
expect_reject --beta-p1 --beta-p1 4
expect_reject --beta-p2 --beta-p2 2
expect_reject --beta-p1/--beta-p2 --beta-p1 7
expect_reject --K --K 0
expect_reject --eps --eps -1
expect_reject --v --v 0
expect_reject --v --v abc
expect_reject --tau-min --tau-min 0
expect_reject --nominal-m1 --nominal-m1 0
expect_reject --layer-dt --layer-dt -1
expect_reject --ntsmc-layer --ntsmc-layer weird
expect_reject --duration --duration 0
expect_reject --rate-hz --rate-hz 1
expect_reject --delay-samples --delay-samples -1
expect_reject --bogus --bogus 1
expect_reject --v --v
# --script: the first malformed line, as FILE:LINE: reason (docs/ftsmc-sim.md).
sd=$(mktemp -d); trap 'rm -rf "$d" "$sd"' EXIT
printf '# ok\n10 move 0.1 0.2 1\n5 hold\n' > "$sd/order.txt"
printf '1 move 0.1 0.2\n' > "$sd/args.txt"
printf '1 set law-parameters.nope 1\n' > "$sd/name.txt"
printf '1 waypoint 20000 1 2\n' > "$sd/waypoint.txt"
printf '1 hold\n' > "$sd/ok.txt"
expect_reject "$sd/order.txt:3: cycle index 5 is before" --script "$sd/order.txt"
expect_reject "$sd/args.txt:1: move: expected 3 arguments" --script "$sd/args.txt"
expect_reject "$sd/name.txt:1: set: 'law-parameters.nope'" --script "$sd/name.txt"
expect_reject "$sd/waypoint.txt:1: waypoint: reserved" --script "$sd/waypoint.txt"
expect_reject "--script: cannot read" --script "$sd/missing.txt"
expect_reject "--script: service mode runs --law ftsmc only" --script "$sd/ok.txt" --law ctc-pd
expect_reject "--script: service mode needs an integer --rate-hz" --script "$sd/ok.txt" --rate-hz 999.5
# A valid run does write both files.
"$sim" --duration 0.01 --csv "$d/ok.csv" --summary-json "$d/ok.json" || { echo "FAIL: valid run exit $?" >&2; fail=1; }
[ -s "$d/ok.csv" ] && [ -s "$d/ok.json" ] || { echo "FAIL: valid run wrote no files" >&2; fail=1; }
# Output to a non-regular file (a FIFO here, as /dev/null would be) is
# written in place: the atomic rename must never replace the node itself.
mkfifo "$d/fifo"
timeout 10 cat "$d/fifo" > "$d/fifo.out" &   # bounded: with a rename nobody ever writes it
"$sim" --duration 0.01 --summary-json "$d/fifo" || { echo "FAIL: writing to a FIFO: exit $?" >&2; fail=1; }
wait
[ -p "$d/fifo" ] || { echo "FAIL: the FIFO was replaced by a regular file" >&2; fail=1; }
grep -q '"e_tf"' "$d/fifo.out" || { echo "FAIL: nothing arrived through the FIFO" >&2; fail=1; }
exit $fail
