#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the whole test suite and the benchmark guards (what CI runs).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh
BUILD_DIR=${PBD_BUILD_DIR:-build}
# The suite, then the benchmark regression guards (label bench, docs/bench-ci.md): their
# report and SVG summary land in $BUILD_DIR/bench-report/ for CI artifacts.
# Both run even when the first fails, so one CI log shows both.
rc=0
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${PBD_JOBS:-$(nproc)}" --timeout 900 -LE '^bench$' || rc=1
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${PBD_JOBS:-$(nproc)}" --timeout 900 -L '^bench$' || rc=1
exit $rc
