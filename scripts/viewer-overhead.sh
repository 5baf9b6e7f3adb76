#!/usr/bin/env bash
# The viewer's cost over the headless renderer at the same size and settings, one machine, one
# run: `crepuscular render --frames N` (median render frame_ms from stats.json) against
# `crepuscular view --frames N --exit` under Xvfb (its script summary: mean and median time of
# a whole displayed frame — render, UI, copy into the window and present — frames after the
# first). The two alternate ROUNDS times so that a change of machine load hits both.
# Usage: scripts/viewer-overhead.sh [SIZE] [FRAMES] [ROUNDS] [METHOD]   (default 480x270 60 2 adaptive)
set -euo pipefail
size=${1:-480x270}
frames=${2:-60}
rounds=${3:-2}
method=${4:-adaptive}
bin=./target/release/crepuscular
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for r in $(seq "$rounds"); do
  "$bin" render --scene dragon --method "$method" --size "$size" --frames "$frames" --out "$out/r$r" 2>/dev/null
  python3 -c "import json,sys; d=json.load(open(sys.argv[1])); f=[x['frame_ms'] for x in d['frames'][1:]]; \
print(f'render  round $r: median {d[\"frame_ms_median\"]:.1f} ms, mean (after the first) {sum(f)/len(f):.1f} ms')" "$out/r$r/stats.json"
  xvfb-run -a -s "-screen 0 1280x800x24" "$bin" view --scene dragon --method "$method" --size "$size" \
    --frames "$frames" --exit 2>&1 | grep "script displayed" | sed "s/^view: /viewer  round $r: /"
done
