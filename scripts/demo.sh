#!/usr/bin/env bash
# Builds roft and runs the main program on the bundled data: RAFT-small optical flow on the real
# EuRoC pair (752x480), written to flow.png (Middlebury colours) and flow.flo.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${ROFT_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD" -j"$(nproc)" --target roft_flow
"$BUILD"/examples/roft_flow tests/data/flow/euroc_v2_pair/LK1.png tests/data/flow/euroc_v2_pair/LK2.png \
  --out flow.png --flo flow.flo
