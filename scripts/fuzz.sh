#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz with clang-14 + ASan + UBSan into build-fuzz/
# and runs each, one after another, for SECONDS (default 600) from a seed corpus of the
# project's fixtures (tests/fuzz/make_seeds.py). The corpus grows in build-fuzz/fuzz/corpus/<name>/;
# a crash, hang (> 10 s per input; 60 s for demo_script and serve_api; PBD_FUZZ_TIMEOUT sets
# both), leak or sanitizer report is kept in build-fuzz/fuzz/findings/<name>/.
# Prints one line per harness (executions, CPU seconds, findings) and a table at the end;
# exits 1 when any harness found something.
#
#   scripts/fuzz.sh [SECONDS]                  all harnesses, SECONDS of wall time each
#   scripts/fuzz.sh --cpu-seconds 600          each until it has used 600 s of CPU (a loaded machine)
#   PBD_FUZZ_ONLY="pcd wav" scripts/fuzz.sh 60
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--help" ] || [ "${1:-}" = "-h" ]; then
  sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
# libFuzzer's -max_total_time is wall time; with --cpu-seconds the run is bounded by the
# harness's own CPU time (utime + stime of /proc/PID/stat) and ended with SIGINT, on which
# libFuzzer prints its final statistics.
CPU_LIMIT=""
if [ "${1:-}" = "--cpu-seconds" ]; then
  CPU_LIMIT=${2:-}
  RUN_SECONDS=86400
  if ! [[ "$CPU_LIMIT" =~ ^[0-9]+$ ]] || [ "$CPU_LIMIT" -lt 1 ]; then
    echo "fuzz.sh: --cpu-seconds needs a positive whole number, got '$CPU_LIMIT'" >&2
    exit 2
  fi
else
  RUN_SECONDS=${1:-600}
fi
if ! [[ "$RUN_SECONDS" =~ ^[0-9]+$ ]] || [ "$RUN_SECONDS" -lt 1 ]; then
  echo "fuzz.sh: SECONDS must be a positive whole number, got '$RUN_SECONDS'" >&2
  exit 2
fi
BUILD_DIR=${PBD_FUZZ_BUILD_DIR:-build-fuzz}
JOBS=${PBD_JOBS:-$(nproc)}
ALL="pcd ply depth_png intrinsics scene action_json wav urdf bop demo_script serve_api rosbag"
NAMES=${PBD_FUZZ_ONLY:-$ALL}
for n in $NAMES; do
  case " $ALL " in *" $n "*) ;; *) echo "fuzz.sh: unknown harness '$n' (harnesses: $ALL)" >&2; exit 2 ;; esac
done
if ! command -v clang++-14 >/dev/null; then
  echo "fuzz.sh: clang++-14 not found (apt-get install clang-14 libclang-rt-14-dev; scripts/install-deps.sh does)" >&2
  exit 2
fi

mkdir -p "$BUILD_DIR"
LAUNCHER=()
command -v ccache >/dev/null && LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
# Line tables only (-gline-tables-only): a report names file and line, and the whole stack
# (fuzz_serve_api, fuzz_demo_script) compiles faster than with full -g.
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${LAUNCHER[@]}" \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" \
  -DPBD_FUZZ=ON -DPBD_SANITIZE=address,undefined -DPBD_BUILD_TESTS=OFF -DPBD_BUILD_BENCH=OFF -DPBD_WITH_ROS=ON \
  ${PBD_FUZZ_CMAKE_ARGS:-} >"$BUILD_DIR/configure.log" 2>&1 || { cat "$BUILD_DIR/configure.log" >&2; exit 1; }
# fuzz_rosbag exists only when the ROS bridge's packages are installed.
if [[ " $NAMES " == *" rosbag "* ]] && ! grep -q 'PBD_HAVE_ROS 1' "$BUILD_DIR/generated/ros/pbd/ros/config.h"; then
  echo "fuzz.sh: skipping rosbag (no ROS 1 packages; scripts/install-deps.sh installs them)" >&2
  NAMES=$(echo " $NAMES " | sed 's/ rosbag / /')
