#!/usr/bin/env bash
# Installs the dependencies, builds, and runs pbd's main job end to end.
# Until `pbd serve` exists: imports the example actions into a fresh library,
# lists it and shows one action with its landmarks and steps.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh
DB=${PBD_DEMO_DB:-build/demo/actions.db}
mkdir -p "$(dirname "$DB")"
rm -f "$DB" "$DB-wal" "$DB-shm"
for f in examples/actions/*.json; do build/bin/pbd action import --db "$DB" "$f"; done
build/bin/pbd action list --db "$DB"
build/bin/pbd action show --db "$DB" 1
