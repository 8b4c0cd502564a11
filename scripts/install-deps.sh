#!/usr/bin/env bash
# Installs every system dependency pbd needs from Debian 12's packages.
# Cheap to run every time: packages already installed are skipped, and apt-get
# is not called at all when nothing is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  # core
  libeigen3-dev libsqlite3-dev sqlite3 nlohmann-json3-dev
  # apps (pbd serve: cpp-httplib)
  libcli11-dev libspdlog-dev libcpp-httplib-dev
  # gui: Node.js + npm build the GUI's vendored three.js; browser tests drive Debian's Chromium
  nodejs chromium
  # tests and benchmarks; clang + its runtime for the libFuzzer harnesses (scripts/fuzz.sh)
  libgtest-dev libgmock-dev libbenchmark-dev clang-14 libclang-rt-14-dev
  # perception
  libpcl-dev libopencv-dev libapriltag-dev libceres-dev
  # planning
  libnlopt-cxx-dev libfcl-dev liboctomap-dev liburdfdom-dev libtinyxml-dev
  # sim: contact physics for the simulated world (optional, PBD_WITH_MUJOCO)
  libmujoco-dev
  # speech: recognition (Pocketsphinx + its US English model), synthesis (eSpeak NG), ALSA
  libpocketsphinx-dev libsphinxbase-dev pocketsphinx-en-us libespeak-ng-dev espeak-ng-data libasound2-dev
  # speech bench: voices built from recordings of real speakers (flite; festival's HTS slt and kal
  # diphone voices) and real recordings of people (pocketsphinx-testdata, alsa-utils' channel tests)
  flite festival festvox-us-slt-hts festvox-kallpc16k pocketsphinx-testdata alsa-utils
  # bench: KDL, the ROS default IK, for the side-by-side IK benchmark
  liborocos-kdl-dev
  # ros (the ROS 1 bridge, pbd::ros): client libraries, message headers and definitions (the
  # generators read the .msg files of the packages our PR2 messages use), genmsg/gencpp, the master
  libroscpp-dev libactionlib-dev libtf2-ros-dev librosbag-dev
  libstd-msgs-dev libgeometry-msgs-dev libsensor-msgs-dev libtrajectory-msgs-dev libvisualization-msgs-dev libactionlib-msgs-dev
  ros-std-msgs ros-geometry-msgs ros-sensor-msgs ros-trajectory-msgs ros-actionlib-msgs
  python3-genmsg python3-gencpp ros-core
  # install and packaging (tests/install): dpkg-shlibdeps for the .deb's dependencies, curl to
  # ask the installed `pbd serve`, catkin_pkg to validate the ROS package.xml
  dpkg-dev curl python3-catkin-pkg
  # rosbag.h includes the ROS 2 pluginlib Debian built rosbag_storage with; its headers need these
  libclass-loader-dev librcpputils-dev librcutils-dev libament-index-cpp-dev
)

missing=()
# npm: Debian packages it apart from nodejs; a Node.js that ships its own npm needs none.
if ! command -v npm >/dev/null 2>&1; then PACKAGES+=(npm); fi
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} package(s): ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
