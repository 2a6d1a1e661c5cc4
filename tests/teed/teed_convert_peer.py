#!/usr/bin/env python3
"""Peer of tests/teed/teed.cpp's converter round trip.

  teed_convert_peer.py CONVERTER WORKDIR

Builds a randomly initialised PyTorch TEED (the TED module tree of xavysp/TEED, as written in
tests/nn/torch_peer.py), saves its state dict as a DataParallel-style `.pth` ("module."
names), converts it with CONVERTER (python/teed_convert.py) to WORKDIR/teed.safetensors, and
writes WORKDIR/io.safetensors with a fixed input "x" [1, H, W, 3] and TEED's four outputs "y"
[1, H, W, 4] (channel-last, geomhair's layout).
"""
import os
import subprocess
import sys

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "nn"))
from torch_peer import TEED, to_nchw, to_nhwc, write_safetensors  # noqa: E402


def main():
    converter, work = sys.argv[1], sys.argv[2]
    torch.manual_seed(15)
    model = TEED()
    with torch.no_grad():  # non-zero biases everywhere (torch's default init already has them)
        for p in model.parameters():
            p.add_(0.01 * torch.randn_like(p))
    pth = os.path.join(work, "teed.pth")
    torch.save({"module." + k: v for k, v in model.state_dict().items()}, pth)
    subprocess.run([sys.executable, converter, pth, os.path.join(work, "teed.safetensors")], check=True)
    x = 60.0 * torch.randn(1, 24, 40, 3)
    with torch.no_grad():
        y = to_nhwc(model(to_nchw(x)))
    write_safetensors(os.path.join(work, "io.safetensors"), {"x": x, "y": y})


if __name__ == "__main__":
    main()
