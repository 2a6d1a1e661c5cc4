#!/usr/bin/env python3
"""PyTorch peer of geomhair's nn parity tests (tests/nn/torch_parity.cpp).

usage: torch_peer.py CASE IN.safetensors OUT.safetensors [CASE IN OUT ...]

IN holds the model parameters under their state_dict names, the inputs as "input.<name>"
(geomhair layout: images channel-last [N, H, W, C]), "seed" (d objective / d output) and the
case's settings as string metadata. The peer builds the same network with torch.nn, loads the
parameters, runs forward and backward (objective = sum(output * seed)) and writes OUT with
"output", "grad.input.<name>" and "grad.<parameter>" in geomhair's layout.
Safetensors is read and written here with numpy (the safetensors package is not needed).
"""
import json
import math
import struct
import sys

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F


def read_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n])
    base = 8 + n
    meta = header.pop("__metadata__", {})
    out = {}
    for name, e in header.items():
        b, end = e["data_offsets"]
        dt = {"F32": np.float32, "F16": np.float16, "F64": np.float64}[e["dtype"]]
        arr = np.frombuffer(data[base + b:base + end], dtype=dt).astype(np.float32).reshape(e["shape"])
        out[name] = torch.from_numpy(arr.copy())
    return out, meta


def write_safetensors(path, tensors):
    header = {}
    blobs = []
    offset = 0
    for name, t in tensors.items():
        a = np.ascontiguousarray(t.detach().cpu().numpy().astype(np.float32))
        b = a.tobytes()
        header[name] = {"dtype": "F32", "shape": list(a.shape), "data_offsets": [offset, offset + len(b)]}
        blobs.append(b)
        offset += len(b)
    text = json.dumps(header).encode()
    text += b" " * ((8 - len(text) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)))
        f.write(text)
        for b in blobs:
            f.write(b)


def to_nchw(t):
    return t.permute(0, 3, 1, 2).contiguous()


def to_nhwc(t):
    return t.permute(0, 2, 3, 1).contiguous()


ACT = {"relu": nn.ReLU, "silu": nn.SiLU, "tanh": nn.Tanh, "gelu": nn.GELU, "sigmoid": nn.Sigmoid}


class Smish(nn.Module):
    def forward(self, x):
        return x * torch.tanh(torch.log(1 + torch.sigmoid(x)))


# ----------------------------------------------------------------------------------------------
# Cases: each returns (module, forward(inputs) -> output, image_inputs, image_output)

def case_mlp(meta):
    sizes = [int(s) for s in meta["sizes"].split(",")]
    act = ACT[meta["activation"]]
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i + 2 < len(sizes):
            layers.append(act())
    model = nn.Module()
    model.net = nn.Sequential(*layers)
    return model, lambda m, x: m.net(x["x"]), [], False


CASES = {"mlp": case_mlp}


def run_case(name, inp, out):
    tensors, meta = read_safetensors(inp)
    torch.manual_seed(0)
    model, fwd, image_inputs, image_output = CASES[name](meta)
    model = model.double() if meta.get("double") == "1" else model
    state = {k: v for k, v in tensors.items() if not k.startswith("input.") and k != "seed"}
    missing, unexpected = model.load_state_dict(state, strict=True)
    inputs = {}
    for k, v in tensors.items():
        if k.startswith("input."):
            key = k[len("input."):]
            t = to_nchw(v) if key in image_inputs else v
            inputs[key] = t.clone().requires_grad_(True)
    y = fwd(model, inputs)
    seed = tensors["seed"]
    if image_output:
        seed = to_nchw(seed)
    (y * seed).sum().backward()
    result = {"output": to_nhwc(y) if image_output else y}
    for key, t in inputs.items():
        if t.grad is not None:
            result["grad.input." + key] = to_nhwc(t.grad) if key in image_inputs else t.grad
    for pname, p in model.named_parameters():
        if p.grad is not None:
            result["grad." + pname] = p.grad
    write_safetensors(out, result)


def train_mlp(inp, out):
    """Adam on an MLP regression: the loss after each step (the trajectory to match)."""
    tensors, meta = read_safetensors(inp)
    model, _, _, _ = case_mlp(meta)
    state = {k: v for k, v in tensors.items() if not k.startswith("input.") and k != "seed"}
    model.load_state_dict(state, strict=True)
    opt = torch.optim.Adam(model.parameters(), lr=float(meta["lr"]))
    x, y = tensors["input.x"], tensors["input.y"]
    losses = []
    for _ in range(int(meta["steps"])):
        opt.zero_grad()
        loss = F.mse_loss(model.net(x), y)
        loss.backward()
        opt.step()
        losses.append(loss.item())
    result = {"losses": torch.tensor(losses)}
    for pname, p in model.named_parameters():
        result["final." + pname] = p.detach()
    write_safetensors(out, result)


if __name__ == "__main__":
    torch.set_num_threads(1)
    args = sys.argv[1:]
    for i in range(0, len(args), 3):
        if args[i] == "train_mlp":
            train_mlp(args[i + 1], args[i + 2])
        else:
            run_case(args[i], args[i + 1], args[i + 2])
