#!/usr/bin/env python3
"""Tabulates scripts/never-loses.sh's runs as Markdown.

Usage: scripts/never-loses.py OUT [BASE]

Per size and scene: the base's median frame time in its two runs (a: just before adaptive, b:
after), adaptive's median and mean, adaptive / base as a speedup (base a over adaptive: >= 1
means adaptive is faster; by median and by mean), the base's own b/a ratio (its noise), the
old schedule's speedup when measured, and the arms adaptive ran. Python 3, stdlib.
"""
import json
import os
import sys


def rows(path):
    if not os.path.exists(path):
        return {}
    return {r["variant"]: r for r in json.load(open(path))["results"]}


def load(path):
    try:
        return open(path).read().strip().split(":")[1].split(",")[0].strip()
    except (OSError, IndexError):
        return "?"


def main():
    out = sys.argv[1]
    base = sys.argv[2] if len(sys.argv) > 2 else "hybrid"
    worst = []
    print(f"| size | scene | {base} a ms | {base} b ms | b/a (noise) | adaptive ms (median) | adaptive ms (mean) "
          f"| speedup (median) | speedup (mean) | old schedule speedup (median, mean) | arms | coverage | load |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    sizes = sorted(os.listdir(out), key=lambda s: int(s.split("x")[0]) if "x" in s else 0)
    for size in sizes:
        if not os.path.isdir(os.path.join(out, size)):
            continue
        for scene in ["dragon", "bunny", "buddha", "donuts-dragon", "big-scene", "yeah-right"]:
            d = os.path.join(out, size, scene)
            a, b, old = rows(f"{d}/a/bench.json"), rows(f"{d}/b/bench.json"), rows(f"{d}/old/bench.json")
            if base not in a or "adaptive-exact" not in a:
                continue
            ha, ad = a[base], a["adaptive-exact"]
            hb = b.get(base)
            med = ha["frame_ms_median"] / ad["frame_ms_median"]
            mean = ha["frame_ms_mean"] / ad["frame_ms_mean"]
            worst.append((min(med, mean), size, scene))
            o = old.get("adaptive-exact")
            old_s = (f"{ha['frame_ms_median'] / o['frame_ms_median']:.3f}×, "
                     f"{ha['frame_ms_mean'] / o['frame_ms_mean']:.3f}×") if o and "frame_ms_mean" in o else (
                f"{ha['frame_ms_median'] / o['frame_ms_median']:.3f}× (median)" if o else "—")
            arms = ", ".join(f"{k} {v}" for k, v in sorted(ad["arms"].items(), key=lambda kv: -kv[1]))
            print(f"| {size} | {scene} | {ha['frame_ms_median']:.1f} | "
                  f"{hb['frame_ms_median']:.1f} | {hb['frame_ms_median'] / ha['frame_ms_median']:.3f} | "
                  if hb else f"| {size} | {scene} | {ha['frame_ms_median']:.1f} | — | — | ", end="")
            print(f"{ad['frame_ms_median']:.1f} | {ad['frame_ms_mean']:.1f} | {med:.3f}× | {mean:.3f}× | {old_s} | "
                  f"{arms} | {100 * ad['coverage_mean']:.1f} % | {load(d + '/load-before')}–{load(d + '/load-after')} |")
    if worst:
        w = min(worst)
        print(f"\nLowest speedup (median or mean): {w[0]:.3f}× ({w[2]} at {w[1]}).")


if __name__ == "__main__":
    main()