fi
targets=()
for n in $NAMES; do targets+=("fuzz_$n"); done
cmake --build "$BUILD_DIR" -j "$JOBS" --target "${targets[@]}"

work="$BUILD_DIR/fuzz"
mkdir -p "$work"
seeds=$(mktemp -d)
trap 'rm -rf "$seeds"' EXIT
python3 tests/fuzz/make_seeds.py . "$seeds" >&2
# run_harness NAME CORPUS FINDINGS LOG: one libFuzzer run; with CPU_LIMIT, watched every
# second and interrupted once its CPU time reaches the limit (its exit code then 0).
run_harness() {
  # libFuzzer's -timeout is wall time. The whole-stack harnesses render and segment a frame
  # for each RECORD OBJECT POSES: a seed script of 8 lines took 5.8 CPU s and 21 s wall
  # under ASan at load average 12 (nice 10), which a 10 s limit reported as a hang.
  local timeout=10
  case "$1" in demo_script | serve_api) timeout=60 ;; esac
  timeout=${PBD_FUZZ_TIMEOUT:-$timeout}
  "$BUILD_DIR/bin/fuzz_$1" -max_total_time="$RUN_SECONDS" -timeout="$timeout" -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$3/" "$2" >"$4" 2>&1 &
  local pid=$! ticks hz
  hz=$(getconf CLK_TCK)
  if [ -n "$CPU_LIMIT" ]; then
    while kill -0 "$pid" 2>/dev/null; do
      # Fields 14 and 15 of /proc/PID/stat (after the parenthesised name): utime, stime in ticks.
      ticks=$(sed 's/.*) //' "/proc/$pid/stat" 2>/dev/null | awk '{print $12 + $13}') || break
      if [ -n "$ticks" ] && [ "$ticks" -ge $((CPU_LIMIT * hz)) ]; then
        kill -INT "$pid" 2>/dev/null || true
        wait "$pid" 2>/dev/null || true
        return 0
      fi
      sleep 1
    done
  fi
  wait "$pid"
}
summary=()
found=0
for n in $NAMES; do
  corpus="$work/corpus/$n"
  findings="$work/findings/$n"
  mkdir -p "$corpus" "$findings"
  cp -n "$seeds/$n"/* "$corpus/" 2>/dev/null || true
  log="$work/$n.log"
  echo "fuzz.sh: $n for ${RUN_SECONDS} s ..." >&2
  rc=0
  TIMEFORMAT='%U %S'
  { time run_harness "$n" "$corpus" "$findings" "$log" || rc=$?; } 2>"$work/$n.time"
  cpu=$(awk '{printf "%.0f", $1 + $2}' "$work/$n.time")
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  # libFuzzer also keeps there the inputs slower than its -report_slow_units (10 s),
  # slow-unit-*: reported in the log, not findings (a hang is a timeout-* file).
  count=$(find "$findings" -type f ! -name 'slow-unit-*' | wc -l)
  [ "$count" -gt 0 ] && found=1
  [ "$rc" -ne 0 ] && [ "$count" -eq 0 ] && { echo "fuzz.sh: fuzz_$n exited $rc without a finding; see $log" >&2; found=1; }
  line=$(printf '%-12s %12s %8s %8s %s' "$n" "${execs:-?}" "$cpu" "$count" "$(find "$corpus" -type f | wc -l)")
  echo "$line" >&2
  summary+=("$line")
done
printf '%-12s %12s %8s %8s %s\n' harness executions cpu_s findings corpus
printf '%s\n' "${summary[@]}"
[ "$found" -eq 0 ] || { echo "fuzz.sh: findings in $work/findings/ (reproduce: $BUILD_DIR/bin/fuzz_<name> <file>)" >&2; exit 1; }
