#!/usr/bin/python3
"""Trains robodance's beat network and writes data/beat_tcn.rdnn.

Input: a folder of renders (train/render_midi.py: DIR/{train,valid}/NAME.wav
with NAME.beats and NAME.downbeats) whose features robodance_features has
written as NAME.feat beside them. The network is the one
src/beat/learned/network.cpp runs: a 1-D convolution over the log-filtered
spectrogram, residual blocks of dilated convolutions (ELU, 1x1 mixing), and
a 1x1 head giving beat and downbeat logits per frame (Böck & Davies 2020's
TCN, made small). Targets are widened to the neighbouring frames with 0.5,
as theirs.

Debian's python3-torch (1.13, CPU) is all it needs; fixed seeds.
"""
import argparse
import glob
import json
import math
import os
import struct
import sys
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

# Must equal SpectrogramConfig's defaults (the loader checks the bands).
FEATURES = dict(sample_rate=44100, frame=2048, hop=441, min_freq_hz=30.0, max_freq_hz=17000.0,
                bands_per_octave=12, log_gain=1000.0)
FPS = FEATURES["sample_rate"] / FEATURES["hop"]
FRAME_OFFSET_S = (FEATURES["hop"] - FEATURES["frame"] / 2) / FEATURES["sample_rate"]


def read_feat(path):
    with open(path, "rb") as f:
        frames, bands = struct.unpack("<ii", f.read(8))
        x = np.frombuffer(f.read(), dtype="<f4").reshape(frames, bands)
    return x


