#!/usr/bin/env bash
# "The adaptive method never loses" (issue 15): per size and thesis scene, `bench --interleave`
# renders the base method and `adaptive` (exact mask, reuse 3) frame by frame in turn, each with
# its own renderer, so that the machine's load hits both alike; RUNS times (default 2: the
# spread between runs states the noise). Then scripts/never-loses.py tabulates adaptive / base
# frame time (median, and mean: every frame, the schedule's exploration included) and the arms.
#
# Usage: scripts/never-loses.sh OUT SIZE... (e.g. out/never-loses 160x90 320x180 640x360)
# Env: BASE (default hybrid; or analytic: adaptive-analytic over it), METHODS (default
# "$BASE,adaptive" or "analytic,adaptive-analytic"; e.g. "hybrid,adaptive-exact-1,
# adaptive" adds a control: adaptive through the same renderer at reuse 1, every frame a full
# recompute, so that what the schedule wins or loses is told apart from the adaptive renderer's
# own full frames and from the order of the interleaved cells), FRAMES (30), RUNS (2), FIRST_RUN (1: the first run's number), WARMUP (1: one discarded frame for the
# pipelines' first dispatch; the schedule still explores inside the timed frames: its history
# is reset and it has measured nothing but that one full frame), SCENES (the six thesis
# scenes), CHECK=1 to compare every adaptive frame bit-wise with a full recompute (slower).
set -euo pipefail
out=${1:?usage: $0 OUT SIZE...}
shift
bin=${BIN:-./target/release/crepuscular}
base=${BASE:-hybrid}
adaptive=adaptive
[[ "$base" == analytic ]] && adaptive=adaptive-analytic
methods=${METHODS:-$base,$adaptive}
frames=${FRAMES:-30}
runs=${RUNS:-2}
first=${FIRST_RUN:-1}
warmup=${WARMUP:-1}
scenes=${SCENES:-dragon bunny buddha donuts-dragon big-scene yeah-right}
check=--no-check
[[ "${CHECK:-0}" == 1 ]] && check=
for size in "$@"; do
  for run in $(seq "$first" $((first + runs - 1))); do
    for scene in $scenes; do
      d="$out/$size/$scene/run$run"
      mkdir -p "$d"
      uptime | sed 's/.*load average: //' | cut -d, -f1 >"$d/load"
      "$bin" bench --interleave --scenes "$scene" --methods "$methods" --scales 1 --frames "$frames" \
        --warmup "$warmup" $check --size "$size" --out "$d" 2>&1 | grep -E "median" || true
    done
  done
done
python3 "$(dirname "$0")/never-loses.py" "$out" "$base"
