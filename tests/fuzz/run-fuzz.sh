#!/usr/bin/env bash
# Builds the libFuzzer harness with clang (ASan + UBSan) and runs it for a
# bounded number of inputs (a test with a fixed budget, not a campaign).
# Usage: run-fuzz.sh SOURCE_DIR BUILD_DIR [RUNS]
set -euo pipefail
src=$1 out=$2 runs=${3:-3000}
cxx=${FTSMC_FUZZ_CXX:-clang++}
command -v "$cxx" >/dev/null || { echo "run-fuzz: $cxx not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 1; }
mkdir -p "$out/corpus"
bin=$out/fuzz_bus
# Rebuild when any source is newer than the binary.
if [ ! -x "$bin" ] || [ -n "$(find "$src/firmware" "$src/hal/include" "$src/host_sim/drive_sim" "$src/host_sim/plant" "$src/tests/fuzz" -newer "$bin" -name '*.[ch]pp' | head -1)" ]; then
  "$cxx" -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
    -I"$src/firmware/include" -I"$src/hal/include" -I"$src/host_sim/drive_sim" -I"$src/host_sim/plant" \
    "$src/tests/fuzz/fuzz_bus.cpp" "$src"/firmware/src/*.cpp "$src"/firmware/src/canopen/*.cpp \
    "$src/host_sim/drive_sim/drive_core.cpp" "$src/host_sim/plant/two_link_plant.cpp" -o "$bin"
fi
# Inputs that once failed run first, each exactly once (deterministic,
# whatever the campaign below happens to find).
"$bin" -runs=1 "$src"/tests/fuzz/regressions/* 2>&1 | tail -3
# A seed: one quiet record per step, so the first input already runs the
# boot sequence and the cyclic exchange.
[ -n "$(ls -A "$out/corpus")" ] || printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x3f\x03%.0s' $(seq 1 8) > "$out/corpus/seed"
"$bin" -runs="$runs" -seed=1 -max_len=512 -timeout=60 -rss_limit_mb=2048 "$out/corpus" 2>&1 | tail -5
