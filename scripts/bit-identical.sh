#!/usr/bin/env bash
# Renders the same short animations with two builds of `crepuscular` and compares every linear
# float image (.pfm) byte for byte, and every stats.json without its times (`frame_ms`,
# `passes_ms` values): a refactor that must not change behaviour passes only if all agree.
# Keys of stats.json that only the new build writes are listed, not compared (new outputs).
# (The adaptive method's schedule picks arms by measured time; over these few frames it tries
# them in a fixed order, and every arm gives the same bits anyway.)
# Env: SIZE (160x90), FRAMES (3), START (40), SCENES ("dragon buddha"; any built-in scene names).
# Usage: scripts/bit-identical.sh BASE_BIN NEW_BIN OUTDIR
#   e.g. cp target/release/crepuscular /tmp/base; <change>; cargo build --release;
#        scripts/bit-identical.sh /tmp/base target/release/crepuscular /tmp/bitcheck
# Covers the spot (dragon) and point (buddha) lights; every method (naive, hybrid, adaptive over
# hybrid and over analytic, raymarch, froxel, analytic); scatter scale 2; the adaptive method's
# thesis mask and stencil masked pass. Every base is named, so builds whose default base differs
# compare the same work. Exits 1 on any difference.
# Both builds read the built-in scenes from this checkout's crates/crepuscular/assets (unless
# CREPUSCULAR_ASSETS says otherwise): a build from before they moved there (the top-level
# assets/ of older commits) finds them too.
set -euo pipefail
base=${1:?BASE_BIN}; new=${2:?NEW_BIN}; out=${3:?OUTDIR}
export CREPUSCULAR_ASSETS=${CREPUSCULAR_ASSETS:-$(cd "$(dirname "$0")/.." && pwd)/crates/crepuscular/assets}
frames=${FRAMES:-3}; start=${START:-40}; size=${SIZE:-160x90}
configs=(
  "naive|--method naive"
  "hybrid|--method hybrid"
  "hybrid-s2|--method hybrid --scatter-scale 2"
  "naive-s2|--method naive --scatter-scale 2"
  "adaptive|--method adaptive --base hybrid"
  "adaptive-s2|--method adaptive --base hybrid --scatter-scale 2"
  "adaptive-thesis|--method adaptive --base hybrid --mask thesis"
  "adaptive-stencil|--method adaptive --base hybrid --masked-pass stencil"
  "raymarch|--method raymarch"
  "froxel|--method froxel"
  "analytic|--method analytic"
  "analytic-s2|--method analytic --scatter-scale 2"
  "adaptive-analytic|--method adaptive --base analytic"
)
rm -rf "$out"; mkdir -p "$out/base" "$out/new"
for scene in ${SCENES:-dragon buddha}; do
  for c in "${configs[@]}"; do
    name=${c%%|*}; args=${c#*|}
    failed=()
    for side in base new; do
      bin=$base; [ "$side" = new ] && bin=$new
      log="$out/$side/$scene-$name.log"
      # shellcheck disable=SC2086
      "$bin" render --scene "$scene" $args --frames "$frames" --start "$start" --size "$size" \
        --hdr --out "$out/$side/$scene-$name" >"$log" 2>&1 || failed+=("$side")
    done
    # A configuration both builds refuse (e.g. froxel under a directional light) is skipped, with
    # the refusal shown; one build alone failing is a difference.
    if [ "${#failed[@]}" -eq 2 ]; then
      echo "refused by both: $scene $name: $(grep -v XDG_RUNTIME "$out/new/$scene-$name.log" | tail -1)"
      rm -rf "$out/base/$scene-$name" "$out/new/$scene-$name"
    elif [ "${#failed[@]}" -eq 1 ]; then
      echo "failed (${failed[0]} build only): $scene $name"; grep -v XDG_RUNTIME "$out/${failed[0]}/$scene-$name.log" | tail -3
      exit 1
    fi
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
# stats.json: everything but times must agree (arms, coverage, tiles, the names of the timed passes).
stats=$(python3 - "$out" <<'PY'
import glob, json, sys
def untimed(o):
    if isinstance(o, dict):
        return {k: (sorted(v) if k == "passes_ms" else untimed(v)) for k, v in o.items() if not k.startswith("frame_ms")}
    return [untimed(x) for x in o] if isinstance(o, list) else o
def restrict(new, base, added, path=""):
    """`new` with only the keys `base` has (keys added since are new outputs, not changes)."""
    if isinstance(new, dict) and isinstance(base, dict):
        added.update(path + k for k in new if k not in base)
        return {k: restrict(v, base[k], added, path + k + ".") for k, v in new.items() if k in base}
    if isinstance(new, list) and isinstance(base, list) and len(new) == len(base):
        return [restrict(n, b, added, path) for n, b in zip(new, base)]
    return new
files = sorted(glob.glob(sys.argv[1] + "/base/*/stats.json"))
added, bad = set(), []
for f in files:
    base = untimed(json.load(open(f)))
    if restrict(untimed(json.load(open(f.replace("/base/", "/new/", 1)))), base, added) != base:
        bad.append(f)
for f in bad:
    print("stats differ:", f)
print(f"{len(files)} stats.json compared (times left out), {len(bad)} differ")
if added:
    print("keys only the new build writes (not compared):", ", ".join(sorted(added)))
PY
)
echo "$stats"
[ "$differ" -eq 0 ] && ! grep -q "^stats differ" <<<"$stats"
