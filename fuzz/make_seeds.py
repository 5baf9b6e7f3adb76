#!/usr/bin/env python3
"""Writes small seed corpora for the fuzz targets into fuzz/corpus/<target>/, cut from crates/crepuscular/assets/.

A small piece of a shipped mesh (the first FACES faces of bunny_3k.obj and the vertices they
use) is written in every format and variant the loaders read; the scene seeds are the shipped
scene files, as they are and with their mesh paths replaced by built-in shapes (so the fuzzer
reaches past mesh loading). Every seed is a few kilobytes; nothing here is committed but this
script (corpus/ is ignored).

Usage: python3 fuzz/make_seeds.py   (from anywhere; paths are relative to this file)
"""

import base64
import gzip
import json
import pathlib
import re
import struct

FACES = 40
HERE = pathlib.Path(__file__).resolve().parent
ASSETS = HERE.parent / "crates" / "crepuscular" / "assets"
CORPUS = HERE / "corpus"


def small_mesh():
    """The first FACES faces of bunny_3k.obj with the vertices they use, reindexed from 0."""
    positions, faces = [], []
    for line in (ASSETS / "meshes" / "bunny_3k.obj").read_text().splitlines():
        words = line.split()
        if words[:1] == ["v"]:
            positions.append(tuple(float(w) for w in words[1:4]))
        elif words[:1] == ["f"] and len(faces) < FACES:
            faces.append([int(w.split("/")[0]) - 1 for w in words[1:]])
    used = sorted({i for f in faces for i in f})
    remap = {old: new for new, old in enumerate(used)}
    return [positions[i] for i in used], [[remap[i] for i in f] for f in faces]


def obj(v, f):
    out = ["# seed cut from bunny_3k.obj", "o piece", "s 1"]
    out += [f"v {x} {y} {z}" for x, y, z in v]
    out += ["vt 0.5 0.5", "vn 0 0 1"]
    for k, face in enumerate(f):
        # All four corner syntaxes and relative indices.
        corners = [str(i + 1) for i in face]
        if k % 4 == 1:
            corners = [f"{c}/1" for c in corners]
        elif k % 4 == 2:
            corners = [f"{c}//1" for c in corners]
        elif k % 4 == 3:
            corners = [str(i - len(v)) for i in face]
        out.append("f " + " ".join(corners))
    # A quad, fan-triangulated.
    out.append("f 1 2 3 4")
    return ("\n".join(out) + "\n").encode()


def ply_header(fmt, v, f, extra):
    head = ["ply", f"format {fmt} 1.0", "comment seed cut from bunny_3k.obj", f"element vertex {len(v)}",
            "property float x", "property float y", "property float z"]
    if extra:
        head += ["property uchar red", "property list uchar short junk"]
    head += [f"element face {len(f)}", "property list uchar int vertex_indices"]
    if extra:
        head += ["element material 1", "property double shine"]
    return ("\n".join(head + ["end_header"]) + "\n").encode()


def ply_ascii(v, f, extra=True):
    body = []
    for x, y, z in v:
        body.append(f"{x} {y} {z}" + (" 7 2 -5 300" if extra else ""))
    body += [f"{len(face)} " + " ".join(map(str, face)) for face in f]
    if extra:
        body.append("0.5")
    return ply_header("ascii", v, f, extra) + ("\n".join(body) + "\n").encode()


def ply_binary(v, f, big, extra=True):
    e = ">" if big else "<"
    body = b""
    for p in v:
        body += struct.pack(e + "3f", *p)
        if extra:
            body += struct.pack(e + "BBhh", 7, 2, -5, 300)
    for face in f:
        body += struct.pack(e + "B", len(face)) + struct.pack(e + f"{len(face)}i", *face)
    if extra:
        body += struct.pack(e + "d", 0.5)
    fmt = "binary_big_endian" if big else "binary_little_endian"
    return ply_header(fmt, v, f, extra) + body


def stl_ascii(v, f):
    out = ["solid piece"]
    for a, b, c in f:
        out += ["  facet normal 0 0 0", "    outer loop"]
        out += [f"      vertex {x} {y} {z}" for x, y, z in (v[a], v[b], v[c])]
        out += ["    endloop", "  endfacet"]
    return ("\n".join(out + ["endsolid piece"]) + "\n").encode()


def stl_binary(v, f):
    out = b"solid binary seed".ljust(80, b" ") + struct.pack("<I", len(f))
    for tri in f:
        out += b"\0" * 12 + b"".join(struct.pack("<3f", *v[i]) for i in tri) + b"\0\0"
    return out


