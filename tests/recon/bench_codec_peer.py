#!/usr/bin/env python3
"""PyTorch side of bench_codec: the learned codec's decoder (tests/recon/bench_codec.cpp) rebuilt
in torch from the same safetensors file, timed on the same latents; writes its points for the
parity check and prints one JSON object.

usage: bench_codec_peer.py THREADS CODEC.safetensors LATENTS.f32 ROWS OUT.f32 REPS
"""
import json
import struct
import sys
import time

import numpy as np
import torch


def read_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    n = struct.unpack("<Q", data[:8])[0]
    header = json.loads(data[8:8 + n])
    meta = header.pop("__metadata__", {})
    base = 8 + n
    tensors = {}
    for name, e in header.items():
        assert e["dtype"] == "F32", e["dtype"]
        a, b = e["data_offsets"]
        tensors[name] = torch.from_numpy(np.frombuffer(data[base + a:base + b], dtype="<f4").reshape(e["shape"]).copy())
    return tensors, meta


class Decoder(torch.nn.Module):
    def __init__(self, t, meta):
        super().__init__()
        layers = int(meta["decoder_hidden_layers"]) + 1
        self.linears = torch.nn.ModuleList()
        for i in range(layers):
            w = t[f"decoder.{i}.weight"]
            lin = torch.nn.Linear(w.shape[1], w.shape[0])
            lin.weight.data.copy_(w)
            lin.bias.data.copy_(t[f"decoder.{i}.bias"])
            self.linears.append(lin)
        self.skip = t["decoder.skip.weight"]
        self.scale = float(meta["offset_scale"])

    def forward(self, z):
        h = z
        for i, lin in enumerate(self.linears):
            h = lin(h)
            if i + 1 < len(self.linears):
                h = torch.nn.functional.silu(h)
        y = (h + z @ self.skip.t()) * self.scale
        pts = torch.cumsum(y.view(z.shape[0], -1, 3), dim=1)
        return torch.cat([torch.zeros(z.shape[0], 1, 3), pts], dim=1).view(z.shape[0], -1)


def main():
    threads, path, latents, rows, out, reps = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5], int(sys.argv[6])
    torch.set_num_threads(int(threads))
    t, meta = read_safetensors(path)
    dec = Decoder(t, meta).eval()
    z = torch.from_numpy(np.fromfile(latents, dtype="<f4").reshape(rows, -1).copy())
    with torch.no_grad():
        x = dec(z)
        times = []
        for _ in range(reps):
            t0 = time.perf_counter()
            x = dec(z)
            times.append(time.perf_counter() - t0)
    x.numpy().astype("<f4").tofile(out)
    print(json.dumps({"decode_seconds": min(times), "threads": torch.get_num_threads(), "torch": torch.__version__}))


if __name__ == "__main__":
    main()
