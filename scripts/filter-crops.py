#!/usr/bin/env python3
"""The shadow filters side by side at a shaft edge: docs/images/shadow-filters.png.

Renders one frame of a scene by `analytic` with the hard comparison, `analytic` with the box
filter (even 2x2 PCF, exact) and `naive` with the sampler's bilinear 2x2 PCF at a quarter of the
scene's march step, finds the window where the hard and box images differ most, and writes that
window from each, enlarged with nearest-neighbour pixels, left to right: hard, box, bilinear, and
|hard − box| × 64 (grey), which shows where the filters differ.

Usage: scripts/filter-crops.py [OUT.png] [SCENE] [FRAME] [SIZE]
       (default docs/images/shadow-filters.png sun-hall 30 640x360; needs target/release/crepuscular)
Python 3, stdlib only (its own PNG reader and writer: 8-bit RGB or RGBA, non-interlaced).
"""
import os
import struct
import subprocess
import sys
import tempfile
import zlib

WINDOW = (80, 45)  # cropped pixels
ZOOM = 4
GAP = 6


def read_png(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, width, height, channels = 8, b"", 0, 0, 0
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (2, 6), f"{path}: 8-bit RGB or RGBA only"
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x * channels:x * channels + 3]) for x in range(width)])
        prev = line
    return rows


def write_png(path, rows):
    height, width = len(rows), len(rows[0])
    raw = b"".join(b"\x00" + bytes(v for px in row for v in px) for row in rows)
    chunk = lambda kind, body: struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    open(path, "wb").write(png)


def largest_window(diff, window, stride):
    """(x0, y0) of the window (w, h) of `diff` (rows of numbers) with the largest sum, on a grid of
    `stride` pixels: a summed-area table, then every window."""
    h, w = len(diff), len(diff[0])
    sat = [[0] * (w + 1) for _ in range(h + 1)]
    for y in range(h):
        run = 0
        for x in range(w):
            run += diff[y][x]
            sat[y + 1][x + 1] = sat[y][x + 1] + run
    ww, wh = window
    _, x0, y0 = max(((sat[y + wh][x + ww] - sat[y][x + ww] - sat[y + wh][x] + sat[y][x], x, y)
                     for y in range(0, h - wh + 1, stride) for x in range(0, w - ww + 1, stride)))
    return x0, y0


def render(out, scene, frame, size, method, extra):
    subprocess.run(["./target/release/crepuscular", "render", "--scene", scene, "--method", method, "--start",
                    str(frame), "--frames", "1", "--size", size, "--out", out] + extra,
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return read_png(os.path.join(out, f"frame_{frame:04d}.png"))


def main():
    target = sys.argv[1] if len(sys.argv) > 1 else "docs/images/shadow-filters.png"
    scene = sys.argv[2] if len(sys.argv) > 2 else "sun-hall"
    frame = int(sys.argv[3]) if len(sys.argv) > 3 else 30
    size = sys.argv[4] if len(sys.argv) > 4 else "640x360"
    tmp = tempfile.mkdtemp()
    hard = render(os.path.join(tmp, "hard"), scene, frame, size, "analytic", ["--shadow-filter", "hard"])
    boxed = render(os.path.join(tmp, "box"), scene, frame, size, "analytic", ["--shadow-filter", "box"])
    # naive at a fine step (2 cm): its own march noise well below the filters'.
    bilinear = render(os.path.join(tmp, "bilinear"), scene, frame, size, "naive", ["--march-step", "0.02"])
    h, w = len(hard), len(hard[0])
    diff = [[sum(abs(p - q) for p, q in zip(hard[y][x], boxed[y][x])) for x in range(w)] for y in range(h)]
    ww, wh = WINDOW
    x0, y0 = largest_window(diff, WINDOW, 3)
    out_w = 4 * ww * ZOOM + 3 * GAP
    rows = [[(255, 255, 255)] * out_w for _ in range(wh * ZOOM)]
    amplified = [[(min(255, 64 * d // 3),) * 3 for d in row] for row in diff]
    for k, img in enumerate([hard, boxed, bilinear, amplified]):
        for y in range(wh * ZOOM):
            for x in range(ww * ZOOM):
                rows[y][k * (ww * ZOOM + GAP) + x] = img[y0 + y // ZOOM][x0 + x // ZOOM]
    write_png(target, rows)
    differing = sum(1 for row in diff for d in row if d > 0)
    worst = max(max(abs(p - q) for p, q in zip(a, b)) for ra, rb in zip(hard, boxed) for a, b in zip(ra, rb))
    print(f"hard against box, tone-mapped 8-bit: {differing} of {w * h} pixels differ "
          f"({100.0 * differing / (w * h):.2f} %), by at most {worst} levels in a channel")
    print(f"{scene} frame {frame} at {size}: window {ww}x{wh} at ({x0}, {y0}), x{ZOOM}; wrote {target}")


if __name__ == "__main__":
    main()
