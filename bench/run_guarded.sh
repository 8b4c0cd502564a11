#!/usr/bin/env bash
# One guarded benchmark of `ctest -L bench` (bench/guarded.cmake): runs the benchmark,
# keeps its JSON output and log in the report directory, and checks the output against
# its committed baseline. With PBD_BENCH_UPDATE=1 (scripts/update-baselines.sh) it
# writes the output's values into the baseline instead. PBD_BENCH_REQUIRES: a path the
# benchmark reads; where it is absent the bench is skipped (exit 77, NAME.skipped).
#   run_guarded.sh CHECK_TOOL BASELINE REPORT_DIR NAME -- COMMAND [ARGS...]
set -uo pipefail
if [ $# -lt 6 ] || [ "$5" != -- ]; then
  echo "usage: run_guarded.sh CHECK_TOOL BASELINE REPORT_DIR NAME -- COMMAND [ARGS...]" >&2
  exit 2
fi
check=$1 baseline=$2 dir=$3 name=$4
shift 5
mkdir -p "$dir"
if [ -n "${PBD_BENCH_REQUIRES:-}" ] && [ ! -e "$PBD_BENCH_REQUIRES" ]; then
  echo "$name: skipped, its data '$PBD_BENCH_REQUIRES' is absent"
  echo "$PBD_BENCH_REQUIRES is absent" >"$dir/$name.skipped"
  exit 77
fi
# CPU time as well as wall: on a shared machine the wall time says more about the load.
TIMEFORMAT="%R s wall, %U s user + %S s system CPU"
{ time "$@" >"$dir/$name.json" 2>"$dir/$name.log"; } 2>"$dir/$name.time"
rc=$?
echo "$name: the benchmark ran in $(cat "$dir/$name.time") (exit $rc): $*"
if [ $rc -ne 0 ]; then
  echo "--- last lines of $dir/$name.log:"
  tail -n 20 "$dir/$name.log"
fi
if [ "${PBD_BENCH_UPDATE:-0}" = 1 ]; then
  if [ $rc -ne 0 ]; then
    echo "$baseline: not updated, the benchmark failed" >&2
    exit 1
  fi
  exec "$check" check --update --baseline "$baseline" --result "$dir/$name.json"
fi
"$check" check --baseline "$baseline" --result "$dir/$name.json" --report-dir "$dir"
crc=$?
if [ $rc -ne 0 ]; then exit 1; fi
exit $crc
