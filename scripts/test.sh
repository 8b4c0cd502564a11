#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the whole test suite and the benchmark guards (what CI runs).
#
#   scripts/test.sh                     the suite, in build/
#   scripts/test.sh --sanitize          ASan + UBSan build of the suite in build-asan/ (any report fails its test)
#   scripts/test.sh --sanitize=thread   TSan build in build-tsan/, the threaded parts only (PBD_TEST_REGEX to change)
# PBD_TEST_REGEX limits the tests run (ctest -R); PBD_BUILD_TARGETS limits what is built
# (default: everything). PBD_JOBS sets the parallelism (default: all cores).
set -euo pipefail
cd "$(dirname "$0")/.."
SANITIZE=""
for arg in "$@"; do
  case "$arg" in
    --sanitize) SANITIZE=address,undefined ;;
    --sanitize=address,undefined|--sanitize=undefined,address) SANITIZE=address,undefined ;;
    --sanitize=thread) SANITIZE=thread ;;
    -h|--help) sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "test.sh: unknown argument '$arg' (--sanitize, --sanitize=thread, --help)" >&2; exit 2 ;;
  esac
done
./scripts/install-deps.sh
JOBS=${PBD_JOBS:-$(nproc)}
REGEX=${PBD_TEST_REGEX:-}
if [ -z "$SANITIZE" ]; then
  BUILD_DIR=${PBD_BUILD_DIR:-build}
  ./scripts/build.sh
else
  if [ "$SANITIZE" = thread ]; then
    BUILD_DIR=${PBD_BUILD_DIR:-build-tsan}
    # The threaded parts: session engine, serve (HTTP, events, robot watcher), executor, speech listener.
    REGEX=${REGEX:-^(SessionTest|ExecutorTest|CollisionAwareExecutorTest|ListenerTest|SessionByVoice|ServeSpeech|ServeApiTest|ServeHttp|ServeHttpTest|ServeGuardHttpTest)\.}
  else
    BUILD_DIR=${PBD_BUILD_DIR:-build-asan}
  fi
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPBD_SANITIZE="$SANITIZE" -DPBD_BUILD_BENCH=OFF \
    ${PBD_CMAKE_ARGS:-}
  # shellcheck disable=SC2086
  cmake --build "$BUILD_DIR" -j "$JOBS" ${PBD_BUILD_TARGETS:+--target $PBD_BUILD_TARGETS}
  ./scripts/build-gui.sh
  # Every report is fatal (the build also has -fno-sanitize-recover); leaks are reported at exit.
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}
fi
if [ -n "$SANITIZE" ] || [ -n "$REGEX" ]; then
  ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 900 ${REGEX:+-R "$REGEX"}
  exit $?
fi
# The suite, then the benchmark regression guards (label bench, docs/bench-ci.md): their
# report and SVG summary land in $BUILD_DIR/bench-report/ for CI artifacts.
# Both run even when the first fails, so one CI log shows both.
rc=0
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 900 -LE '^bench$' || rc=1
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 900 -L '^bench$' || rc=1
exit $rc
