#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Builds the comm reply-parser fuzzer with clang and runs it for a bounded time.
# Usage: .ci/fuzz-comm.sh [seconds=60] [build_dir=build-fuzz]
set -eu
SECONDS_TO_RUN=${1:-60}
BUILD_DIR=${2:-build-fuzz}
SRC=$(cd "$(dirname "$0")/.." && pwd)
LOCK=${MOREPUCKS_BUILD_LOCK:-/tmp/morepucks-build.lock}
flock "$LOCK" cmake -S "$SRC" -B "$SRC/$BUILD_DIR" -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMOREPUCKS_BUILD_TESTS=OFF -DMOREPUCKS_BUILD_BENCHMARKS=OFF \
  -DMOREPUCKS_BUILD_GUI=OFF -DMOREPUCKS_BUILD_FUZZERS=ON
flock "$LOCK" cmake --build "$SRC/$BUILD_DIR" --target fuzz_comm_reply
CORPUS="$SRC/$BUILD_DIR/fuzz-corpus-comm"
mkdir -p "$CORPUS"
exec "$SRC/$BUILD_DIR/bin/fuzz_comm_reply" -max_total_time="$SECONDS_TO_RUN" -print_final_stats=1 "$CORPUS"
