#!/usr/bin/env bash
# Smoke test of the SocketCAN environment, meant to run under the runner:
#   host_sim/scripts/vcan-run -- bash tests/hil/vcan_smoke.sh
# Checks that $FTSMC_CAN_IFACE exists, is a vcan and is up, then sends three
# frames with cansend and checks candump received exactly those, in order
# (which also proves socket(PF_CAN, SOCK_RAW, CAN_RAW) works). Exit 0 = pass.
set -euo pipefail

fail() {
  echo "vcan_smoke: FAIL: $*" >&2
  exit 1
}

iface=${FTSMC_CAN_IFACE:-}
if [[ -z $iface ]]; then
  echo "vcan_smoke: SKIP: FTSMC_CAN_IFACE is not set (run me through host_sim/scripts/vcan-run)" >&2
  exit 77
fi
for tool in ip candump cansend; do
  command -v "$tool" >/dev/null || fail "$tool not found (apt-get install iproute2 can-utils)"
done
link=$(ip -d link show dev "$iface" 2>/dev/null) || fail "interface $iface does not exist"
grep -qw vcan <<<"$link" || fail "$iface is not a vcan interface: $link"
grep -q '[<,]UP[,>]' <<<"$link" || fail "$iface is not up: $link"

# Standard, extended (29-bit) and remote frame; candump -L prints them in
# this same notation.
frames=(123#DEADBEEF 12345678#0011223344556677 321#R)

out=$(mktemp)
trap 'rm -f "$out"; [[ -n ${dump_pid:-} ]] && kill "$dump_pid" 2>/dev/null || true' EXIT
# 30 s bound: guest code runs ~10x slower than native, but this takes < 1 s.
timeout 30 candump -L -n "${#frames[@]}" "$iface" >"$out" &
dump_pid=$!

# Send only once candump's socket is bound, or frames are lost. An
# unfiltered raw socket on $iface shows up in the kernel's rx_all receive
# list as "<iface> 000 00000000 <fn> <data> <matches> raw". If procfs lacks
# the list, wait 2 s instead (binding takes well under that, even on TCG).
rcvlist=/proc/net/can/rcvlist_all
bound() {
  local dev id mask rest
  while read -r dev id mask rest; do
    [[ $dev == "$iface" && $id == 000 && $mask == 00000000 && $rest == *raw ]] && return 0
  done <"$rcvlist"
  return 1
}
ready=0
for ((i = 0; i < 200; i++)); do # at most ~10 s
  [[ -r $rcvlist ]] || break
  bound && { ready=1; break; }
  kill -0 "$dump_pid" 2>/dev/null || break
  sleep 0.05
done
((ready)) || sleep 2
kill -0 "$dump_pid" 2>/dev/null || fail "candump exited early: $(cat "$out")"

for f in "${frames[@]}"; do
  cansend "$iface" "$f" || fail "cansend $iface $f failed"
done

status=0
wait "$dump_pid" || status=$?
dump_pid=
((status == 0)) || fail "candump did not receive ${#frames[@]} frames (status $status); got: $(cat "$out")"

# Lines look like "(1702570000.123456) vcan0 123#DEADBEEF".
mapfile -t got < <(awk '{print $3}' "$out")
[[ "${got[*]}" == "${frames[*]}" ]] || fail "sent '${frames[*]}', candump saw '${got[*]}'"
echo "vcan_smoke: PASS: $iface is up, ${#frames[@]} frames sent and received (${got[*]})"
