#!/usr/bin/env bash
# Builds roft's whole test suite (tests, examples, benchmarks) with AddressSanitizer +
# UndefinedBehaviorSanitizer (ROFT_SANITIZE=ON: every finding fatal) and runs every test.
# Debian's clang 14 at -O1: a sanitized build costs 1.3x an unsanitized gcc -O3 one, against 3.6x with
# gcc -O3 (docs/robustness.md section 4), which CI's 90 minutes could not hold.
# .ci/run runs it after the README's two commands.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${ROFT_SAN_BUILD_DIR:-build-san}
cmake -S . -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DROFT_TORCH_TESTS=ON -DROFT_SANITIZE=ON
cmake --build "$BUILD" -j"$(nproc)"
# detect_leaks: LeakSanitizer too; a test with a report fails (-fno-sanitize-recover, abort_on_error).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir "$BUILD" --output-on-failure