def read_times(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return np.array([float(l.split()[0]) for l in f if l.strip()], dtype=np.float64)


def target(times, frames):
    y = np.zeros(frames, dtype=np.float32)
    if times is None:
        return y, False
    k = np.rint((times - FRAME_OFFSET_S) * FPS).astype(np.int64)
    k = k[(k >= 0) & (k < frames)]
    for d in (-1, 1):
        kk = k + d
        kk = kk[(kk >= 0) & (kk < frames)]
        y[kk] = np.maximum(y[kk], 0.5)
    y[k] = 1.0
    return y, True


def load_split(folder):
    items = []
    for feat in sorted(glob.glob(os.path.join(folder, "*.feat"))):
        base = feat[:-5]
        x = read_feat(feat)
        beats = read_times(base + ".beats")
        if beats is None or len(beats) < 4:
            continue
        yb, _ = target(beats, len(x))
        yd, has_down = target(read_times(base + ".downbeats"), len(x))
        items.append((os.path.basename(base), x, yb, yd, has_down))
    return items


class Block(nn.Module):
    def __init__(self, c, k, d):
        super().__init__()
        self.d, self.k = d, k
        self.dil = nn.Conv1d(c, c, k, dilation=d)
        self.mix = nn.Conv1d(c, c, 1)


class TCN(nn.Module):
    def __init__(self, bands, channels, kernel, input_kernel, dilations, causal, dropout):
        super().__init__()
        self.causal, self.kernel, self.input_kernel = causal, kernel, input_kernel
        self.conv0 = nn.Conv1d(bands, channels, input_kernel)
        self.blocks = nn.ModuleList([Block(channels, kernel, d) for d in dilations])
        self.head = nn.Conv1d(channels, 2, 1)
        self.drop = nn.Dropout(dropout)

    def pad(self, x, k, d):
        # Zeros outside the signal, as the C++ inference assumes.
        total = (k - 1) * d
        return F.pad(x, (total, 0) if self.causal else (total // 2, total // 2))

    def forward(self, x):  # x: [N, bands, T], normalised
        h = F.elu(self.conv0(self.pad(x, self.input_kernel, 1)))
        for b in self.blocks:
            y = self.drop(F.elu(b.dil(self.pad(h, b.k, b.d))))
            h = h + b.mix(y)
        return self.head(h)  # logits [N, 2, T]


def export(model, mean, std, args, path, description):
    tensors = [("input_mean", mean.astype(np.float32)), ("input_std", std.astype(np.float32)),
               ("conv0.weight", model.conv0.weight), ("conv0.bias", model.conv0.bias)]
    for i, b in enumerate(model.blocks):
        tensors += [(f"blocks.{i}.dil.weight", b.dil.weight), (f"blocks.{i}.dil.bias", b.dil.bias),
                    (f"blocks.{i}.mix.weight", b.mix.weight), (f"blocks.{i}.mix.bias", b.mix.bias)]
    tensors += [("head.weight", model.head.weight), ("head.bias", model.head.bias)]
    arrays = [(n, t.detach().cpu().numpy() if torch.is_tensor(t) else t) for n, t in tensors]
    header = dict(arch="tcn", causal=bool(args.causal), bands=int(mean.shape[0]), channels=args.channels,
                  kernel=args.kernel, input_kernel=args.input_kernel, dilations=args.dilations,
                  outputs=["beat", "downbeat"], features=FEATURES,
                  tensors=[[n, list(a.shape)] for n, a in arrays], description=description)
    hj = json.dumps(header, separators=(",", ":")).encode()
    blob = b"RDBEATNN" + struct.pack("<II", 1, len(hj)) + hj
    blob += b"".join(np.ascontiguousarray(a, dtype="<f4").tobytes() for _, a in arrays)
    h = 1469598103934665603
    for byte in blob:
        h = ((h ^ byte) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    blob += struct.pack("<Q", h)
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(blob)
    os.replace(tmp, path)


def batches(items, seg, batch, rng):
    """Random segments, each file weighted by its length."""
    lengths = np.array([len(it[1]) for it in items], dtype=np.float64)
    p = lengths / lengths.sum()
    n = int(lengths.sum() // seg // batch) + 1
    for _ in range(n):
        xs, ybs, yds, ms = [], [], [], []
        for i in rng.choice(len(items), size=batch, p=p):
            _, x, yb, yd, has_down = items[i]
            T = len(x)
            s = int(rng.integers(0, max(1, T - seg + 1)))
            e = min(T, s + seg)
            pad = seg - (e - s)
            xs.append(np.pad(x[s:e], ((0, pad), (0, 0))))
            ybs.append(np.pad(yb[s:e], (0, pad)))
            yds.append(np.pad(yd[s:e], (0, pad)))
            m = np.zeros(seg, dtype=np.float32)
            m[: e - s] = 1.0
            ms.append(np.stack([m, m * has_down]))
        yield (np.stack(xs), np.stack(ybs), np.stack(yds), np.stack(ms))


def loss_of(model, x, yb, yd, m, mean_t, std_t):
    x = (torch.from_numpy(x) - mean_t) / std_t
    logits = model(x.transpose(1, 2))
    y = torch.stack([torch.from_numpy(yb), torch.from_numpy(yd)], 1)
    m = torch.from_numpy(m)
    l = F.binary_cross_entropy_with_logits(logits, y, reduction="none") * m
    return l.sum() / m.sum().clamp(min=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="render folder with train/ and valid/")
    ap.add_argument("--out", required=True, help="the .rdnn file to write")
    ap.add_argument("--channels", type=int, default=32)
    ap.add_argument("--kernel", type=int, default=3)
    ap.add_argument("--input-kernel", type=int, default=3)
    ap.add_argument("--layers", type=int, default=10)
    ap.add_argument("--causal", action="store_true")
    ap.add_argument("--dropout", type=float, default=0.2)
    ap.add_argument("--segment", type=int, default=3000, help="frames per training segment")
    ap.add_argument("--batch", type=int, default=4)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--epochs", type=int, default=40)
    ap.add_argument("--minutes", type=float, default=38, help="stop after this much training time")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1, help="torch threads (the two networks train side by side)")
    args = ap.parse_args()
    args.dilations = [2 ** i for i in range(args.layers)]
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)

    train = load_split(os.path.join(args.data, "train"))
    valid = load_split(os.path.join(args.data, "valid"))
    if not train or not valid:
        sys.exit(f"train_beat_model: no features in {args.data}/train or valid (run robodance_features)")
    allx = np.concatenate([it[1] for it in train])
    mean, std = allx.mean(0), allx.std(0) + 1e-3
    del allx
    hours = lambda items: sum(len(it[1]) for it in items) / FPS / 3600
    print(f"train: {len(train)} files, {hours(train):.2f} h; valid: {len(valid)} files, {hours(valid):.2f} h; "
          f"bands {len(mean)}", flush=True)
    mean_t, std_t = torch.from_numpy(mean.astype(np.float32)), torch.from_numpy(std.astype(np.float32))

    model = TCN(len(mean), args.channels, args.kernel, args.input_kernel, args.dilations, args.causal, args.dropout)
    params = sum(p.numel() for p in model.parameters())
    print(f"model: {params} parameters, causal={args.causal}", flush=True)
    opt = torch.optim.Adam(model.parameters(), lr=args.lr)
    sched = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, factor=0.5, patience=2)
    vrng = np.random.default_rng(12345)
    vbatches = list(batches(valid, args.segment * 2, 4, vrng))[:40]
    best, start = math.inf, time.time()
    for epoch in range(args.epochs):
        model.train()
        tl, tn = 0.0, 0
        for x, yb, yd, m in batches(train, args.segment, args.batch, rng):
            opt.zero_grad()
            l = loss_of(model, x, yb, yd, m, mean_t, std_t)
            l.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 5.0)
            opt.step()
            tl, tn = tl + l.item(), tn + 1
            if (time.time() - start) / 60 > args.minutes:
                break
        model.eval()
        with torch.no_grad():
            vl = np.mean([loss_of(model, *b, mean_t, std_t).item() for b in vbatches])
        sched.step(vl)
        mins = (time.time() - start) / 60
        print(f"epoch {epoch}: train {tl / max(tn, 1):.4f} valid {vl:.4f} lr {opt.param_groups[0]['lr']:.1e} "
              f"{mins:.1f} min", flush=True)
        if vl < best:
            best = vl
            export(model, mean, std, args, args.out,
                   f"robodance beat TCN, {params} parameters, causal={args.causal}, trained {mins:.0f} min on "
                   f"{hours(train):.1f} h of rendered MIDI (train/render_midi.py, seed {args.seed}); "
                   f"valid loss {vl:.4f} at epoch {epoch}")
        if mins > args.minutes:
            break
    print(f"best valid loss {best:.4f}; wrote {args.out}", flush=True)


if __name__ == "__main__":
    main()
