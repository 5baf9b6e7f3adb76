"""An independent reader for `render --hdr exr`: OpenEXR's own Python bindings (the reference
implementation's C++ library) read each frame_NNNN.exr, and every sample of its radiance (R, G,
B) and in-scattering (lsctr.R, lsctr.G, lsctr.B) must equal the PFMs of the same frames bit for
bit in f32 (`exr`), or be the PFM's value rounded to the nearest half (`exr-half`, numpy's
round-to-nearest-even). The other channels: ds finite and > 0 or +inf, mask only 0 or 1.

usage: exr_equals_pfm.py PFM_DIR EXR_DIR f32|f16 FRAME...
prints one line per frame; exits 1 on the first difference."""
import sys

import numpy as np
import OpenEXR


def read_pfm(path):
    with open(path, "rb") as f:
        data = f.read()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos : pos + 1].isspace():
            pos += 1
        start = pos
        while not data[pos : pos + 1].isspace():
            pos += 1
        fields.append(data[start:pos].decode())
    pos += 1
    assert fields[0] == "PF", f"{path}: not a colour PFM"
    w, h, scale = int(fields[1]), int(fields[2]), float(fields[3])
    dtype = "<f4" if scale < 0 else ">f4"
    rgb = np.frombuffer(data, dtype=dtype, count=w * h * 3, offset=pos).reshape(h, w, 3)
    return rgb[::-1].astype(np.float32)  # PFM rows run bottom to top


def main():
    pfm_dir, exr_dir, kind, frames = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
    for frame in frames:
        with OpenEXR.File(f"{exr_dir}/frame_{frame}.exr", separate_channels=True) as f:
            channels = {name: np.asarray(c.pixels) for name, c in f.channels().items()}
        for prefix, pfm in (("", "frame"), ("lsctr.", "lsctr")):
            want = read_pfm(f"{pfm_dir}/{pfm}_{frame}.pfm")
            for c, name in enumerate("RGB"):
                got = channels[prefix + name]
                expect = want[:, :, c]
                if kind == "f32":
                    assert got.dtype == np.float32, f"{prefix}{name}: {got.dtype}"
                    same = got.view(np.uint32) == expect.view(np.uint32)
                else:
                    assert got.dtype == np.float16, f"{prefix}{name}: {got.dtype}"
                    same = got.view(np.uint16) == expect.astype(np.float16).view(np.uint16)
                if got.shape != expect.shape or not same.all():
                    bad = np.argwhere(~same)[0] if got.shape == expect.shape else None
                    print(f"frame {frame} {prefix}{name}: differs from {pfm}_{frame}.pfm at {bad}")
                    sys.exit(1)
        ds = channels["ds"].astype(np.float64)
        assert ((ds > 0) & np.isfinite(ds) | np.isposinf(ds)).all(), f"frame {frame}: ds not > 0 or +inf"
        if "mask" in channels:
            assert np.isin(channels["mask"], [0.0, 1.0]).all(), f"frame {frame}: mask not 0/1"
        h, w = channels["R"].shape
        keys = " ".join(sorted(channels))
        print(f"frame {frame}: {w}x{h} {kind} equal to the PFMs; channels {keys}")


main()
