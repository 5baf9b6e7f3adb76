#!/usr/bin/env bash
# Renders the same short animations with two builds of `crepuscular` and compares every
# linear float image (.pfm) byte for byte: a refactor that must not change behaviour passes
# only if all are identical (`frame_ms` in stats.json naturally differs and is not compared).
# Usage: scripts/bit-identical.sh BASE_BIN NEW_BIN OUTDIR
#   e.g. cp target/release/crepuscular /tmp/base; <change>; cargo build --release;
#        scripts/bit-identical.sh /tmp/base target/release/crepuscular /tmp/bitcheck
# Covers the spot (dragon) and point (buddha) lights; naive, hybrid and adaptive; scatter scale
# 2; the adaptive method's thesis mask and stencil masked pass. Exits 1 on any difference.
set -euo pipefail
base=${1:?BASE_BIN}; new=${2:?NEW_BIN}; out=${3:?OUTDIR}
frames=${FRAMES:-3}; start=${START:-40}; size=${SIZE:-160x90}
configs=(
  "naive|--method naive"
  "hybrid|--method hybrid"
  "hybrid-s2|--method hybrid --scatter-scale 2"
  "naive-s2|--method naive --scatter-scale 2"
  "adaptive|--method adaptive"
  "adaptive-s2|--method adaptive --scatter-scale 2"
  "adaptive-thesis|--method adaptive --mask thesis"
  "adaptive-stencil|--method adaptive --masked-pass stencil"
)
rm -rf "$out"; mkdir -p "$out/base" "$out/new"
for scene in dragon buddha; do
  for c in "${configs[@]}"; do
    name=${c%%|*}; args=${c#*|}
    for side in base new; do
      bin=$base; [ "$side" = new ] && bin=$new
      # shellcheck disable=SC2086
      "$bin" render --scene "$scene" $args --frames "$frames" --start "$start" --size "$size" \
        --hdr --out "$out/$side/$scene-$name" >/dev/null 2>&1
    done
  done
done
compared=0; differ=0
while IFS= read -r f; do
  rel=${f#"$out/base/"}
  if [ ! -f "$out/new/$rel" ]; then echo "missing: $rel"; differ=$((differ + 1)); continue; fi
  compared=$((compared + 1))
  cmp -s "$f" "$out/new/$rel" || { echo "differs: $rel"; differ=$((differ + 1)); }
done < <(find "$out/base" -name '*.pfm' | sort)
[ "$compared" -gt 0 ] || { echo "no .pfm written"; exit 1; }
echo "$compared .pfm compared, $differ differ"
[ "$differ" -eq 0 ]
