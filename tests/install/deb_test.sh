#!/usr/bin/env bash
# The .deb: `cpack -G DEB` from the build folder makes pbd_<version>_amd64.deb (and pbd-dev); the
# test checks its control fields (version, Debian dependencies), unpacks it into a scratch root
# (dpkg -x, nothing is installed on the machine), hides the checkout behind an empty tmpfs in a
# private mount namespace and runs the unpacked /usr/bin/pbd: --version, and perceive on a
# recorded cloud.
# Usage: deb_test.sh BUILD_DIR SOURCE_DIR SHARED_DATA_DIR VERSION. Exit 77 (skipped) without the
# shared data.
set -euo pipefail
BUILD=$1 SOURCE=$2 DATA=$(realpath "$3") VERSION=$4
CLOUD=$DATA/pcl_test/milk_cartoon_all_small_clorox.pcd
[ -f "$CLOUD" ] || { echo "SKIP: shared data not found ($CLOUD)"; exit 77; }
WORK=$(mktemp -d /tmp/pbd-deb-test.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

echo "== cpack -G DEB"
cpack -G DEB --config "$BUILD/CPackConfig.cmake" -B "$WORK/packages" > "$WORK/cpack.log" 2>&1 \
  || { cat "$WORK/cpack.log"; fail "cpack"; }
DEB=$WORK/packages/pbd_${VERSION}_amd64.deb
DEV=$WORK/packages/pbd-dev_${VERSION}_amd64.deb
[ -f "$DEB" ] && [ -f "$DEV" ] || { ls "$WORK/packages"; fail "expected pbd_${VERSION}_amd64.deb and pbd-dev_${VERSION}_amd64.deb"; }
ls -l "$WORK/packages"/*.deb

echo "== control fields"
[ "$(dpkg-deb -f "$DEB" Version)" = "$VERSION" ] || fail "Version is not $VERSION"
depends=$(dpkg-deb -f "$DEB" Depends)
echo "pbd Depends: $depends"
# dpkg-shlibdeps' share (the libraries bin/pbd links) and the data packages pbd reads at run time.
for dep in libc6 libopencv-core libsqlite3 liburdfdom-model libfcl pocketsphinx-en-us espeak-ng-data; do
  grep -q "$dep" <<<"$depends" || fail "pbd's Depends lacks $dep"
done
grep -q "pbd (= $VERSION)" <<<"$(dpkg-deb -f "$DEV" Depends)" || fail "pbd-dev does not depend on pbd (= $VERSION)"
dpkg-deb -c "$DEB" > "$WORK/pbd.list"
dpkg-deb -c "$DEV" > "$WORK/pbd-dev.list"
for f in ./usr/bin/pbd ./usr/share/pbd/robots/pr2/pr2.urdf ./usr/share/pbd/gui/index.html ./usr/share/pbd/package.xml; do
  grep -q " $f" "$WORK/pbd.list" || fail "pbd.deb lacks $f"
done
grep -q " ./usr/lib/cmake/pbd/pbdConfig.cmake" "$WORK/pbd-dev.list" || fail "pbd-dev.deb lacks pbdConfig.cmake"
grep -q " ./usr/include/pbd/" "$WORK/pbd.list" && fail "pbd.deb carries headers (they belong in pbd-dev)"

echo "== dpkg -x into a scratch root; the unpacked pbd with the checkout hidden"
dpkg -x "$DEB" "$WORK/root"
cat > "$WORK/run.sh" <<INNER
set -euo pipefail
pbd=$WORK/root/usr/bin/pbd
\$pbd --version | tee $WORK/version.txt
grep -qE "^pbd $VERSION \\(git ([0-9a-f]{12}(-dirty)?|unknown)\\)\$" $WORK/version.txt
\$pbd perceive "$CLOUD" | tee $WORK/perceive.txt
grep -qE "[0-9]+ object landmark" $WORK/perceive.txt
INNER
if unshare --mount --propagation private true 2>/dev/null; then
  unshare --mount --propagation private bash -c "mount -t tmpfs pbd-hidden-checkout $SOURCE && bash $WORK/run.sh" \
    || fail "unpacked pbd (checkout hidden)"
else
  echo "NOTE: unshare --mount is not permitted here: the checkout stays visible"
  bash "$WORK/run.sh" || fail "unpacked pbd"
fi
echo "deb_test: PASS"
