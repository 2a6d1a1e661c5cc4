#!/usr/bin/env python3
"""PyTorch peer of bench_teed: TEED (tests/nn/torch_peer.py) with WEIGHTS on VIEWS random SIZE² images,
one at a time, THREADS threads; prints the seconds.

  bench_teed_peer.py WEIGHTS VIEWS SIZE THREADS
"""
import os
import sys
import time

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "nn"))
from torch_peer import TEED, read_safetensors  # noqa: E402


def main():
    weights, views, size, threads = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    torch.set_num_threads(threads)
    model = TEED()
    model.load_state_dict(read_safetensors(weights)[0])
    model.eval()
    g = torch.Generator().manual_seed(3)
    xs = [255 * torch.rand(1, 3, size, size, generator=g) - 116 for _ in range(views)]
    with torch.no_grad():
        model(xs[0])
        t = time.time()
        for x in xs:
            model(x)
        print("%.3f" % (time.time() - t))


if __name__ == "__main__":
    main()
