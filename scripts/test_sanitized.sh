#!/usr/bin/env bash
# Builds roft's whole test suite (tests, examples, benchmarks) with AddressSanitizer +
# UndefinedBehaviorSanitizer (ROFT_SANITIZE=ON: every finding fatal) and runs every test.
# Debian's clang 14 at -O1: a sanitized build costs about what an unsanitized gcc -O3 one does, against 3.6x
# with gcc -O3 (docs/robustness.md section 4), which CI's 90 minutes could not hold. Under ROFT_SANITIZE the
# heaviest cases run shorter (fewer seeds or images, the same checks; tests/test_support.hpp's kSanitized and
# tests/CMakeLists.txt), and ctest runs two tests at a time with one OpenMP thread each (the RAFT suites two).
# Not yet in .ci/run: the three tests that failed under clang's rounding are mended (each passes sanitized alone); the whole suite is to be rerun (docs/robustness.md section 4).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${ROFT_SAN_BUILD_DIR:-build-san}
cmake -S . -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DROFT_TORCH_TESTS=ON -DROFT_SANITIZE=ON
cmake --build "$BUILD" -j"$(nproc)"
# detect_leaks: LeakSanitizer too; a test with a report fails (-fno-sanitize-recover, abort_on_error).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# One OpenMP thread per test, and an idle OpenMP thread sleeps at once (clang's libomp spins 200 ms).
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} KMP_BLOCKTIME=${KMP_BLOCKTIME:-0}
ctest --test-dir "$BUILD" -j"$(nproc)" --output-on-failure
