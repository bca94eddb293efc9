#!/usr/bin/env bash
# Copies what the figures need from a finished run into the results tree,
# so that `waymaker compare --from`, `waymaker explore` and `waymaker render`
# can redraw them without the run directory: eval.csv, episodes.csv, the
# resolved config.toml, the end-effector cell counts of the first 100k env
# steps in place of the trace (end_effector_cells.csv), and the trained
# policy without replay buffer or optimizer state (policy/).
# Usage: scripts/publish-run.sh RUN_DIR docs/results/<task>/<config>/<seed>
#        [WAYMAKER_BIN]   (default: target/release/waymaker)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [ $# -lt 2 ]; then
  echo "usage: $0 RUN_DIR DEST_DIR [WAYMAKER_BIN]" >&2
  exit 2
fi
run=$1 dest=$2 bin=${3:-$root/target/release/waymaker}
for f in eval.csv episodes.csv config.toml; do
  [ -f "$run/$f" ] || { echo "$run/$f: missing (a finished run directory is expected)" >&2; exit 1; }
done
mkdir -p "$dest"
cp "$run/eval.csv" "$run/episodes.csv" "$run/config.toml" "$dest/"
if [ -f "$run/end_effector.csv" ]; then
  tmp=$(mktemp -d)
  "$bin" explore "$run" --steps 100000 --out "$tmp/coverage" \
    --cells-to "$dest/end_effector_cells.csv" > /dev/null
  rm -rf "$tmp"
fi
if [ -d "$run/checkpoint" ]; then
  "$bin" export-policy "$run" "$dest"
fi
echo "published $run -> $dest"
