#!/bin/sh
# Installs the MCU toolchain and emulator (Debian/Ubuntu) when missing.
# Idempotent; prints nothing when everything is present.
set -eu
pkgs="gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm"
missing=""
for p in $pkgs; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done
[ -z "$missing" ] && exit 0
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO=sudo
echo "install-deps: installing$missing"
$SUDO apt-get update -qq
# shellcheck disable=SC2086
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
