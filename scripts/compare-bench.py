#!/usr/bin/env python3
"""Run-to-run noise of `crepuscular bench`: compares two bench.json files of the same command.

Usage: scripts/compare-bench.py A/bench.json B/bench.json

Prints, as Markdown, per cell the median frame time of both runs and their ratio, and for the
adaptive cells the speedup over hybrid in both runs; then the spread of those over all cells
(median and largest |B/A - 1| of frame times, largest |speedup B - speedup A|). Python 3, stdlib.
"""
import json
import statistics
import sys


def cells(path):
    d = json.load(open(path))
    return d, {(r["scene"], r["scatter_scale"], r["variant"]): r for r in d["results"]}


def speedups(rows):
    out = {}
    for (scene, scale, variant), r in rows.items():
        h = rows.get((scene, scale, "hybrid"))
        if r["method"] == "adaptive" and h:
            out[(scene, scale, variant)] = h["frame_ms_median"] / r["frame_ms_median"]
    return out


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    (da, a), (db, b) = cells(sys.argv[1]), cells(sys.argv[2])
    if da["adapter"] != db["adapter"] or da["size"] != db["size"]:
        sys.exit("the two runs differ in adapter or size")
    sa, sb = speedups(a), speedups(b)
    print(f"runs: {sys.argv[1]} ({da['wall_s']:.0f} s) and {sys.argv[2]} ({db['wall_s']:.0f} s), "
          f"{da['adapter']['name']}, {da['size'][0]}x{da['size'][1]}\n")
    print("| scene | scale | method | ms A | ms B | B/A | speedup A | speedup B |")
    print("|---|---|---|---|---|---|---|---|")
    ratios, deltas = [], []
    for key in a:
        if key not in b:
            continue
        ra, rb = a[key]["frame_ms_median"], b[key]["frame_ms_median"]
        ratios.append(rb / ra)
        s = ("—", "—")
        if key in sa and key in sb:
            s = (f"{sa[key]:.2f}×", f"{sb[key]:.2f}×")
            deltas.append(abs(sb[key] - sa[key]))
        print(f"| {key[0]} | {key[1]} | {key[2]} | {ra:.1f} | {rb:.1f} | {rb / ra:.3f} | {s[0]} | {s[1]} |")
    dev = [abs(r - 1.0) for r in ratios]
    print(f"\ncells: {len(ratios)}; frame time B/A: median |B/A − 1| = {statistics.median(dev) * 100:.1f} %, "
          f"largest {max(dev) * 100:.1f} %; speedup: median |ΔB−A| = {statistics.median(deltas):.3f}, "
          f"largest {max(deltas):.3f}")


if __name__ == "__main__":
    main()
