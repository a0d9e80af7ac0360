"""Regenerates the synthetic .mat files of the corpus (ours, not LASA data): python3 make.py.

Needs numpy and scipy. Each file is a LASA-like layout (`demos`, a 1 x k cell of structs with
`pos` 2 x m and `t` 1 x m) or a deliberate breakage of it; expected.json says what each gives.
"""
import numpy as np
from scipy.io import savemat


def demo(m, phase=0.0, t=None):
    s = np.linspace(0.0, 1.0, m)
    pos = np.vstack([np.cos(3 * s + phase) * 10, np.sin(2 * s) * 5])
    tt = np.linspace(0.0, 2.0, m) if t is None else t
    return {"pos": pos, "t": tt.reshape(1, -1), "dt": 2.0 / (m - 1)}


def cell(items):
    c = np.empty((1, len(items)), dtype=object)
    for i, x in enumerate(items):
        c[0, i] = x
    return c


savemat("ok-two-demos.mat", {"demos": cell([demo(50), demo(60, 0.3)])})
savemat("ok-compressed.mat", {"demos": cell([demo(40)])}, do_compression=True)
savemat("no-demos-variable.mat", {"other": cell([demo(20)])})
savemat("demos-not-cell.mat", {"demos": np.ones((2, 3))})
savemat("time-not-increasing.mat", {"demos": cell([demo(20, t=np.r_[np.linspace(0, 1, 19), 0.5])])})
with open("ok-two-demos.mat", "rb") as f:
    data = f.read()
with open("truncated.mat", "wb") as f:
    f.write(data[: len(data) // 2])
with open("not-mat.mat", "wb") as f:
    f.write(b"this is a text file, not MATLAB\n")
header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Sun Dec 13 00:00:00 2026 HDF5 schema 1.00 ."
with open("v73.mat", "wb") as f:
    f.write(header.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM" + b"\x89HDF\r\n\x1a\n" + b"\x00" * 64)

# Hostile sizes behind a valid header, each refused from a declared size before it is inflated
# (hand-written: scipy writes only honest files).
import struct
import zlib

head = b"MATLAB 5.0 MAT-file, synthetic".ljust(116, b" ") + b"\x00" * 8 + b"\x00\x01IM"


def compressed(stream):
    z = zlib.compress(stream, 9)
    return struct.pack("<II", 15, len(z)) + z


# A deflate bomb: a matrix tag declaring 4 GiB - 8 bytes, then zeros (64 KiB here; the tag alone
# is what the reader refuses).
with open("bomb-4gib.mat", "wb") as f:
    f.write(head + compressed(struct.pack("<II", 14, 0xFFFFFFF8) + b"\x00" * 65536))
# A tag claiming 200 MB from a few compressed bytes: nothing is reserved for it.
with open("lie-declared-size.mat", "wb") as f:
    f.write(head + compressed(struct.pack("<II", 14, 200_000_000)))
