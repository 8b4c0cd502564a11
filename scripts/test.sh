#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the whole test suite (what CI runs).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh
BUILD_DIR=${PBD_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${PBD_JOBS:-$(nproc)}" --timeout 900
