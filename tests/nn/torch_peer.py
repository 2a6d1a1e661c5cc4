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


# ----------------------------------------------------------------------------------------------
# Modulated SIREN (the Neural Strands decoder's structure, lucidrains' SirenNet + Modulator)

class SirenLayer(nn.Module):
    def __init__(self, dim_in, dim_out, w0, activate=True):
        super().__init__()
        self.weight = nn.Parameter(torch.zeros(dim_out, dim_in))
        self.bias = nn.Parameter(torch.zeros(dim_out))
        self.w0 = w0
        self.activate = activate

    def forward(self, x):
        y = F.linear(x, self.weight, self.bias)
        return torch.sin(self.w0 * y) if self.activate else y


class SirenNet(nn.Module):
    def __init__(self, dim_in, hidden, dim_out, layers, w0, w0_initial):
        super().__init__()
        self.layers = nn.ModuleList(
            [SirenLayer(dim_in if i == 0 else hidden, hidden, w0_initial if i == 0 else w0) for i in range(layers)])
        self.last_layer = SirenLayer(hidden, dim_out, w0, activate=False)

    def forward(self, x, mods):
        for layer, mod in zip(self.layers, mods):
            x = layer(x) * mod[:, None, :]
        return self.last_layer(x)


class Modulator(nn.Module):
    def __init__(self, latent, hidden, layers):
        super().__init__()
        self.layers = nn.ModuleList(
            [nn.Sequential(nn.Linear(latent if i == 0 else hidden + latent, hidden), nn.ReLU()) for i in range(layers)])

    def forward(self, z):
        x, out = z, []
        for layer in self.layers:
            x = layer(x)
            out.append(x)
            x = torch.cat((x, z), dim=-1)
        return out


class ModulatedSiren(nn.Module):
    def __init__(self, meta):
        super().__init__()
        hidden, layers = int(meta["hidden"]), int(meta["layers"])
        self.net = SirenNet(int(meta["in"]), hidden, int(meta["out"]), layers, float(meta["w0"]),
                            float(meta["w0_initial"]))
        self.modulator = Modulator(int(meta["latent"]), hidden, layers)
        self.register_buffer("grid", torch.linspace(-1, 1, int(meta["length"]))[:, None])

    def forward(self, z):
        coords = self.grid.expand(z.shape[0], -1, -1)
        return self.net(coords, self.modulator(z))


def case_siren(meta):
    model = nn.Module()
    model.wrapper = ModulatedSiren(meta)
    return model, lambda m, x: m.wrapper(x["z"]), [], False


# ----------------------------------------------------------------------------------------------
# The conditional U-Net of include/geomhair/nn/unet.hpp, in NCHW

def groups_for(c, wanted):
    g = max(1, wanted)
    while g > 1 and c % g:
        g -= 1
    return g


class ResBlock(nn.Module):
    def __init__(self, cin, cout, emb, cond, groups, film):
        super().__init__()
        self.norm1 = nn.GroupNorm(groups_for(cin, groups), cin)
        self.conv1 = nn.Conv2d(cin, cout, 3, padding=1)
        self.emb_proj = nn.Linear(emb, cout)
        self.norm2 = nn.GroupNorm(groups_for(cout, groups), cout)
        self.has_film = film and cond > 0
        if self.has_film:
            self.film = nn.Linear(cond, 2 * cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, padding=1)
        self.has_skip = cin != cout
        if self.has_skip:
            self.skip = nn.Conv2d(cin, cout, 1)
        self.cout = cout

    def forward(self, x, emb_act, cond):
        h = self.conv1(F.silu(self.norm1(x)))
        h = h + self.emb_proj(emb_act)[:, :, None, None]
        h = self.norm2(h)
        if self.has_film and cond is not None:
            f = self.film(cond)
            h = h + h * f[:, :self.cout, None, None] + f[:, self.cout:, None, None]
        h = self.conv2(F.silu(h))
        return (self.skip(x) if self.has_skip else x) + h


