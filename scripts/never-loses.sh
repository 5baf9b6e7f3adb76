#!/usr/bin/env bash
# "The adaptive method never loses" (issue 15): per size and thesis scene, `bench` runs the base
# method and `adaptive` (exact mask) back to back, then the base again (its own run-to-run
# noise), interleaved scene by scene so that a change in the machine's load hits both; with
# OLD=path/to/crepuscular also that binary's `adaptive` between them (the schedule before).
# Then scripts/never-loses.py tabulates: adaptive / base frame time (median and mean: the mean
# counts every frame, the schedule's exploration included), the base's own two runs, the arms.
#
# Usage: scripts/never-loses.sh OUT SIZE... (e.g. out/never-loses 160x90 320x180 640x360)
# Env: BASE (default hybrid), FRAMES (30), WARMUP (1: one discarded frame for the pipelines'
# first dispatch; the schedule still explores inside the timed frames: its history is reset
# and it has measured nothing but that one full frame), SCENES (the six thesis scenes),
# CHECK=1 to compare every adaptive frame bit-wise with a full recompute (slower).
set -euo pipefail
out=${1:?usage: $0 OUT SIZE...}
shift
bin=${BIN:-./target/release/crepuscular}
base=${BASE:-hybrid}
frames=${FRAMES:-30}
warmup=${WARMUP:-1}
scenes=${SCENES:-dragon bunny buddha donuts-dragon big-scene yeah-right}
check=--no-check
[[ "${CHECK:-0}" == 1 ]] && check=
bench() { # BIN METHODS DIR
  "$1" bench --scenes "$scene" --methods "$2" --scales 1 --frames "$frames" --warmup "$warmup" $check \
    --size "$size" --out "$3" 2>&1 | grep -E "median" || true
}
for size in "$@"; do
  for scene in $scenes; do
    d="$out/$size/$scene"
    mkdir -p "$d"
    uptime | sed 's/.*load/load/' >"$d/load-before"
    bench "$bin" "$base,adaptive" "$d/a"
    [[ -n "${OLD:-}" ]] && bench "$OLD" adaptive "$d/old"
    bench "$bin" "$base" "$d/b"
    uptime | sed 's/.*load/load/' >"$d/load-after"
  done
done
python3 "$(dirname "$0")/never-loses.py" "$out" "$base"
