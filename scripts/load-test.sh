#!/usr/bin/env bash
# Load test of `pbd serve` on loopback (bench/serve_load.cpp): starts the server on a free
# port with a library of its own, demonstrates an action through the API, then 20 event-
# stream clients and 4 editors (50 requests/s in total: reads, edits, EXECUTE ACTION every
# 2 s) for 60 s while the action executes. Prints errors, p50/p99 latency of reads, edits
# and commands, the server's RSS at start and end, and whether every acknowledged edit is
# in the library file afterwards. Stops by itself; exits 1 on an unexpected error or a
# lost edit.
#
#   scripts/load-test.sh                       the full run (60 s, 50 requests/s)
#   scripts/load-test.sh --duration 10 --rate 20 --json
# Every flag is passed to pbd_serve_load (--help lists them). Builds pbd and
# pbd_serve_load in $PBD_BUILD_DIR (default build/) when missing, and the GUI's files
# (scripts/build-gui.sh), which pbd serve needs.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--help" ] || [ "${1:-}" = "-h" ]; then
  sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
BUILD_DIR=${PBD_BUILD_DIR:-build}
if [ ! -x "$BUILD_DIR/bin/pbd" ] || [ ! -x "$BUILD_DIR/bin/pbd_serve_load" ]; then
  if [ ! -f "$BUILD_DIR/build.ninja" ] && [ ! -f "$BUILD_DIR/Makefile" ]; then
    cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
  fi
  cmake --build "$BUILD_DIR" --target pbd pbd_serve_load
fi
[ -f gui/vendor/three/three.module.js ] || ./scripts/build-gui.sh
echo "load-test: $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores" >&2
exec "$BUILD_DIR/bin/pbd_serve_load" --pbd "$BUILD_DIR/bin/pbd" --gui-dir gui "$@"
