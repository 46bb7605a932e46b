#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, Debian's clang: libFuzzer + ASan + UBSan) and fuzzes each
# parser of user files for SECONDS (default 60) on a copy of its committed seed corpus.
#   bash scripts/fuzz.sh [SECONDS] [TARGET...]       (.ci/run: 30 s each)
# A crash, sanitizer report, escaped exception, leak, allocation over 1 GB or an input taking over
# 10 s fails the script; the input is left in $ROFT_FUZZ_DIR/artifacts (default build-fuzz/artifacts),
# to be fixed and committed to tests/fuzz/regressions/<target>/ (ctest fuzz.<target> replays it).
# Two targets run at a time (the machine's two cores); their logs: $ROFT_FUZZ_DIR/logs/<target>.log.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-60}
shift || true
BUILD=${ROFT_FUZZ_DIR:-build-fuzz}
TARGETS=("$@")
if (( ${#TARGETS[@]} == 0 )); then
  TARGETS=(safetensors flo euroc_csv trajectory calibration vins_config features_csv scenario)
fi
cmake -S . -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Release -DROFT_FUZZ=ON \
  -DROFT_BUILD_TESTS=OFF -DROFT_BUILD_EXAMPLES=OFF -DROFT_BUILD_BENCHMARKS=OFF > /dev/null
cmake --build "$BUILD" -j"$(nproc)" --target "${TARGETS[@]/#/fuzz_}"
mkdir -p "$BUILD/artifacts" "$BUILD/logs"
JOBS=${ROFT_FUZZ_JOBS:-2}

fuzz_one() {
  local t=$1 work="$BUILD/corpus/$1"
  # A step of this setup failing (set -e ends the background job) says so, instead of a missing line.
  trap 'echo "[fuzz] $t: failed at line $LINENO: $BASH_COMMAND" >&2' ERR
  rm -rf "$work" && mkdir -p "$work" && cp tests/fuzz/corpus/"$t"/* "$work"/
  # -close_fd_mask=1: the readers' warnings on stdout would dominate the time; stderr (reports) kept.
  if "$BUILD/fuzz/fuzz_$t" "$work" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
       -malloc_limit_mb=1024 -close_fd_mask=1 -print_final_stats=1 -artifact_prefix="$BUILD/artifacts/${t}_" \
       > "$BUILD/logs/$t.log" 2>&1; then
    echo "[fuzz] $t: $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$BUILD/logs/$t.log" | grep -o '[0-9]*$') inputs in ${SECONDS_EACH} s, corpus $(ls "$work" | wc -l) files, no finding"
  else
    echo "[fuzz] $t: FINDING (log $BUILD/logs/$t.log):"
    grep -E "ERROR|SUMMARY|Test unit written" "$BUILD/logs/$t.log" | head -5
    return 1
  fi
}

fail=0
pids=()
for t in "${TARGETS[@]}"; do
  fuzz_one "$t" & pids+=($!)
  if (( ${#pids[@]} >= JOBS )); then wait "${pids[0]}" || fail=1; pids=("${pids[@]:1}"); fi
done
for p in "${pids[@]}"; do wait "$p" || fail=1; done
exit $fail
