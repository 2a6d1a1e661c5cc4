#!/usr/bin/env python3
"""Converts a TEED checkpoint (xavysp/TEED, a PyTorch `.pth` state dict) into the safetensors
file geomhair reads (`geomhair orient2d --detector teed --teed OUT.safetensors`).

  teed_convert.py IN.pth OUT.safetensors

The state dict may be wrapped ({"state_dict": ...} or {"model": ...}) and its names prefixed
with "module." (DataParallel); both are undone. geomhair's TEED (include/geomhair/nn/teed.hpp)
uses TEED's own parameter names and PyTorch's weight layouts, so the tensors are written as
they are, in float32. The file must hold exactly TEED's 58,910 parameters (else one line says
what is wrong and the exit status is 1). Needs torch and numpy (Debian: python3-torch).
"""
import json
import struct
import sys

import numpy as np
import torch

TEED_PARAMETERS = 58910


def teed_names():
    """TEED's parameter names and shapes (nn/teed.hpp)."""
    s = {}

    def conv(name, cin, cout, k, groups=1):
        s[name + ".weight"] = (cout, cin // groups, k, k)
        s[name + ".bias"] = (cout,)

    def deconv(name, cin, cout, k):
        s[name + ".weight"] = (cin, cout, k, k)
        s[name + ".bias"] = (cout,)

    conv("block_1.conv1", 3, 16, 3)
    conv("block_1.conv2", 16, 16, 3)
    conv("block_2.conv1", 16, 32, 3)
    conv("block_2.conv2", 32, 32, 3)
    conv("dblock_3.denselayer1.conv1", 32, 48, 3)
    conv("dblock_3.denselayer1.conv2", 48, 48, 3)
    conv("side_1.conv", 16, 32, 1)
    conv("pre_dense_3.conv", 32, 48, 1)
    for b, (cin, up) in enumerate([(16, 1), (32, 1), (48, 2)]):
        for i in range(up):
            cout = 1 if i == up - 1 else 16
            base = "up_block_%d.features." % (b + 1)
            conv(base + str(3 * i), cin, cout, 1)
            deconv(base + str(3 * i + 2), cout, cout, 2 ** up)
            cin = cout
    conv("block_cat.DWconv1", 3, 24, 3, groups=3)
    conv("block_cat.DWconv2", 24, 24, 3, groups=24)
    return s


def fail(message):
    sys.stderr.write("teed_convert.py: " + message + "\n")
    sys.exit(1)


def main():
    if len(sys.argv) != 3:
        sys.stderr.write("usage: teed_convert.py IN.pth OUT.safetensors\n")
        sys.exit(2)
    src, dst = sys.argv[1], sys.argv[2]
    try:
        state = torch.load(src, map_location="cpu")
    except Exception as e:  # noqa: BLE001 - any unreadable file is one line
        fail("%s: cannot read the checkpoint (%s)" % (src, str(e).splitlines()[0] if str(e) else type(e).__name__))
    for key in ("state_dict", "model"):
        if isinstance(state, dict) and key in state and isinstance(state[key], dict):
            state = state[key]
    if not isinstance(state, dict):
        fail("%s: not a state dict" % src)
    tensors = {}
    for name, t in state.items():
        if not torch.is_tensor(t):
            continue
        if name.startswith("module."):
            name = name[len("module."):]
        tensors[name] = t.detach().to(torch.float32).contiguous().cpu()
    expected = teed_names()
    for name, shape in expected.items():
        if name not in tensors:
            fail("%s: missing TEED tensor '%s'" % (src, name))
        if tuple(tensors[name].shape) != shape:
            fail("%s: tensor '%s' has shape %s, TEED's is %s" % (src, name, list(tensors[name].shape), list(shape)))
    extra = sorted(set(tensors) - set(expected))
    if extra:
        fail("%s: tensor '%s' is not TEED's" % (src, extra[0]))
    total = sum(int(np.prod(s)) for s in expected.values())
    assert total == TEED_PARAMETERS, total
    header, blobs, offset = {}, [], 0
    for name in sorted(expected):
        b = tensors[name].numpy().astype("<f4").tobytes()
        header[name] = {"dtype": "F32", "shape": list(expected[name]), "data_offsets": [offset, offset + len(b)]}
        blobs.append(b)
        offset += len(b)
    header["__metadata__"] = {"format": "teed", "source": "converted from a PyTorch TEED state dict (python/teed_convert.py)"}
    text = json.dumps(header, separators=(",", ":")).encode()
    text += b" " * ((8 - len(text) % 8) % 8)
    with open(dst, "wb") as f:
        f.write(struct.pack("<Q", len(text)))
        f.write(text)
        for b in blobs:
            f.write(b)
    print("wrote %s: %d tensors, %d parameters" % (dst, len(expected), total))


if __name__ == "__main__":
    main()
