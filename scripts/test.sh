#!/usr/bin/env bash
# Builds roft and runs every test (the README's test command; .ci/run runs it on a fresh clone).
# PyTorch-backed tests are required (ROFT_TORCH_TESTS=ON): nothing is skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${ROFT_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DROFT_TORCH_TESTS=ON
cmake --build "$BUILD" -j"$(nproc)"
ctest --test-dir "$BUILD" --output-on-failure
