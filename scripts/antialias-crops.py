#!/usr/bin/env python3
"""An edge before and after anti-aliasing: docs/images/antialias-<scene>.png.

Renders one frame of a scene by the default method at one sample per pixel (`--aa 1`), at 4x4
(`--aa 4`) and at 8x8 (`--aa 8`), finds the window where one sample and 8x8 differ most (the
edges), and writes that window from each, enlarged with nearest-neighbour pixels, left to right:
--aa 1, --aa 4, --aa 8.

Usage: scripts/antialias-crops.py [OUT.png] [SCENE] [FRAME] [SIZE]
       (default docs/images/antialias-thin-sky.png crates/crepuscular/tests/data/thin-sky.toml 0
       320x180; needs target/release/crepuscular)
Python 3, stdlib only (the PNG reader and writer of scripts/filter-crops.py).
"""
import importlib.util
import os
import subprocess
import sys
import tempfile

WINDOW = (64, 40)  # cropped pixels
ZOOM = 4
GAP = 6

_spec = importlib.util.spec_from_file_location("filter_crops", os.path.join(os.path.dirname(__file__), "filter-crops.py"))
_crops = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_crops)


def render(out, scene, frame, size, aa):
    subprocess.run(["target/release/crepuscular", "render", "--scene", scene, "--start", str(frame), "--frames", "1",
                    "--size", size, "--aa", str(aa), "--out", out], check=True, capture_output=True)
    return _crops.read_png(os.path.join(out, f"frame_{frame:04d}.png"))


def main():
    scene = sys.argv[2] if len(sys.argv) > 2 else "crates/crepuscular/tests/data/thin-sky.toml"
    name = os.path.splitext(os.path.basename(scene))[0]
    target = sys.argv[1] if len(sys.argv) > 1 else f"docs/images/antialias-{name}.png"
    frame = int(sys.argv[3]) if len(sys.argv) > 3 else 0
    size = sys.argv[4] if len(sys.argv) > 4 else "320x180"
    tmp = tempfile.mkdtemp()
    images = [render(os.path.join(tmp, f"aa{k}"), scene, frame, size, k) for k in (1, 4, 8)]
    one, best_aa = images[0], images[2]
    h, w = len(one), len(one[0])
    diff = [[sum(abs(p - q) for p, q in zip(one[y][x], best_aa[y][x])) for x in range(w)] for y in range(h)]
    ww, wh = WINDOW
    x0, y0 = _crops.largest_window(diff, WINDOW, 2)
    out_w = len(images) * ww * ZOOM + (len(images) - 1) * GAP
    rows = [[(255, 255, 255)] * out_w for _ in range(wh * ZOOM)]
    for k, img in enumerate(images):
        for y in range(wh * ZOOM):
            for x in range(ww * ZOOM):
                rows[y][k * (ww * ZOOM + GAP) + x] = img[y0 + y // ZOOM][x0 + x // ZOOM][:3]
    _crops.write_png(target, rows)
    print(f"{scene} frame {frame} at {size}: window {ww}x{wh} at ({x0}, {y0}), x{ZOOM}, --aa 1 | 4 | 8; wrote {target}")


if __name__ == "__main__":
    main()
