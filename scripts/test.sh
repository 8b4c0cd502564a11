#!/usr/bin/env bash
# Installs the dependencies, builds, and runs the whole test suite and the benchmark guards (what CI runs).
#
#   scripts/test.sh                     the suite in build/, then the ASan + UBSan subset (core, registration, planning, perception) in build-asan/
#   PBD_CI_SANITIZE=0 scripts/test.sh   the suite alone
#   scripts/test.sh --sanitize          ASan + UBSan build of the suite in build-asan/ (any report fails its test)
#   scripts/test.sh --sanitize=thread   TSan build in build-tsan/, the threaded parts only (PBD_TEST_REGEX to change)
# PBD_TEST_REGEX limits the tests run (ctest -R); PBD_BUILD_TARGETS limits what is built
# (default: everything); PBD_DEBUG_INFO=ON keeps -g in the suite's build; PBD_TEST_BINARIES runs only the tests of these gtest programs (after
# building them). PBD_JOBS sets the parallelism (default: all cores). The sanitizer subset
# after the suite (PBD_CI_SANITIZE, default 1): the core took 550 CPU s to build and 52 CPU s
# to run; registration and planning at most 364 more to build and 14 to run; perception at most
# 1,172 more to build and 277 to run (docs/reliability.md, "CI"), so CI runs it. The whole suite
# under the sanitizers is estimated not to fit CI's budget with 25 minutes to spare (same section).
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
# children_cpu: CPU seconds (user + sys) used so far by the processes this script waited for
# (cutime + cstime, fields 16 and 17 of /proc/$$/stat; after the parenthesised name they are
# 14 and 15); phase_done NAME START_WALL START_CPU prints a phase's cost, so a CI log shows
# what the build and the tests took (docs/reliability.md, "CI").
children_cpu() { sed 's/.*) //' "/proc/$$/stat" | awk -v hz="$(getconf CLK_TCK)" '{ printf "%.0f", ($14 + $15) / hz }'; }
phase_done() {
  echo "test.sh: $1 took $((SECONDS - $2)) s wall, $(( $(children_cpu) - $3 )) s CPU (load average $(cut -d' ' -f1-3 /proc/loadavg))" >&2
}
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
  build_wall=$SECONDS build_cpu=$(children_cpu)
  # shellcheck disable=SC2086
  cmake --build "$BUILD_DIR" -j "$JOBS" ${PBD_BUILD_TARGETS:+--target $PBD_BUILD_TARGETS}
  phase_done "the $SANITIZE build" "$build_wall" "$build_cpu"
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
  test_wall=$SECONDS test_cpu=$(children_cpu) rc=0
  ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 900 ${REGEX:+-R "$REGEX"} || rc=$?
  phase_done "the ${SANITIZE:-selected} tests" "$test_wall" "$test_cpu"
  exit $rc
fi
# The suite, then the benchmark regression guards (label bench, docs/bench-ci.md): their
# report and SVG summary land in $BUILD_DIR/bench-report/ for CI artifacts.
# Both run even when the first fails, so one CI log shows both.
rc=0
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 900 -LE '^bench$' || rc=1
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 900 -L '^bench$' || rc=1
# The ASan + UBSan subset measured to fit CI's budget beside the suite: the core (session,
# edits, history, the action library and its crash test), all of whose code every other part
# uses, the landmark registration and the planning (IK, collision, path checks) on top of it, and
# the perception (the PCD and PLY readers the fuzzers found bugs in, segmentation, refinement).
# The rest (sim, execution, serve, speech, ROS, the browser tests) does not fit: docs/reliability.md, "CI".
if [ "${PBD_CI_SANITIZE:-1}" = 1 ]; then
  PBD_BUILD_TARGETS="core_tests library_tests pbd_library_writer registration_tests planning_tests perception_tests" \
    PBD_TEST_BINARIES="core_tests library_tests registration_tests planning_tests perception_tests" "$0" --sanitize || rc=1
fi
exit $rc
