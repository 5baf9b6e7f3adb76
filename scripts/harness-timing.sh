#!/usr/bin/env bash
# Frame time of the CLI's harness path (`Renderer::render`) with two builds of `crepuscular`,
# old and new runs interleaved (the machine is shared: load moves between rounds, not within
# one pair), which goes first alternating from round to round (the first of a pair was seen to
# be faster): the median `frame_ms` of each `render` run, for each scene and method, ROUNDS
# rounds. Issue 11's check that the harness over the embedding core costs what it did.
# Usage: scripts/harness-timing.sh OLD_BIN NEW_BIN [ROUNDS] [SIZE] [FRAMES]
set -euo pipefail
old=${1:?OLD_BIN}; new=${2:?NEW_BIN}; rounds=${3:-3}; size=${4:-480x270}; frames=${5:-20}
out=$(mktemp -d)
median() { python3 -c 'import json,sys,statistics; s=json.load(open(sys.argv[1])); print("%.1f" % statistics.median(f["frame_ms"] for f in s["frames"]))' "$1"; }
echo "scene method round old_ms new_ms new/old"
for scene in dragon big-scene; do
  for method in hybrid adaptive; do
    for r in $(seq "$rounds"); do
      order="old new"; [ $((r % 2)) = 0 ] && order="new old"
      for side in $order; do
        bin=$old; [ "$side" = new ] && bin=$new
        "$bin" render --scene "$scene" --method "$method" --size "$size" --frames "$frames" --start 30 \
          --out "$out/$side" >/dev/null 2>&1
        eval "${side}_ms=$(median "$out/$side/stats.json")"
      done
      python3 -c "print('$scene $method $r $old_ms $new_ms %.3f' % ($new_ms / $old_ms))"
    done
  done
done
rm -rf "$out"
