#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Builds every libFuzzer target (clang, ASan + UBSan, -fno-sanitize-recover=all) and runs each for a
# bounded time (one target per core at a time) on its committed seed corpus and dictionary
# (tests/fuzz). New inputs go to a work corpus in the build folder; a crash input is saved in
# <build>/crashes/<target>/ and fails the run (copy it into tests/fuzz/regressions/<target>/ when
# fixed: the replay tests keep it forever).
# Usage: .ci/fuzz.sh [seconds per target=20] [build_dir=build-fuzz] [target...]
set -eu
SECONDS_EACH=${1:-20}
BUILD_DIR=${2:-build-fuzz}
[ $# -ge 2 ] && shift 2 || shift $#
TARGETS=${*:-"comm_reply firmware wifi scenario experiment vision_config poses_csv plan study_records options edit truth_csv"}
SRC=$(cd "$(dirname "$0")/.." && pwd)
B="$SRC/$BUILD_DIR"
LOCK=${MOREPUCKS_BUILD_LOCK:-/tmp/morepucks-build.lock}
flock "$LOCK" cmake -S "$SRC" -B "$B" -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" \
  -DMOREPUCKS_BUILD_TESTS=OFF -DMOREPUCKS_BUILD_BENCHMARKS=OFF -DMOREPUCKS_BUILD_GUI=OFF \
  -DMOREPUCKS_BUILD_FUZZERS=ON > "$B.configure.log" 2>&1 || { cat "$B.configure.log"; exit 1; }
exes=""
for t in $TARGETS; do exes="$exes fuzz_$t"; done
# shellcheck disable=SC2086
flock "$LOCK" cmake --build "$B" --target $exes
# One target per core at a time (each libFuzzer run is single-threaded), reported in order.
JOBS=${MOREPUCKS_FUZZ_JOBS:-$(nproc)}
fuzz_one() {
  work="$B/corpus-work/$1"
  crashes="$B/crashes/$1"
  mkdir -p "$work" "$crashes"
  rc=0
  # -timeout: an input that takes longer than 10 s is a hang, reported as a failure (libFuzzer's
  # default of 1200 s never fires within a bounded run).
  "$B/bin/fuzz_$1" -max_total_time="$SECONDS_EACH" -timeout=10 -print_final_stats=1 -dict="$SRC/tests/fuzz/$1.dict" \
    -artifact_prefix="$crashes/" -close_fd_mask=1 "$work" "$SRC/tests/fuzz/corpus/$1" > "$B/fuzz_$1.log" 2>&1 || rc=$?
  echo "$rc" > "$B/fuzz_$1.rc"
}
running=0
for t in $TARGETS; do
  rm -f "$B/fuzz_$t.rc"
  fuzz_one "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$JOBS" ]; then wait; running=0; fi
done
wait
status=0
for t in $TARGETS; do
  echo "== fuzz_$t: ${SECONDS_EACH} s"
  if [ "$(cat "$B/fuzz_$t.rc" 2>/dev/null)" != "0" ]; then
    tail -60 "$B/fuzz_$t.log"
    echo "fuzz_$t FAILED: crash input(s) in $B/crashes/$t"
    status=1
  fi
  grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|^Done" "$B/fuzz_$t.log" || true
done
exit "$status"
