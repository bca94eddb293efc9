#!/usr/bin/env bash
# Runs every benchmark command of the project and prints its JSON lines.
# Usage: scripts/bench_all.sh [BENCH_DIR]   (default: ../shared/bench)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bench=${1:-$root/../shared/bench}
cd "$root"
cargo build --release -q -p waymaker-cli
wm=$root/target/release/waymaker
for scene in "$bench"/*.json; do
    case $(basename "$scene") in topp_paths.json) continue ;; esac
    "$wm" bench validity --scene "$scene"
    for planner in rrt_connect prm; do
        "$wm" bench plan --scene "$scene" --planner "$planner"
    done
done
"$wm" bench topp --paths "$bench/topp_paths.json"
for task in reacher-4obs pusher-2obs pusher-4obs; do
    "$wm" bench sim --task "$task"
done
"$wm" bench sac
