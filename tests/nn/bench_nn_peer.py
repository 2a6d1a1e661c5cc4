#!/usr/bin/env python3
"""PyTorch side of bench_nn: times the same networks as tests/nn/bench_nn.cpp (built from the
parity peer's module definitions) and prints one JSON object.

usage: bench_nn_peer.py THREADS UNET_BATCH UNET_SIZE UNET_IN CH0 CH1 COND TEED_SIZE REPS
"""
import json
import os
import statistics
import sys
import time

import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import torch_peer  # noqa: E402


def status_kb(key):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return 0


def reset_peak():
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        pass


def timed(fn, reps):
    for _ in range(2):
        fn()
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def loaded_blas():
    """The BLAS library mapped into this process (Debian's torch is built against the generic libblas.so.3
    interface; which library serves it is the system's alternative: OpenBLAS once libopenblas0-pthread is in)."""
    with open("/proc/self/maps") as f:
        names = {line.split()[-1] for line in f if "blas" in line.lower() and "/" in line}
    names = sorted(os.path.realpath(n) for n in names)
    return ",".join(names) if names else "none"


def main():
    threads, batch, size, cin, ch0, ch1, cond, teed_size, reps = [int(a) for a in sys.argv[1:10]]
    # One workload per process (the bench runs this script once for each): memory a finished
    # workload leaves in the allocator's heap would otherwise hide part of the next one's peak.
    workload = sys.argv[10] if len(sys.argv) > 10 else "both"
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    out = {"threads": torch.get_num_threads()}
    torch.ones(64, 64) @ torch.ones(64, 64)  # loads the BLAS behind Debian's libblas.so.3 alternative
    out["blas"] = loaded_blas()
    if workload in ("both", "unet"):
        run_unet(out, batch, size, cin, ch0, ch1, cond, reps)
    if workload in ("both", "teed"):
        run_teed(out, teed_size, reps)
    out["process_peak_mb"] = status_kb("VmHWM") / 1024.0
    print(json.dumps(out))


def run_unet(out, batch, size, cin, ch0, ch1, cond, reps):
    meta = {"in_channels": str(cin), "out_channels": str(cin), "channels": f"{ch0},{ch1}", "res_blocks": "2",
            "attention_levels": "1", "heads": "4", "norm_groups": "32", "cond_dim": str(cond), "film": "1",
            "cross_attention": "1"}
    net = torch_peer.UNet(meta)
    x = torch.randn(batch, cin, size, size)
    noise = torch.rand(batch)
    c = torch.randn(batch, cond) if cond > 0 else None
    target = torch.randn(batch, cin, size, size)

    def step():
        net.zero_grad(set_to_none=False)
        loss = F.mse_loss(net(x, noise, c), target)
        loss.backward()

    reset_peak()
    base = status_kb("VmRSS")
    out["unet_seconds"] = timed(step, reps)
    out["unet_peak_mb"] = (status_kb("VmHWM") - base) / 1024.0
    out["unet_parameters"] = sum(p.numel() for p in net.parameters())


def run_teed(out, teed_size, reps):
    model = torch_peer.TEED().eval()
    img = torch.randn(1, 3, teed_size, teed_size) * 50

    def infer():
        with torch.no_grad():
            model(img)

    reset_peak()
    base = status_kb("VmRSS")
    out["teed_seconds"] = timed(infer, reps)
    out["teed_peak_mb"] = (status_kb("VmHWM") - base) / 1024.0
    out["teed_parameters"] = sum(p.numel() for p in model.parameters())


if __name__ == "__main__":
    main()
