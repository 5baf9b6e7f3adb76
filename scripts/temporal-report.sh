#!/usr/bin/env bash
# Exactness and coverage of the temporal masks against the full recompute of every frame
# (render --check), per built-in scene: the exact mask at reuse inf, the thesis mask at reuse 1, 3
# and inf. Prints a Markdown table. Usage: scripts/temporal-report.sh [SIZE] [FRAMES] (default
# 480x270, 30 frames from frame 30). Timing is `crepuscular bench`'s job, not this script's.
set -euo pipefail
size=${1:-480x270}
frames=${2:-30}
bin=./target/release/crepuscular
out=$(mktemp -d)
echo "| scene | mask | reuse | true change | coverage | coverage / true change | differing pixels (max per frame) | max abs diff |"
echo "|---|---|---|---|---|---|---|---|"
for scene in dragon bunny buddha donuts-dragon big-scene yeah-right; do
  for cfg in "exact inf" "thesis 1" "thesis 3" "thesis inf"; do
    set -- $cfg
    dir="$out/$scene-$1-$2"
    "$bin" render --scene "$scene" --method adaptive --mask "$1" --reuse "$2" --fallback 2 --check \
      --size "$size" --frames "$frames" --start 30 --out "$dir" 2>/dev/null
    python3 - "$dir/stats.json" "$scene" "$1" "$2" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
t, c = d["true_change_mean"], d["coverage_mean"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {sys.argv[4]} | {t*100:.1f} % | {c*100:.1f} % | {c/t:.2f} | {d['differing_pixels_max']} | {d['max_abs_diff']:.2e} |")
PY
  done
done
python3 -c "import json,sys; a=json.load(open(sys.argv[1]))['adapter']; print(f\"\nadapter: {a['name']} ({a['backend']}), size $size, $frames frames from frame 30, fallback off\")" "$out/dragon-exact-inf/stats.json"
rm -rf "$out"
