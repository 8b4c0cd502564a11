#!/usr/bin/env bash
# The ROS 1 package as a lab uses it: installed (runtime component) into a temporary prefix and
# found through ROS_PACKAGE_PATH, then
#  1. checked with Debian's ROS tooling: catkin_pkg validates package.xml; roslaunch --files,
#     --nodes and --args resolve both launch files (package, node executable, arguments);
#  2. started: a real roscore on a free loopback port and the fake PR2 (tests/ros/fake_pr2_main.cpp:
#     pbd's simulated PR2 behind the PR2's topics, actions and services), then
#     `roslaunch pbd pbd_pr2.launch` must bring up `pbd serve --robot ros` connected to it, and
#     `roslaunch pbd pbd_sim.launch` the simulated one; each answers /api/state and stops on SIGINT.
# Usage: roslaunch_test.sh BUILD_DIR FAKE_PR2 VERSION
set -euo pipefail
BUILD=$1 FAKE=$2 VERSION=$3
WORK=$(mktemp -d /tmp/pbd-roslaunch-test.XXXXXX)
pids=()
cleanup() {
  # Newest first (roslaunch, the fake, roscore), each given 10 s to stop its children.
  local i pid
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    pid=${pids[i]}
    kill -INT "$pid" 2>/dev/null || continue
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
  done
  rm -rf "$WORK"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; for f in "$WORK"/*.log; do echo "--- $f"; tail -20 "$f"; done >&2; exit 1; }
free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

P=$WORK/prefix
cmake --install "$BUILD" --prefix "$P" --component runtime > "$WORK/install.log"
export ROS_PACKAGE_PATH=$P/share ROS_HOME=$WORK ROS_LOG_DIR=$WORK ROS_IP=127.0.0.1
unset ROS_HOSTNAME

echo "== package.xml (catkin_pkg)"
/usr/bin/python3 - "$P/share/pbd/package.xml" "$VERSION" <<'PY'
import sys
from catkin_pkg.package import parse_package
p = parse_package(sys.argv[1])
p.validate()
assert p.name == "pbd" and p.version == sys.argv[2], (p.name, p.version)
print("package %s %s, format %d, %d dependencies" % (p.name, p.version, p.package_format,
      len(p.build_depends) + len(p.exec_depends) + len(p.test_depends)))
PY

for launch in pbd_pr2.launch pbd_sim.launch; do
  echo "== roslaunch --files/--nodes/--args pbd $launch"
  roslaunch --files pbd $launch | grep -qx "$P/share/pbd/launch/$launch" || fail "roslaunch --files pbd $launch"
  [ "$(roslaunch --nodes pbd $launch)" = "/pbd" ] || fail "roslaunch --nodes pbd $launch"
  roslaunch --args /pbd pbd $launch | tee "$WORK/args.txt"
  grep -q " $P/share/pbd/node/pbd serve --robot " "$WORK/args.txt" || fail "roslaunch --args: not the installed pbd serve"
done
grep -q -- "--cloud-topic /head_mount_kinect/depth_registered/points" "$WORK/args.txt" && fail "pbd_sim.launch passes ROS flags"

master_port=$(free_port)
export ROS_MASTER_URI=http://127.0.0.1:$master_port
roscore -p "$master_port" > "$WORK/roscore.log" 2>&1 & pids+=($!)
"$FAKE" > "$WORK/fake_pr2.log" 2>&1 & pids+=($!)

# launch_and_check NAME LAUNCH ROBOT ARGS...: roslaunch it, wait for pbd serve's JSON line, check
# the robot kind and /api/state, stop it with SIGINT.
launch_and_check() {
  local name=$1 launch=$2 robot=$3; shift 3
  echo "== roslaunch --wait pbd $launch $*"
  roslaunch --wait pbd "$launch" port:=0 extra_args:=--json "$@" > "$WORK/$name.log" 2>&1 & local pid=$!
  pids+=($pid)
  local port=""
  for _ in $(seq 1 900); do
    port=$(grep -o '"port": *[0-9]*' "$WORK/$name.log" | head -1 | grep -o '[0-9]*$' || true)
    [ -n "$port" ] && break
    kill -0 $pid 2>/dev/null || fail "roslaunch $launch ended before pbd served"
    sleep 0.1
  done
  [ -n "$port" ] || fail "pbd serve did not start under roslaunch $launch within 90 s"
  grep -q "\"robot\": *\"$robot\"" "$WORK/$name.log" || fail "$launch: pbd serve is not on robot '$robot'"
  curl -sf "http://127.0.0.1:$port/api/state" > "$WORK/$name-state.json" || fail "$launch: GET /api/state"
  grep -q '"robot"' "$WORK/$name-state.json" || fail "$launch: /api/state has no robot"
  echo "$launch: pbd serve --robot $robot on port $port answers /api/state"
  kill -INT $pid
  for _ in $(seq 1 150); do kill -0 $pid 2>/dev/null || break; sleep 0.1; done
  kill -0 $pid 2>/dev/null && fail "roslaunch $launch did not stop on SIGINT within 15 s"
  return 0
}
# roscore and the fake take a few seconds on a loaded 2-core machine.
launch_and_check pr2 pbd_pr2.launch ros ros_timeout:=60 db:="$WORK/pr2.db"
launch_and_check sim pbd_sim.launch sim db:="$WORK/sim.db"
echo "roslaunch_test: PASS"
