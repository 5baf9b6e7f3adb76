#!/usr/bin/env bash
# Frame time of `hybrid` against `naive` at equal sample spacing, per built-in scene, at
# scatter-scale 1 and 2, in one run on one adapter. Prints a Markdown table.
# Usage: scripts/hybrid-vs-naive.sh [SIZE] [FRAMES]   (default 480x270, 30 frames from frame 30)
# (`crepuscular bench` will supersede this script.)
set -euo pipefail
size=${1:-480x270}
frames=${2:-30}
bin=./target/release/crepuscular
out=$(mktemp -d)
median() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['frame_ms_median'])" "$1"; }
echo "| scene | scale | naive ms | hybrid ms | naive/hybrid |"
echo "|---|---|---|---|---|"
for scene in dragon bunny buddha donuts-dragon big-scene yeah-right; do
  for scale in 1 2; do
    for method in naive hybrid; do
      "$bin" render --scene "$scene" --method "$method" --scatter-scale "$scale" --size "$size" \
        --frames "$frames" --start 30 --out "$out/$scene-$method-$scale" 2>/dev/null
    done
    n=$(median "$out/$scene-naive-$scale/stats.json"); h=$(median "$out/$scene-hybrid-$scale/stats.json")
    python3 -c "print(f'| $scene | $scale | {$n:.1f} | {$h:.1f} | {$n/$h:.2f}× |')"
  done
done
python3 -c "import json,sys; a=json.load(open(sys.argv[1]))['adapter']; print(f\"\nadapter: {a['name']} ({a['backend']}, {a['driver']} {a['driver_info']}), size $size, $frames frames\")" "$out/dragon-naive-1/stats.json"
rm -rf "$out"
