#!/usr/bin/env bash
# Exactness and coverage of the temporal masks against the full recompute of every frame
# (render --check), per built-in scene: the exact mask at reuse inf at each precision, the thesis
# mask at reuse 1, 3 and inf; fallback off. Coverage is the mean over the masked frames (the
# first frame, a full recompute, left out), as is the true change. Prints a Markdown table. Usage: scripts/temporal-report.sh [SIZE] [FRAMES] (default
# 480x270, 30 frames from frame 30; SCENES="a b" for other scenes). Timing is `crepuscular bench`'s
# job, not this script's.
set -euo pipefail
size=${1:-480x270}
frames=${2:-30}
bin=./target/release/crepuscular
out=$(mktemp -d)
echo "| scene | mask | precision | reuse | true change | coverage | coverage / true change | tile coverage | differing pixels (max per frame) | max abs diff |"
echo "|---|---|---|---|---|---|---|---|---|---|"
scenes=(${SCENES:-dragon bunny buddha donuts-dragon big-scene yeah-right sun-hall})
for scene in "${scenes[@]}"; do
  for cfg in "exact inf fine" "exact inf runs" "exact inf coarse" "thesis 1 auto" "thesis 3 auto" "thesis inf auto"; do
    set -- $cfg
    dir="$out/$scene-$1-$2-$3"
    "$bin" render --scene "$scene" --method adaptive --mask "$1" --reuse "$2" --precision "$3" --fallback 2 \
      --check --size "$size" --frames "$frames" --start 30 --out "$dir" 2>/dev/null
    python3 - "$dir/stats.json" "$scene" "$1" "$2" "$3" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
masked = [f for f in d["frames"] if not f["full"]] or d["frames"][1:]
mean = lambda k, fs: sum(f[k] for f in fs) / len(fs)
t = mean("true_change", d["frames"][1:])
c, tc = (mean("coverage", masked), mean("tile_coverage", masked)) if masked else (1.0, 1.0)
precision = sys.argv[5] if sys.argv[3] == "exact" else "—"
print(f"| {sys.argv[2]} | {sys.argv[3]} | {precision} | {sys.argv[4]} | {t*100:.1f} % | {c*100:.1f} % | {c/t:.2f} | {tc*100:.1f} % | {d['differing_pixels_max']} | {d['max_abs_diff']:.2e} |")
PY
  done
done
python3 -c "import json,sys; a=json.load(open(sys.argv[1]))['adapter']; print(f\"\nadapter: {a['name']} ({a['backend']}), size $size, $frames frames from frame 30, fallback off\")" "$out/${scenes[0]}-exact-inf-fine/stats.json"
rm -rf "$out"
