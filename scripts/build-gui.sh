#!/usr/bin/env bash
# Builds the browser GUI's dependencies: installs three.js and playwright-core (for the
# browser tests) from the committed package-lock.json, and copies three's ES module
# build and the two controls the GUI uses into gui/vendor/three/, the only place the
# page loads them from (pbd serve serves nothing outside gui/).
set -euo pipefail
cd "$(dirname "$0")/../gui"
if [ ! -d node_modules/three ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then
  npm ci --no-audit --no-fund
fi
mkdir -p vendor/three
cp node_modules/three/build/three.module.js node_modules/three/build/three.core.js vendor/three/
cp node_modules/three/examples/jsm/controls/OrbitControls.js node_modules/three/examples/jsm/controls/TransformControls.js vendor/three/
cp node_modules/three/LICENSE vendor/three/LICENSE
echo "build-gui: three $(node -p "require('./node_modules/three/package.json').version") in gui/vendor/three"
