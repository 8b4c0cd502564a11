#!/usr/bin/env bash
# Configures and builds pbd into build/ (Release with debug info, Ninja, all cores).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${PBD_BUILD_DIR:-build}
JOBS=${PBD_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=${PBD_BUILD_TYPE:-RelWithDebInfo} "$@"
cmake --build "$BUILD_DIR" -j "$JOBS"
# The GUI of `pbd serve` (three.js from npm into gui/vendor/).
./scripts/build-gui.sh
