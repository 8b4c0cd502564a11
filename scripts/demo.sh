#!/usr/bin/env bash
# Installs the dependencies, builds, and runs pbd's main job end to end.
#   ./scripts/demo.sh --serve   starts `pbd serve` with nothing else given: open
#                               http://127.0.0.1:8080 and program the simulated PR2 from the page
#                               (library: the default one, ~/.local/share/pbd/actions.db). Ctrl-C stops.
#   ./scripts/demo.sh           imports the example actions into a fresh library, lists it and
#                               shows one action with its landmarks and steps (no browser needed).
set -euo pipefail
cd "$(dirname "$0")/.."
MODE=library
case "${1:-}" in
  --serve) MODE=serve ;;
  "") ;;
  *) echo "demo.sh: unknown option '$1' (use --serve or nothing)" >&2; exit 2 ;;
esac
./scripts/install-deps.sh
./scripts/build.sh
if [ "$MODE" = serve ]; then
  exec build/bin/pbd serve
fi
DB=${PBD_DEMO_DB:-build/demo/actions.db}
mkdir -p "$(dirname "$DB")"
rm -f "$DB" "$DB-wal" "$DB-shm"
for f in examples/actions/*.json; do build/bin/pbd action import --db "$DB" "$f"; done
build/bin/pbd action list --db "$DB"
build/bin/pbd action show --db "$DB" 1
