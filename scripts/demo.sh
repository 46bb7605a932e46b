#!/usr/bin/env bash
# Builds roft and runs the main programs on the bundled data:
#  1. RAFT-small optical flow on a real EuRoC pair (752x480) -> flow.png (Middlebury colours), flow.flo;
#  2. the robust feature tracker (RAFT flow, KD-tree rejector) on the bundled real EuRoC V1_01
#     excerpt (40 frames) -> track_out/features.csv and track_out/tracks/*.png (colour = track length).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${ROFT_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD" -j"$(nproc)" --target roft_flow roft_track
"$BUILD"/examples/roft_flow tests/data/flow/euroc_v2_pair/LK1.png tests/data/flow/euroc_v2_pair/LK2.png \
  --out flow.png --flo flow.flo
"$BUILD"/examples/roft_track tests/data/euroc/V1_01_mini --flow raft --out track_out
