#!/usr/bin/env bash
# Builds roft and runs the main job on the bundled data: the whole odometry (roft_vio: RAFT feature
# tracker into VINS-Mono's sliding-window estimator) on the bundled real EuRoC MH_01 excerpt
# (tests/data/euroc/MH_01_10s, 10 s of hand-held excitation), then its KLT baseline, each evaluated
# against the ground truth as evo does (ATE SE3, RPE 1 frame) ->
#   vio_raft/ and vio_klt/: trajectory.tum, trajectory.csv, frames.csv, events.txt, metrics.json,
#   trajectory_xy.png, ate_over_time.png
# and the two smaller programs: RAFT-small flow on a real EuRoC pair (flow.png, flow.flo) and the
# tracker alone on the V1_01 excerpt (track_out/features.csv, track_out/tracks/*.png).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${ROFT_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD" -j"$(nproc)" --target roft_vio roft_flow roft_track
"$BUILD"/examples/roft_vio --tracker raft --out vio_raft
"$BUILD"/examples/roft_vio --tracker klt --out vio_klt
"$BUILD"/examples/roft_flow tests/data/flow/euroc_v2_pair/LK1.png tests/data/flow/euroc_v2_pair/LK2.png \
  --out flow.png --flo flow.flo
"$BUILD"/examples/roft_track tests/data/euroc/V1_01_mini --flow raft --out track_out
