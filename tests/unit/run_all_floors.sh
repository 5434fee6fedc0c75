#!/usr/bin/env bash
# tests/run-all's test-count floors: its own stage accounting (the lines from
# "total_pass=0" to build_only, taken from the script itself) run on a fake
# ctest summary. A stage at its floor passes; one test fewer fails it (a
# missing dependency shrinks a label); a stage without a floor fails; every
# stage that run-all runs has a floor; and each floor of a host label is no
# more than the tests this build tree has (else the stage could never pass).
# usage: run_all_floors.sh RUN_ALL BUILD_DIR
set -u
runall=$1 build=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
bad=0
fail() { echo "FAIL: $*" >&2; bad=1; }

sed -n '/^total_pass=0/,/^build_only()/p' "$runall" >"$tmp/accounting.sh"
grep -q '^stage()' "$tmp/accounting.sh" && grep -q '^declare -A floor' "$tmp/accounting.sh" \
  || { echo "FAIL: no floor table or stage() in $runall" >&2; exit 1; }
# shellcheck source=/dev/null
source "$tmp/accounting.sh"
fake_ctest() { echo "100% tests passed, 0 tests failed out of $1"; }

want=${floor["unit (default)"]}
stage "unit (default)" "$tmp/at.log" fake_ctest "$want" >/dev/null 2>&1
[ "$total_fail" -eq 0 ] && [ "$total_pass" -eq "$want" ] \
  || fail "a stage at its floor ($want) gave $total_pass passed, $total_fail failed"
total_pass=0 total_fail=0
stage "unit (default)" "$tmp/below.log" fake_ctest $((want - 1)) >/dev/null 2>"$tmp/below.err"
[ "$total_fail" -ge 1 ] || fail "a stage one test below its floor ($want) did not fail"
grep -q "fewer than its floor of $want" "$tmp/below.err" || fail "no message naming the floor: $(cat "$tmp/below.err")"
total_pass=0 total_fail=0
stage "a stage nobody gave a floor" "$tmp/none.log" fake_ctest 5 >/dev/null 2>&1
[ "$total_fail" -ge 1 ] || fail "a stage without a floor passed"

while read -r name; do
  [ -n "${floor[$name]:-}" ] || fail "run-all runs stage '$name', which has no floor"
done < <(grep -oE '^stage "[^"]+"' "$runall" | sed 's/^stage "//; s/"$//')

count() { ctest --test-dir "$build" -N -L "$1" | grep -cE '^ *Test +#'; }
for pair in "unit (default)=unit" "fuzz (libFuzzer, CAN input)=fuzz" "mcu (QEMU mps2-an386)=mcu" \
            "hil (SocketCAN vcan)=hil" "fault (SocketCAN vcan)=fault" \
            "fault+bus+sja1000 (SJA1000 pair)=^(bus|fault|sja1000)\$"; do
  name=${pair%%=*} label=${pair#*=}
  have=$(count "$label")
  [ "${floor[$name]}" -le "$have" ] || fail "floor of '$name' is ${floor[$name]}, the tree has $have tests of label $label"
  echo "$name: floor ${floor[$name]}, $have in this tree"
done
[ "$bad" -eq 0 ] && echo "run-all floors: ok"
exit "$bad"
