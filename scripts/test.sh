#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the whole test suite and the benchmark guards (what CI runs).
#
#   scripts/test.sh                     the suite, in build/
#   PBD_CI_SANITIZE=1 scripts/test.sh   the suite, then the ASan + UBSan subset of the core in build-asan/
#   scripts/test.sh --sanitize          ASan + UBSan build of the suite in build-asan/ (any report fails its test)
#   scripts/test.sh --sanitize=thread   TSan build in build-tsan/, the threaded parts only (PBD_TEST_REGEX to change)
# PBD_TEST_REGEX limits the tests run (ctest -R); PBD_BUILD_TARGETS limits what is built
# (default: everything); PBD_DEBUG_INFO=ON keeps -g in the suite's build; PBD_TEST_BINARIES runs only the tests of these gtest programs (after
# building them). PBD_JOBS sets the parallelism (default: all cores). PBD_CI_SANITIZE=1
# adds the sanitizer subset after the suite (off by default until its CI time is measured:
# docs/reliability.md, "CI").
set -euo pipefail
cd "$(dirname "$0")/.."
SANITIZE=""
for arg in "$@"; do
  case "$arg" in
    --sanitize) SANITIZE=address,undefined ;;
    --sanitize=address,undefined|--sanitize=undefined,address) SANITIZE=address,undefined ;;
    --sanitize=thread) SANITIZE=thread ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "test.sh: unknown argument '$arg' (--sanitize, --sanitize=thread, --help)" >&2; exit 2 ;;
  esac
done
./scripts/install-deps.sh
JOBS=${PBD_JOBS:-$(nproc)}
REGEX=${PBD_TEST_REGEX:-}
if [ -z "$SANITIZE" ]; then
  BUILD_DIR=${PBD_BUILD_DIR:-build}
  # Without debug information unless PBD_DEBUG_INFO=ON, so the build fits a small disk
  # (CMakeLists.txt, PBD_DEBUG_INFO).
  ./scripts/build.sh -DPBD_DEBUG_INFO="${PBD_DEBUG_INFO:-OFF}"
else
  if [ "$SANITIZE" = thread ]; then
    BUILD_DIR=${PBD_BUILD_DIR:-build-tsan}
    # The threaded parts: session engine, serve (HTTP, events, robot watcher), executor, speech listener.
    REGEX=${REGEX:-^(SessionTest|ExecutorTest|CollisionAwareExecutorTest|ListenerTest|SessionByVoice|ServeSpeech|ServeApiTest|ServeHttp|ServeHttpTest|ServeGuardHttpTest)\.}
  else
    BUILD_DIR=${PBD_BUILD_DIR:-build-asan}
  fi
  LAUNCHER=""
  command -v ccache >/dev/null && LAUNCHER="-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache"
  # shellcheck disable=SC2086
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPBD_SANITIZE="$SANITIZE" -DPBD_BUILD_BENCH=OFF $LAUNCHER \
    ${PBD_CMAKE_ARGS:-}
  # shellcheck disable=SC2086
  cmake --build "$BUILD_DIR" -j "$JOBS" ${PBD_BUILD_TARGETS:+--target $PBD_BUILD_TARGETS}
  ./scripts/build-gui.sh
  if [ -n "${PBD_TEST_BINARIES:-}" ]; then
    # Their test suites (ctest names each test <Suite>.<Test>, or <Prefix>/<Suite>.<Test>).
    suites=$(for b in $PBD_TEST_BINARIES; do ASAN_OPTIONS=detect_leaks=0 "$BUILD_DIR/bin/$b" --gtest_list_tests; done |
             sed -n 's/^\([A-Za-z0-9_/]*\)\.$/\1/p' | sort -u | paste -sd '|')
    REGEX="^($suites)\\."
  fi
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
# The ASan + UBSan subset that fits CI's budget beside the suite: the core (session, edits,
# history, the action library and its crash test), all of whose code every other part uses.
if [ "${PBD_CI_SANITIZE:-0}" = 1 ]; then
  PBD_BUILD_TARGETS="core_tests library_tests pbd_library_writer" PBD_TEST_BINARIES="core_tests library_tests" \
    "$0" --sanitize || rc=1
fi
exit $rc