class CrossAttention(nn.Module):
    def __init__(self, dim, context_dim, heads):
        super().__init__()
        self.heads = heads
        self.to_q = nn.Linear(dim, dim, bias=False)
        self.to_k = nn.Linear(context_dim, dim, bias=False)
        self.to_v = nn.Linear(context_dim, dim, bias=False)
        self.to_out = nn.Sequential(nn.Linear(dim, dim))

    def forward(self, x, context=None):
        c = x if context is None else context
        q, k, v = self.to_q(x), self.to_k(c), self.to_v(c)
        n, lq, d = q.shape
        h = self.heads

        def split(t):
            return t.reshape(n, t.shape[1], h, d // h).permute(0, 2, 1, 3)

        w = torch.softmax(split(q) @ split(k).transpose(-1, -2) / math.sqrt(d // h), dim=-1)
        o = (w @ split(v)).permute(0, 2, 1, 3).reshape(n, lq, d)
        return self.to_out(o)


class AttnBlock(nn.Module):
    def __init__(self, c, cond, groups, heads, cross):
        super().__init__()
        self.norm = nn.GroupNorm(groups_for(c, groups), c)
        self.norm1 = nn.LayerNorm(c)
        self.attn1 = CrossAttention(c, c, heads)
        self.cross = cross and cond > 0
        if self.cross:
            self.norm2 = nn.LayerNorm(c)
            self.attn2 = CrossAttention(c, cond, heads)
        self.proj_out = nn.Linear(c, c)

    def forward(self, x, context):
        n, c, hh, ww = x.shape
        t = self.norm(x).permute(0, 2, 3, 1).reshape(n, hh * ww, c)
        t = t + self.attn1(self.norm1(t))
        if self.cross and context is not None:
            t = t + self.attn2(self.norm2(t), context)
        return x + self.proj_out(t).reshape(n, hh, ww, c).permute(0, 3, 1, 2)


class Level(nn.Module):
    pass


class UNet(nn.Module):
    def __init__(self, meta):
        super().__init__()
        chans = [int(c) for c in meta["channels"].split(",")]
        res_blocks = int(meta["res_blocks"])
        attn_levels = [int(a) for a in meta["attention_levels"].split(",") if a != ""]
        heads, groups, cond = int(meta["heads"]), int(meta["norm_groups"]), int(meta["cond_dim"])
        film, cross = meta["film"] == "1", meta["cross_attention"] == "1"
        emb = 4 * chans[0]
        self.chans, self.cond = chans, cond
        self.conv_in = nn.Conv2d(int(meta["in_channels"]), chans[0], 3, padding=1)
        self.time_embed = nn.Sequential(nn.Linear(chans[0], emb), nn.SiLU(), nn.Linear(emb, emb))
        skips, ch = [chans[0]], chans[0]
        self.down = nn.ModuleList()
        for l, c in enumerate(chans):
            lv = Level()
            lv.res = nn.ModuleList()
            lv.attn = nn.ModuleList()
            for i in range(res_blocks):
                lv.res.append(ResBlock(ch, c, emb, cond, groups, film))
                ch = c
                if l in attn_levels:
                    lv.attn.append(AttnBlock(ch, cond, groups, heads, cross))
                skips.append(ch)
            if l + 1 < len(chans):
                lv.downsample = nn.Conv2d(ch, ch, 3, stride=2, padding=1)
                skips.append(ch)
            self.down.append(lv)
        self.mid = Level()
        self.mid.res1 = ResBlock(ch, ch, emb, cond, groups, film)
        self.mid.attn = AttnBlock(ch, cond, groups, heads, cross)
        self.mid.res2 = ResBlock(ch, ch, emb, cond, groups, film)
        ups = [None] * len(chans)
        for l in reversed(range(len(chans))):
            lv = Level()
            lv.res = nn.ModuleList()
            lv.attn = nn.ModuleList()
            for i in range(res_blocks + 1):
                sk = skips.pop()
                lv.res.append(ResBlock(ch + sk, chans[l], emb, cond, groups, film))
                ch = chans[l]
                if l in attn_levels:
                    lv.attn.append(AttnBlock(ch, cond, groups, heads, cross))
            if l > 0:
                lv.upsample = nn.Conv2d(ch, ch, 3, padding=1)
            ups[l] = lv
        self.up = nn.ModuleList(ups)
        self.norm_out = nn.GroupNorm(groups_for(ch, groups), ch)
        self.conv_out = nn.Conv2d(ch, int(meta["out_channels"]), 3, padding=1)

    def forward(self, x, noise, cond):
        half = self.chans[0] // 2
        freqs = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float32) / half)
        args = noise[:, None] * freqs[None]
        temb = torch.cat([torch.cos(args), torch.sin(args)], dim=-1)
        emb_act = F.silu(self.time_embed(temb))
        context = None
        if cond is not None:
            if cond.dim() == 3:
                context, cond = cond, cond.mean(1)
            else:
                context = cond[:, None, :]
        hs = []
        h = self.conv_in(x)
        hs.append(h)
        for lv in self.down:
            for i, rb in enumerate(lv.res):
                h = rb(h, emb_act, cond)
                if len(lv.attn):
                    h = lv.attn[i](h, context)
                hs.append(h)
            if hasattr(lv, "downsample"):
                h = lv.downsample(h)
                hs.append(h)
        h = self.mid.res1(h, emb_act, cond)
        h = self.mid.attn(h, context)
        h = self.mid.res2(h, emb_act, cond)
        for l in reversed(range(len(self.chans))):
            lv = self.up[l]
            for i, rb in enumerate(lv.res):
                h = rb(torch.cat([h, hs.pop()], dim=1), emb_act, cond)
                if len(lv.attn):
                    h = lv.attn[i](h, context)
            if hasattr(lv, "upsample"):
                h = lv.upsample(F.interpolate(h, scale_factor=2, mode="nearest"))
        return self.conv_out(F.silu(self.norm_out(h)))


def case_unet(meta):
    model = nn.Module()
    model.unet = UNet(meta)
    return model, lambda m, x: m.unet(x["x"], x["noise"], x.get("cond")), ["x"], True


# ----------------------------------------------------------------------------------------------
# TEED (the TED network of xavysp/TEED, same module tree and parameter names)

def smish(x):
    return x * torch.tanh(torch.log(1 + torch.sigmoid(x)))


class DoubleConv(nn.Module):
    def __init__(self, cin, mid, cout, stride=1, use_act=True):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, mid, 3, padding=1, stride=stride)
        self.conv2 = nn.Conv2d(mid, cout, 3, padding=1)
        self.use_act = use_act

    def forward(self, x):
        x = self.conv2(smish(self.conv1(x)))
        return smish(x) if self.use_act else x


