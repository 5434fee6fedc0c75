#!/usr/bin/env bash
# The rig's flags reject invalid values before touching CAN: exit 2
# and a message naming the flag. ftsmc-controller --telemetry-divider below 8
# (the bus budget) or negative; ftsmc-drive-sim --boot-delay-ms not a number
# or above 10 s. --spin-us (both tools) not a number, negative or
# above 100000. Valid values are not rejected as usage errors (exit != 2).
set -u
ctrl=$1 drive=$2
fail=0
expect() {  # want-rc(2|not2) flag-in-message cmd...
  local want=$1 flag=$2; shift 2
  local err; err=$(FTSMC_CAN_IFACE=nosuchcan0 timeout 10 "$@" --iface nosuchcan0 2>&1 >/dev/null)
  local rc=$?
  if [ "$want" = 2 ]; then
    if [ $rc -ne 2 ] || ! grep -qF -- "$flag" <<<"$err"; then echo "FAIL [$*]: exit $rc: $err" >&2; fail=1; else echo "ok: [$*] -> $err"; fi
  else
    if [ $rc -eq 2 ]; then echo "FAIL [$*]: rejected as usage: $err" >&2; fail=1; else echo "ok: [$*] accepted (exit $rc: no CAN here)"; fi
  fi
}
expect 2 --telemetry-divider "$ctrl" --telemetry-divider 7
expect 2 --telemetry-divider "$ctrl" --telemetry-divider -1
expect 2 --telemetry-divider "$ctrl" --telemetry-divider x
expect ok --telemetry-divider "$ctrl" --telemetry-divider 8
expect ok --telemetry-divider "$ctrl" --telemetry-divider 0
expect 2 --boot-delay-ms "$drive" --boot-delay-ms x
expect 2 --boot-delay-ms "$drive" --boot-delay-ms 10001
expect ok --boot-delay-ms "$drive" --boot-delay-ms 300 --max-runtime 0.1
for tool in "$ctrl" "$drive"; do
  expect 2 --spin-us "$tool" --spin-us x
  expect 2 --spin-us "$tool" --spin-us -1
  expect 2 --spin-us "$tool" --spin-us 100001
done
expect ok --spin-us "$ctrl" --spin-us 200
expect ok --spin-us "$drive" --spin-us 200 --max-runtime 0.1
expect ok --no-speculate "$drive" --no-speculate --max-runtime 0.1
exit $fail
