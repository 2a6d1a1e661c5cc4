#!/usr/bin/env python3
"""Peer of bench_samplers: k-diffusion's sample_heun (re-implemented as in kdiffusion_reference.py)
with the exact denoiser of the same 2-D mixture of eight Gaussians, in torch float64 on the CPU.

Usage: bench_samplers_peer.py N STEPS THREADS REPEATS   (prints the best wall time in seconds)
"""
import math
import sys
import time

import torch

sys.path.insert(0, __file__.rsplit('/', 1)[0])
from kdiffusion_reference import gmm_denoiser, get_sigmas_karras, sample_heun, Replay  # noqa: E402


def main():
    n, steps, threads, repeats = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    torch.set_num_threads(threads)
    torch.set_default_dtype(torch.float64)
    means = [[2 * math.cos(2 * math.pi * k / 8), 2 * math.sin(2 * math.pi * k / 8)] for k in range(8)]
    weights = [(1.0 + k) / 36.0 for k in range(8)]
    model = gmm_denoiser(means, [0.2] * 8, weights)
    sigmas = get_sigmas_karras(steps, 0.002, 80.0)
    x0 = torch.randn(n, 2, generator=torch.Generator().manual_seed(0)) * 80.0
    best = float('inf')
    for _ in range(repeats):
        start = time.perf_counter()
        x = sample_heun(model, x0.clone(), sigmas, Replay([]))
        best = min(best, time.perf_counter() - start)
    print(f'{best:.6f} {float(x.abs().mean()):.6f}')


if __name__ == '__main__':
    main()
