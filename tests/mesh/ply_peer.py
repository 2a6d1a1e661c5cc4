"""Peer for tests/mesh/ply.cpp: reads a binary little-endian PLY mesh with numpy alone and
prints the sums of x, y, z, s, t and of all face indices (any float/int vertex properties,
faces as 'list uchar int vertex_indices')."""
import sys

import numpy as np

TYPES = {"char": "i1", "uchar": "u1", "short": "<i2", "ushort": "<u2", "int": "<i4", "uint": "<u4",
         "float": "<f4", "double": "<f8", "int8": "i1", "uint8": "u1", "int16": "<i2", "uint16": "<u2",
         "int32": "<i4", "uint32": "<u4", "float32": "<f4", "float64": "<f8"}

data = open(sys.argv[1], "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
header = data[:end].decode("ascii").splitlines()
assert "format binary_little_endian 1.0" in header
elements = []
for line in header:
    words = line.split()
    if words[0] == "element":
        elements.append([words[1], int(words[2]), []])
    elif words[0] == "property":
        elements[-1][2].append(words[1:])
offset = end
sums = {}
for name, count, props in elements:
    if name == "vertex":
        dtype = np.dtype([(p[1], TYPES[p[0]]) for p in props])
        rec = np.frombuffer(data, dtype=dtype, count=count, offset=offset)
        offset += dtype.itemsize * count
        for key in "x y z s t".split():
            sums[key] = float(np.sum(rec[key].astype(np.float64)))
    elif name == "face":
        assert props == [["list", "uchar", "int", "vertex_indices"]]
        dtype = np.dtype([("n", "u1"), ("i", "<i4", (3,))])
        rec = np.frombuffer(data, dtype=dtype, count=count, offset=offset)
        assert np.all(rec["n"] == 3)
        sums["f"] = int(np.sum(rec["i"].astype(np.int64)))
print(repr(sums["x"]), repr(sums["y"]), repr(sums["z"]), repr(sums["s"]), repr(sums["t"]), sums["f"])