class DenseLayer(nn.Module):
    def __init__(self, cin, cout):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, padding=2)
        self.conv2 = nn.Conv2d(cout, cout, 3)

    def forward(self, x1, x2):
        return 0.5 * (self.conv2(smish(self.conv1(smish(x1)))) + x2)


class SmishModule(nn.Module):
    def forward(self, x):
        return smish(x)


class UpBlock(nn.Module):
    def __init__(self, cin, up_scale):
        super().__init__()
        pads = [0, 0, 1, 3, 7]
        layers = []
        for i in range(up_scale):
            cout = 1 if i == up_scale - 1 else 16
            layers += [nn.Conv2d(cin, cout, 1), SmishModule(),
                       nn.ConvTranspose2d(cout, cout, 2 ** up_scale, stride=2, padding=pads[up_scale])]
            cin = cout
        self.features = nn.Sequential(*layers)

    def forward(self, x):
        return self.features(x)


class Fusion(nn.Module):
    def __init__(self):
        super().__init__()
        self.DWconv1 = nn.Conv2d(3, 24, 3, padding=1, groups=3)
        self.DWconv2 = nn.Conv2d(24, 24, 3, padding=1, groups=24)

    def forward(self, x):
        a = self.DWconv1(smish(x))
        return smish((self.DWconv2(a) + a).sum(1, keepdim=True))


class Single(nn.Module):
    def __init__(self, cin, cout, stride):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, 1, stride=stride)

    def forward(self, x):
        return self.conv(x)


class Dense(nn.Module):
    def __init__(self):
        super().__init__()
        self.denselayer1 = DenseLayer(32, 48)


class TEED(nn.Module):
    def __init__(self):
        super().__init__()
        self.block_1 = DoubleConv(3, 16, 16, stride=2)
        self.block_2 = DoubleConv(16, 32, 32, use_act=False)
        self.dblock_3 = Dense()
        self.side_1 = Single(16, 32, 2)
        self.pre_dense_3 = Single(32, 48, 1)
        self.up_block_1 = UpBlock(16, 1)
        self.up_block_2 = UpBlock(32, 1)
        self.up_block_3 = UpBlock(48, 2)
        self.block_cat = Fusion()

    def forward(self, x):
        b1 = self.block_1(x)
        side = self.side_1(b1)
        b2 = self.block_2(b1)
        down = F.max_pool2d(b2, 3, 2, 1)
        b3 = self.dblock_3.denselayer1(down + side, self.pre_dense_3(down))
        outs = [self.up_block_1(b1), self.up_block_2(b2), self.up_block_3(b3)]
        outs.append(self.block_cat(torch.cat(outs, dim=1)))
        return torch.cat(outs, dim=1)


def case_teed(meta):
    model = nn.Module()
    model.teed = TEED()
    return model, lambda m, x: m.teed(x["x"]), ["x"], True


CASES = {"mlp": case_mlp, "siren": case_siren, "unet": case_unet, "teed": case_teed}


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
