#!/usr/bin/env bash
# The install tree works without the checkout: `cmake --install` into a temporary prefix, then
#  1. the installed headers include only the standard library, Eigen and pbd's own headers, and
#     no installed text file names the checkout or the build folder;
#  2. a consumer project outside the tree (tests/install/consumer) finds pbd with
#     find_package(pbd 0.2 COMPONENTS perception registration), builds, and segments two
#     recorded clouds and registers the landmarks; every installed header compiles with only
#     pbd's and Eigen's include folders;
#  3. with the checkout (and so the build folder in it) hidden behind an empty tmpfs in a
#     private mount namespace, the installed pbd prints its version, perceives a recorded cloud,
#     records and executes the pick-and-place example (PR2 description and scene found under
#     share/pbd) and serves the GUI from share/pbd/gui.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR SHARED_DATA_DIR VERSION. Exit 77 (skipped) without
# the shared data.
set -euo pipefail
BUILD=$1 SOURCE=$2 DATA=$(realpath "$3") VERSION=$4
FRAME_A=$DATA/pcl_test/grabber_sequences/pcd/frame_20121214T142255.814212.pcd
FRAME_B=$DATA/pcl_test/grabber_sequences/pcd/frame_20121214T142256.068683.pcd
if [ ! -f "$FRAME_A" ] || [ ! -f "$FRAME_B" ]; then
  echo "SKIP: shared data not found ($FRAME_A)"; exit 77
fi
WORK=$(mktemp -d /tmp/pbd-install-test.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
P=$WORK/prefix
fail() { echo "FAIL: $*" >&2; exit 1; }

echo "== cmake --install $BUILD --prefix $P"
cmake --install "$BUILD" --prefix "$P" > "$WORK/install.log" || { cat "$WORK/install.log"; fail "cmake --install"; }
for f in bin/pbd lib/cmake/pbd/pbdConfig.cmake lib/cmake/pbd/pbdConfigVersion.cmake share/pbd/robots/pr2/pr2.urdf \
         share/pbd/datasets/scenes/tabletop.json share/pbd/gui/index.html share/pbd/package.xml \
         share/pbd/launch/pbd_pr2.launch include/pbd/core/action.h include/pbd/planning/config.h; do
  [ -e "$P/$f" ] || fail "not installed: $f"
done

echo "== installed headers include only <std>, <Eigen/...> and \"pbd/...\""
bad=$(grep -rhE '^\s*#\s*include' "$P/include" | grep -vE '#\s*include\s*(<[a-z_0-9]+>|<Eigen/[A-Za-z]+>|"pbd/[a-z_0-9/]+\.h")' || true)
[ -z "$bad" ] || fail "installed headers include more than the standard library, Eigen and pbd: $bad"
echo "== no installed text file names the checkout or the build folder"
leaks=$(grep -rlF -e "$SOURCE" -e "$(cd "$BUILD" && pwd)" "$P/include" "$P/lib/cmake" "$P/share" || true)
[ -z "$leaks" ] || fail "these installed files name the checkout or build folder: $leaks"

echo "== consumer project: find_package(pbd 0.2 REQUIRED COMPONENTS perception registration)"
cp -r "$SOURCE/tests/install/consumer" "$WORK/consumer"
cmake -S "$WORK/consumer" -B "$WORK/consumer-build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$P" \
  > "$WORK/consumer-configure.log" 2>&1 || { cat "$WORK/consumer-configure.log"; fail "consumer configure"; }
grep -E "pbd $VERSION from|installed headers" "$WORK/consumer-configure.log"
cmake --build "$WORK/consumer-build" > "$WORK/consumer-build.log" 2>&1 || { cat "$WORK/consumer-build.log"; fail "consumer build"; }
"$WORK/consumer-build/segment_and_register" "$FRAME_A" "$FRAME_B" || fail "segment_and_register"

echo "== find_package(pbd 0.1) and an unknown component are refused"
mkdir -p "$WORK/refuse"
for ask in "0.1 REQUIRED" "0.2 REQUIRED COMPONENTS perception telepathy"; do
  printf 'cmake_minimum_required(VERSION 3.25)\nproject(r LANGUAGES C CXX)\nfind_package(pbd %s)\n' "$ask" > "$WORK/refuse/CMakeLists.txt"
  if cmake -S "$WORK/refuse" -B "$WORK/refuse/build-$RANDOM" -DCMAKE_PREFIX_PATH="$P" > "$WORK/refuse.log" 2>&1; then
    fail "find_package(pbd $ask) was accepted"
  fi
  grep -qE "version: 0\.2|no component 'telepathy'" "$WORK/refuse.log" || { cat "$WORK/refuse.log"; fail "find_package(pbd $ask): unclear message"; }
done

echo "== the installed pbd with the checkout hidden"
cat > "$WORK/from_install.sh" <<INNER
set -euo pipefail
[ -z "\$(ls -A "$SOURCE")" ] || echo "NOTE: the checkout is still visible (no private mount namespace)"
pbd=$P/bin/pbd
\$pbd --version | tee $WORK/version.txt
grep -qE "^pbd $VERSION \\(git ([0-9a-f]{12}(-dirty)?|unknown)\\)\$" $WORK/version.txt
\$pbd perceive "$FRAME_A" --json > $WORK/perceive.json
grep -q '"landmarks"' $WORK/perceive.json
E=$P/share/pbd/datasets/examples/pick_place
\$pbd demo-script \$E/demo.txt --scene \$E/scene.json --db $WORK/pp.db --name "pick place" --quiet
\$pbd execute --db $WORK/pp.db --action "pick place" --scene \$E/scene.json | tail -2
\$pbd serve --port 0 --json --db $WORK/serve.db > $WORK/serve.log 2>&1 &
serve=\$!
for i in \$(seq 1 100); do grep -q '"port"' $WORK/serve.log && break; sleep 0.1; done
port=\$(sed -n 's/.*"port": *\([0-9]*\).*/\1/p' $WORK/serve.log | head -1)
[ -n "\$port" ] || { cat $WORK/serve.log; exit 1; }
grep -q '"gui_dir": *"$P/share/pbd/gui"' $WORK/serve.log || { echo "GUI not taken from the install:"; cat $WORK/serve.log; exit 1; }
curl -sf "http://127.0.0.1:\$port/" | grep -qi "<html" || { echo "GUI page not served"; kill \$serve; exit 1; }
kill \$serve; wait \$serve || true
INNER
hide="mount -t tmpfs pbd-hidden-checkout $SOURCE"
case "$(cd "$BUILD" && pwd)/" in "$SOURCE"/*) ;; *) hide="$hide && mount -t tmpfs pbd-hidden-build $(cd "$BUILD" && pwd)" ;; esac
if unshare --mount --propagation private true 2>/dev/null; then
  unshare --mount --propagation private bash -c "$hide && bash $WORK/from_install.sh" || fail "installed pbd (checkout hidden)"
else
  echo "NOTE: unshare --mount is not permitted here: the checkout stays visible"
  bash "$WORK/from_install.sh" || fail "installed pbd"
fi
echo "install_test: PASS"
