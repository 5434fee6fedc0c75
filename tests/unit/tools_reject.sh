#!/usr/bin/env bash
# ftsmc-controller and ftsmc-drive-sim reject each invalid flag or value
# before touching the bus: exit status 2, a one-line error naming the flag,
# and no output files. (A valid command line gets past parsing: without a
# CAN interface it exits 1, not 2.)
set -u
ctrl=$1 drive=$2
d=$(mktemp -d); trap 'rm -rf "$d"' EXIT
fail=0
expect_reject() {  # tool, expected-text-in-message, args...
  local tool=$1 want=$2; shift 2
  rm -f "$d"/*
  local extra=()
  [ "$tool" = "$ctrl" ] && extra=(--csv "$d/out.csv" --summary-json "$d/out.json")
  "$tool" --iface nosuchcan0 "${extra[@]}" "$@" 2>"$d/err" >/dev/null
  local rc=$?
  local msg; msg=$(cat "$d/err")
  local lines; lines=$(wc -l < "$d/err")
  if [ $rc -ne 2 ]; then echo "FAIL [$(basename "$tool") $*]: exit $rc, want 2 ($msg)" >&2; fail=1; fi
  if ! grep -qF -- "$want" "$d/err"; then echo "FAIL [$(basename "$tool") $*]: '$msg' does not name $want" >&2; fail=1; fi
  if [ "$lines" -ne 1 ]; then echo "FAIL [$(basename "$tool") $*]: $lines lines of error, want 1" >&2; fail=1; fi
  if ls "$d"/out.* >/dev/null 2>&1; then echo "FAIL [$(basename "$tool") $*]: wrote output" >&2; fail=1; fi
  echo "ok: $(basename "$tool") [$*] -> $msg"
}
for a in "--rate-hz 5" "--rate-hz 1e3" "--duration 0" "--duration nan" "--torque-limit 400" \
         "--torque-limit -1" "--nodes 1,1" "--nodes 1,200" "--nodes 1" "--miss-limit 0" \
         "--miss-limit x" "--hb-timeout-ms 0" "--sdo-timeout-ms -5" "--feedback-timeout-ms 1e9" \
         "--boot-timeout-ms 700000" "--v 0" "--eps nan" "--ntsmc-layer odd" "--layer-dt 2" \
         "--frames-lost-limit -1" "--frames-lost-limit 2000000" "--store cfg.rec" "--script-out run.txt" "--bogus 1" "--v"; do
  set -- $a
  expect_reject "$ctrl" "$1" $a
done
for a in "--nodes 1,1" "--nodes 0,2" "--rate-hz 0" "--heartbeat-ms 70000" "--watchdog-syncs 0" \
         "--watchdog-ms -1" "--sync-period-us 2000000" "--sync-timeout-periods x" \
         "--torque-limit 400" "--position-limit 0" "--velocity-limit nan" "--max-runtime -1" \
         "--controller-node 128" "--seed -1" "--inject 1:10" "--inject 1:10:bogus" \
         "--inject 1:10:drop:0" "--inject 1:10:delay" "--inject 1:5:sdo-silent" "--inject 1:1:cobid:1" \
         "--inject 9:10:dup" "--bogus" "--iface"; do
  set -- $a
  want=$1
  case "$a" in "--inject 9:10:dup") want="node 9";; esac
  expect_reject "$drive" "$want" $a
done
# Valid command lines get past parsing (exit 1: no CAN interface here).
"$ctrl" --iface nosuchcan0 --paper-params --v 20 --frames-lost-limit 5 --csv "$d/x.csv" 2>/dev/null; rc=$?
[ $rc -eq 1 ] || { echo "FAIL: valid controller flags: exit $rc, want 1 (no interface)" >&2; fail=1; }
"$ctrl" --iface nosuchcan0 --service --store "$d/cfg.rec" 2>/dev/null; rc=$?
[ $rc -eq 1 ] || { echo "FAIL: valid controller flags: exit $rc, want 1 (no interface)" >&2; fail=1; }
"$drive" --iface nosuchcan0 --inject 1:10:drop:3 --inject 2:0:sdo-silent --seed 7 2>/dev/null; rc=$?
[ $rc -eq 1 ] || { echo "FAIL: valid drive-sim flags: exit $rc, want 1 (no interface)" >&2; fail=1; }
exit $fail
