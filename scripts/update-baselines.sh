#!/usr/bin/env bash
# Rewrites bench/baselines/*.json from fresh runs of the guarded benchmarks (`ctest -L
# bench`, bench/guarded.cmake) and shows what changed. Quality figures take their new
# values (they are deterministic: an unchanged figure writes the same number); a time
# ratio changes only when it left its tolerance. Tolerances are never touched: edit
# them by hand. Commit the result with a message that says why the figures moved.
#   scripts/update-baselines.sh [ctest -R regex, e.g. 'bench.(ik|tasks)']
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${PBD_BUILD_DIR:-build}
JOBS=${PBD_JOBS:-$(nproc)}
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  echo "update-baselines: no build in '$BUILD_DIR' (run scripts/build.sh first)" >&2
  exit 1
fi
cmake --build "$BUILD_DIR" -j "$JOBS" --target pbd pbd_bench_check
regex=${1:-'^bench\.'}
# -FC: not the report (the fixture's cleanup test), which only combines checks.
PBD_BENCH_UPDATE=1 ctest --test-dir "$BUILD_DIR" -L bench -R "$regex" -E '^bench\.report$' -FC bench_report -j "$JOBS" \
  --output-on-failure --timeout 900
echo
if git diff --quiet -- bench/baselines; then
  echo "update-baselines: bench/baselines/ is unchanged"
else
  git --no-pager diff --stat -- bench/baselines
  git --no-pager diff -U5 -- bench/baselines
fi
