#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The soak test: the simulated arena of soak-arena.json, 16 emulated e-pucks, for MINUTES (30 by
# default; .ci/test runs 2) with faults at intervals scaled from the 30-minute soak: a robot's link
# killed every 2 minutes (then the robot put back), 5 % of replies lost, a 1 s camera stall every
# 5 minutes, one controller that throws once. It fails unless every fault is answered by its event
# and a stop of the robots it concerns, every frame is in poses.csv, resident memory grows by at
# most 5 MB after the first minute and open descriptors do not grow. Figures: OUT/soak.json.
# Usage: tests/soak/soak.sh [minutes=30] [build_dir=build] [out=<build_dir>/soak-<minutes>min]
set -euo pipefail
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
MINUTES=${1:-30}
BUILD=${2:-build}
case "$BUILD" in /*) ;; *) BUILD="$SRC/$BUILD" ;; esac
OUT=${3:-$BUILD/soak-${MINUTES}min}
DRIVER="$BUILD/tests/morepucks_soak"
[ -x "$DRIVER" ] || { echo "soak: $DRIVER is not built (cmake --build $BUILD --target morepucks_soak)" >&2; exit 1; }
rm -rf "$OUT"
echo "== soak: $MINUTES min, 16 emulated e-pucks, into $OUT"
status=0
"$DRIVER" --minutes "$MINUTES" --experiment "$SRC/tests/soak/soak-arena.json" --out "$OUT" || status=$?
[ -f "$OUT/soak.json" ] && cat "$OUT/soak.json"
exit "$status"
