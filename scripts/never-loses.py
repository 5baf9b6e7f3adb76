#!/usr/bin/env python3
"""Tabulates scripts/never-loses.sh's runs as Markdown.

Usage: scripts/never-loses.py OUT [BASE]

Per size, scene and run: the base's and adaptive's median and mean frame time, the speedup
base / adaptive by median and by mean (>= 1: adaptive is faster; the mean counts every frame,
the schedule's exploration included), where measured the control (adaptive-exact-1: the
adaptive renderer with every frame full) against the base and adaptive against the control, the arms adaptive ran, its mean coverage, the load
average when the run began. Then per size the lowest speedup and the spread between runs of
the same cell (the noise). Python 3, stdlib.
"""
import json
import os
import sys

SCENES = ["dragon", "bunny", "buddha", "donuts-dragon", "big-scene", "yeah-right"]


def main():
    out = sys.argv[1]
    base = sys.argv[2] if len(sys.argv) > 2 else "hybrid"
    print(f"| size | scene | run | {base} ms (median, mean) | adaptive ms (median, mean) | speedup (median) "
          f"| speedup (mean) | control: reuse 1 / {base} (median, mean) | adaptive / control (median, mean) "
          f"| arms | coverage | load |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    summary = []
    sizes = sorted((s for s in os.listdir(out) if "x" in s), key=lambda s: int(s.split("x")[0]))
    for size in sizes:
        lows, spreads = [], []
        for scene in SCENES:
            per_run = []
            d = os.path.join(out, size, scene)
            for run in sorted(os.listdir(d)) if os.path.isdir(d) else []:
                path = os.path.join(d, run, "bench.json")
                if not os.path.exists(path):
                    continue
                rows = {r["variant"]: r for r in json.load(open(path))["results"]}
                name = "adaptive-exact" if base == "hybrid" else f"adaptive-{base}-exact"
                if base not in rows or name not in rows:
                    continue
                b, a = rows[base], rows[name]
                med = b["frame_ms_median"] / a["frame_ms_median"]
                mean = b["frame_ms_mean"] / a["frame_ms_mean"]
                per_run.append((med, mean))
                c = rows.get(f"{name}-1")
                control = (f"{b['frame_ms_median'] / c['frame_ms_median']:.3f}×, "
                           f"{b['frame_ms_mean'] / c['frame_ms_mean']:.3f}× | "
                           f"{c['frame_ms_median'] / a['frame_ms_median']:.3f}×, "
                           f"{c['frame_ms_mean'] / a['frame_ms_mean']:.3f}×") if c else "— | —"
                arms = ", ".join(f"{k} {v}" for k, v in sorted(a["arms"].items(), key=lambda kv: -kv[1]))
                load = open(os.path.join(d, run, "load")).read().strip()
                print(f"| {size} | {scene} | {run[3:]} | {b['frame_ms_median']:.1f}, {b['frame_ms_mean']:.1f} | "
                      f"{a['frame_ms_median']:.1f}, {a['frame_ms_mean']:.1f} | {med:.3f}× | {mean:.3f}× | {control} | {arms} | "
                      f"{100 * a['coverage_mean']:.1f} % | {load} |")
            if per_run:
                lows.append((min(min(r) for r in per_run), scene))
            if len(per_run) > 1:
                spreads.append(max(r[0] for r in per_run) - min(r[0] for r in per_run))
                spreads.append(max(r[1] for r in per_run) - min(r[1] for r in per_run))
        if lows:
            low = min(lows)
            spread = f"; largest spread of a cell's speedup between runs {max(spreads):.3f}" if spreads else ""
            summary.append(f"- {size}: lowest speedup (median or mean, any run) {low[0]:.3f}× ({low[1]}){spread}")
    print()
    print("\n".join(summary))


if __name__ == "__main__":
    main()