def gltf_parts(v, f, index_format):
    """(JSON dict, binary buffer) with packed positions and indices."""
    pos = b"".join(struct.pack("<3f", *p) for p in v)
    idx = b"".join(struct.pack("<" + index_format, i) for face in f for i in face)
    while len(idx) % 4:
        idx += b"\0"
    lo = [min(p[k] for p in v) for k in range(3)]
    hi = [max(p[k] for p in v) for k in range(3)]
    component = {"B": 5121, "H": 5123, "I": 5125}[index_format]
    n = 3 * len(f)
    doc = {
        "asset": {"version": "2.0", "generator": "crepuscular fuzz seed"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"children": [1, 2], "translation": [0, 0, 0]},
            {"mesh": 0, "rotation": [0, 0.7071068, 0, 0.7071068]},
            {"mesh": 0, "scale": [-1, 1, 1], "matrix": None},
        ],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": 0}, "indices": 1},
            {"attributes": {"POSITION": 0}, "indices": 2, "mode": 4},
        ]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(v), "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": component, "count": n // 2 // 3 * 3, "type": "SCALAR"},
            {"bufferView": 1, "byteOffset": n // 2 // 3 * 3 * struct.calcsize(index_format),
             "componentType": component, "count": n - n // 2 // 3 * 3, "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteLength": len(pos)},
            {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)},
        ],
        "buffers": [{"byteLength": len(pos) + len(idx)}],
    }
    del doc["nodes"][2]["matrix"]
    return doc, pos + idx


def gltf(v, f):
    doc, buf = gltf_parts(v, f, "H")
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(buf).decode()
    return json.dumps(doc, indent=1).encode()


def glb(v, f):
    doc, buf = gltf_parts(v, f, "I")
    j = json.dumps(doc).encode()
    j += b" " * (-len(j) % 4)
    buf += b"\0" * (-len(buf) % 4)
    total = 12 + 8 + len(j) + 8 + len(buf)
    return (b"glTF" + struct.pack("<II", 2, total) + struct.pack("<I", len(j)) + b"JSON" + j
            + struct.pack("<I", len(buf)) + b"BIN\0" + buf)


def scenes():
    """The shipped scenes, and the same with every mesh path replaced by a builtin."""
    shapes = ['{ builtin = "box", size = [1.0, 2.0, 0.5] }', '{ builtin = "sphere", radius = 0.5, segments = 8, rings = 4 }',
              '{ builtin = "torus", major_radius = 0.5, minor_radius = 0.2, segments = 8, sides = 6 }',
              '{ builtin = "torus-knot", p = 2, q = 3, segments = 32, sides = 6 }', '{ builtin = "plane", size = [4, 4] }']
    out = {}
    for path in sorted((ASSETS / "scenes").glob("*.toml")):
        text = path.read_text()
        out[path.stem] = text.encode()
        k = iter(range(1000))
        builtin = re.sub(r'^mesh = "[^"]*"', lambda m: "mesh = " + shapes[next(k) % len(shapes)], text, flags=re.M)
        out[path.stem + "-builtin"] = builtin.encode()
    return out


def handle_api():
    """Byte programs for the handle_api target (see fuzz_targets/handle_api.rs for the decoding):
    a ball added and placed, a spot light, then for each method its settings and two frames."""
    f = lambda x: int(round(x * 16 + 135))  # a float byte: (b - 135) / 16
    ball = [0, 1, 9, 4]  # add_mesh: a sphere of 12 segments and 6 rings
    place = [3, 0, 4, 0, f(0), f(1), f(0), f(0), f(0), f(1.5), f(0), 1]  # add_object at (0, 1.5, 0)
    light = [7, 1, f(0), f(0), f(0), 0, 0, 0, f(0), f(3), f(0)]  # a spot light at (0, 3, 0)
    frame = [12, 2, 16, 8, 0, 2, 1]  # a 32x24 frame, submitted
    seeds = {}
    for k, method in enumerate(["naive", "hybrid", "adaptive", "raymarch", "froxel", "analytic"]):
        settings = [9, k, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
        seeds[f"{method}.bin"] = bytes(ball + place + light + settings + frame + frame)
    # Adaptive over analytic; a move between the frames; a removal.
    settings = [9, 2, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    move = [6, 0, 4, 0, f(0), f(1), f(0), f(0), f(0.5), f(1.5), f(0)]
    seeds["adaptive-analytic.bin"] = bytes(ball + place + light + settings + frame + move + frame + [5, 0] + frame)
    return seeds


def main():
    v, f = small_mesh()
    seeds = {
        "obj": {"piece.obj": obj(v, f)},
        "ply_ascii": {"piece.ply": ply_ascii(v, f), "plain.ply": ply_ascii(v, f, extra=False)},
        "ply_binary": {"le.ply": ply_binary(v, f, False), "be.ply": ply_binary(v, f, True),
                       "plain.ply": ply_binary(v, f, False, extra=False)},
        "stl": {"ascii.stl": stl_ascii(v, f), "binary.stl": stl_binary(v, f)},
        "gltf": {"piece.gltf": gltf(v, f)},
        "glb": {"piece.glb": glb(v, f)},
        "scene": {f"{name}.toml": text for name, text in scenes().items()},
        "handle_api": handle_api(),
    }
    binary = ply_binary(v, f, False)
    ascii_ply = ply_ascii(v, f)
    seeds["ply_gz"] = {
        "binary.ply.gz": gzip.compress(binary, mtime=0),
        "ascii.ply.gz": gzip.compress(ascii_ply, mtime=0),
        # Two members, split inside the header: one stream per RFC 1952.
        "multi.ply.gz": gzip.compress(binary[:40], mtime=0) + gzip.compress(binary[40:], mtime=0),
    }
    total = 0
    for target, files in seeds.items():
        d = CORPUS / target
        d.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            (d / name).write_bytes(data)
            total += len(data)
    print(f"wrote {sum(map(len, seeds.values()))} seeds, {total} bytes, into {CORPUS}")


if __name__ == "__main__":
    main()
