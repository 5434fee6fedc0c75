#!/usr/bin/env bash
# install-deps names a missing tool in one line and fails, before anything
# runs: with every package installed, a PATH that lacks strace (the
# benchmark rig's syscall counter, which a fresh Debian does not have) must
# give exit 1 and one line naming "strace (bench)". The same call with the
# full PATH must pass, so the check does not fail for a tool that is there.
set -u
deps=$1
d=$(mktemp -d); trap 'rm -rf "$d"' EXIT
fail=0
"$deps" build plots hil fuzz mcu bench 2>"$d/err0"; rc=$?
if [ $rc -ne 0 ]; then echo "FAIL: full PATH: exit $rc: $(cat "$d/err0")" >&2; fail=1; fi
mkdir "$d/bin"
# One ln per directory (the first directory on PATH wins, as in a lookup;
# ln refuses the names already linked and goes on), then strace goes.
for dir in /usr/local/bin /usr/bin /usr/sbin /bin /sbin; do
  [ -d "$dir" ] && ln -s "$dir"/* "$d/bin/" 2>/dev/null
done
rm -f "$d/bin/strace"
PATH="$d/bin" "$deps" bench hil 2>"$d/err1"; rc=$?
msg=$(cat "$d/err1")
if [ $rc -ne 1 ]; then echo "FAIL: no strace: exit $rc, want 1 ($msg)" >&2; fail=1; fi
if [ "$(wc -l <"$d/err1")" -ne 1 ]; then echo "FAIL: no strace: want one line, got: $msg" >&2; fail=1; fi
grep -qF 'strace (bench)' "$d/err1" || { echo "FAIL: no strace: '$msg' does not name strace (bench)" >&2; fail=1; }
echo "ok: no strace -> $msg"
exit $fail
