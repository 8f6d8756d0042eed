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

With --tempo, a third head (theirs too) reads the tempo of a whole segment:
a 1x1 convolution with ELU, averaged over the segment's frames, then a dense
layer over one class per beat period in frames (TEMPO_INTERVALS, the beat
DBN's tempo states). Its target is the segment's median beat interval,
widened to the neighbouring classes; the library uses its answer, over a
window as long as a training segment, as the DBN's tempo prior. --init FILE
--freeze trains only that head on an existing network's frozen weights.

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

from join_networks import MAGIC, fnv1a  # train/, beside this script
import torch.nn as nn
import torch.nn.functional as F

# Must equal SpectrogramConfig's defaults (the loader checks the bands).
FEATURES = dict(sample_rate=44100, frame=2048, hop=441, min_freq_hz=30.0, max_freq_hz=17000.0,
                bands_per_octave=12, log_gain=1000.0)
FPS = FEATURES["sample_rate"] / FEATURES["hop"]
FRAME_OFFSET_S = (FEATURES["hop"] - FEATURES["frame"] / 2) / FEATURES["sample_rate"]
# Beat periods [frames] of the tempo classes: BeatDbnConfig's 55-215 BPM.
TEMPO_INTERVALS = (round(60 * FPS / 215), round(60 * FPS / 55))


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
        items.append((os.path.basename(base), x, yb, yd, has_down, (beats - FRAME_OFFSET_S) * FPS))
    return items


def offbeat_frames(beat_frames, frames):
    """The frames within one of each midpoint between two beats: where a
    pulse at twice the tempo (eighth notes) would put a beat."""
    mid = np.rint(0.5 * (beat_frames[:-1] + beat_frames[1:])).astype(np.int64)
    k = np.concatenate([mid - 1, mid, mid + 1])
    return k[(k >= 0) & (k < frames)]


class Block(nn.Module):
    def __init__(self, c, k, d):
        super().__init__()
        self.d, self.k = d, k
        self.dil = nn.Conv1d(c, c, k, dilation=d)
        self.mix = nn.Conv1d(c, c, 1)


class TCN(nn.Module):
    def __init__(self, bands, channels, kernel, input_kernel, dilations, causal, dropout, tempo_hidden=0):
        super().__init__()
        self.causal, self.kernel, self.input_kernel = causal, kernel, input_kernel
        self.conv0 = nn.Conv1d(bands, channels, input_kernel)
        self.blocks = nn.ModuleList([Block(channels, kernel, d) for d in dilations])
        self.head = nn.Conv1d(channels, 2, 1)
        self.drop = nn.Dropout(dropout)
        self.tempo_hidden = tempo_hidden
        if tempo_hidden:
            self.tempo_conv = nn.Conv1d(channels, tempo_hidden, 1)
            self.tempo_out = nn.Linear(tempo_hidden, TEMPO_INTERVALS[1] - TEMPO_INTERVALS[0] + 1)

    def pad(self, x, k, d):
        # Zeros outside the signal, as the C++ inference assumes.
        total = (k - 1) * d
        return F.pad(x, (total, 0) if self.causal else (total // 2, total // 2))

    def forward(self, x, m=None):  # x: [N, bands, T], normalised; m: [N, T] frames that are audio
        h = F.elu(self.conv0(self.pad(x, self.input_kernel, 1)))
        for b in self.blocks:
            y = self.drop(F.elu(b.dil(self.pad(h, b.k, b.d))))
            h = h + b.mix(y)
        if not self.tempo_hidden:
            return self.head(h), None  # logits [N, 2, T]
        u = F.elu(self.tempo_conv(h))
        if m is None:
            m = torch.ones(u.shape[0], u.shape[2])
        pooled = (u * m[:, None, :]).sum(2) / m.sum(1, keepdim=True).clamp(min=1)
        return self.head(h), self.tempo_out(pooled)  # and tempo logits [N, classes]


def export(model, mean, std, args, path, description):
    tensors = [("input_mean", mean.astype(np.float32)), ("input_std", std.astype(np.float32)),
               ("conv0.weight", model.conv0.weight), ("conv0.bias", model.conv0.bias)]
    for i, b in enumerate(model.blocks):
        tensors += [(f"blocks.{i}.dil.weight", b.dil.weight), (f"blocks.{i}.dil.bias", b.dil.bias),
                    (f"blocks.{i}.mix.weight", b.mix.weight), (f"blocks.{i}.mix.bias", b.mix.bias)]
    tensors += [("head.weight", model.head.weight), ("head.bias", model.head.bias)]
    outputs = ["beat", "downbeat"]
    extra = {}
    if model.tempo_hidden:
        tensors += [("tempo.conv.weight", model.tempo_conv.weight), ("tempo.conv.bias", model.tempo_conv.bias),
                    ("tempo.out.weight", model.tempo_out.weight), ("tempo.out.bias", model.tempo_out.bias)]
        outputs.append("tempo")
        extra = dict(tempo_hidden=model.tempo_hidden, tempo_intervals=list(TEMPO_INTERVALS),
                     tempo_window=args.segment)
    arrays = [(n, t.detach().cpu().numpy() if torch.is_tensor(t) else t) for n, t in tensors]
    header = dict(arch="tcn", causal=bool(args.causal), bands=int(mean.shape[0]), channels=args.channels,
                  kernel=args.kernel, input_kernel=args.input_kernel, dilations=args.dilations,
                  outputs=outputs, features=FEATURES, **extra,
                  tensors=[[n, list(a.shape)] for n, a in arrays], description=description)
    hj = json.dumps(header, separators=(",", ":")).encode()
    blob = MAGIC + struct.pack("<II", 1, len(hj)) + hj
    blob += b"".join(np.ascontiguousarray(a, dtype="<f4").tobytes() for _, a in arrays)
    blob += struct.pack("<Q", fnv1a(blob))
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(blob)
    os.replace(tmp, path)


def load_rdnn(model, path):
    """Copies an .rdnn file's TCN weights into model; returns (mean, std)."""
    with open(path, "rb") as f:
        blob = f.read()
    if blob[:8] != MAGIC:
        sys.exit(f"train_beat_model: {path}: not a beat network file")
    n = struct.unpack("<I", blob[12:16])[0]
    header = json.loads(blob[16:16 + n])
    pos, arrays = 16 + n, {}
    for name, shape in header["tensors"]:
        count = int(np.prod(shape)) if shape else 1
        arrays[name] = np.frombuffer(blob, dtype="<f4", count=count, offset=pos).reshape(shape).copy()
        pos += count * 4
    state = model.state_dict()
    for name, a in arrays.items():
        # The file's names are the module's, but for the tempo head's dots.
        key = name.replace("tempo.conv", "tempo_conv").replace("tempo.out", "tempo_out")
        if key not in state:
            continue  # input_mean, input_std; a tempo head the model lacks
        state[key].copy_(torch.from_numpy(a).reshape(state[key].shape))
    model.load_state_dict(state)
    return arrays["input_mean"].astype(np.float32), arrays["input_std"].astype(np.float32)


def batches(items, seg, batch, rng, offbeat_weight=1.0):
    """Random segments, each file weighted by its length. The mask's beat
    row is offbeat_weight at the off-beats, 1 elsewhere in the audio."""
    lengths = np.array([len(it[1]) for it in items], dtype=np.float64)
    p = lengths / lengths.sum()
    n = int(lengths.sum() // seg // batch) + 1
    for _ in range(n):
        xs, ybs, yds, ms, yts = [], [], [], [], []
        for i in rng.choice(len(items), size=batch, p=p):
            _, x, yb, yd, has_down, beat_frames = items[i]
            T = len(x)
            s = int(rng.integers(0, max(1, T - seg + 1)))
            e = min(T, s + seg)
            pad = seg - (e - s)
            xs.append(np.pad(x[s:e], ((0, pad), (0, 0))))
            ybs.append(np.pad(yb[s:e], (0, pad)))
            yds.append(np.pad(yd[s:e], (0, pad)))
            m = np.zeros(seg, dtype=np.float32)
            m[: e - s] = 1.0
            wb = m.copy()
            if offbeat_weight != 1.0:
                k = offbeat_frames(beat_frames, T) - s
                wb[k[(k >= 0) & (k < e - s)]] = offbeat_weight
            ms.append(np.stack([wb, m * has_down]))
            yts.append(tempo_target(beat_frames, s, e))
        yield (np.stack(xs), np.stack(ybs), np.stack(yds), np.stack(ms), np.stack(yts))


def tempo_target(beat_frames, s, e):
    """The segment's median beat interval as a distribution over the tempo
    classes (1, 0.5, 0.25 on the class and its neighbours); all zeros (no
    tempo loss) with fewer than 4 beats or a period outside the classes."""
    lo, hi = TEMPO_INTERVALS
    y = np.zeros(hi - lo + 1, dtype=np.float32)
    b = beat_frames[(beat_frames >= s) & (beat_frames < e)]
    if len(b) < 4:
        return y
    k = int(round(float(np.median(np.diff(b))))) - lo
    if k < 0 or k > hi - lo:
        return y
    for d, v in ((0, 1.0), (-1, 0.5), (1, 0.5), (-2, 0.25), (2, 0.25)):
        if 0 <= k + d <= hi - lo:
            y[k + d] = v
    return y / y.sum()


def loss_of(model, x, yb, yd, m, yt, mean_t, std_t, tempo_weight=0.0, stats=None):
    x = (torch.from_numpy(x) - mean_t) / std_t
    m = torch.from_numpy(m)
    logits, tempo = model(x.transpose(1, 2), (m[:, 0] > 0).float())
    y = torch.stack([torch.from_numpy(yb), torch.from_numpy(yd)], 1)
    l = F.binary_cross_entropy_with_logits(logits, y, reduction="none") * m
    loss = l.sum() / m.sum().clamp(min=1)
    if tempo is not None:
        yt = torch.from_numpy(yt)
        has = yt.sum(1) > 0
        ce = -(yt * F.log_softmax(tempo, 1)).sum(1)
        tl = (ce * has).sum() / has.sum().clamp(min=1)
        loss = loss + tempo_weight * tl
        if stats is not None:
            # Right when the top class is within 4 % of the target's period.
            lo = TEMPO_INTERVALS[0]
            got = tempo.argmax(1).float() + lo
            want = yt.argmax(1).float() + lo
            ok = ((got - want).abs() <= 0.04 * want) & has
            stats["tempo_ce"] = stats.get("tempo_ce", 0.0) + float(tl) * float(has.sum())
            stats["right"] = stats.get("right", 0) + int(ok.sum())
            stats["n"] = stats.get("n", 0) + int(has.sum())
    return loss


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
    ap.add_argument("--tempo", type=int, default=0, metavar="HIDDEN",
                    help="add the tempo head with this many hidden channels (0: none)")
    ap.add_argument("--tempo-weight", type=float, default=0.2, help="the tempo loss's weight against the beat loss")
    ap.add_argument("--offbeat-weight", type=float, default=1.0,
                    help="weight of the beat loss at the off-beats (midpoints between beats) against 1 elsewhere")
    ap.add_argument("--init", help="start from this .rdnn's weights")
    ap.add_argument("--freeze", action="store_true", help="with --init: train the tempo head only")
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

    model = TCN(len(mean), args.channels, args.kernel, args.input_kernel, args.dilations, args.causal, args.dropout,
                args.tempo)
    if args.init:
        mean, std = load_rdnn(model, args.init)
        mean_t, std_t = torch.from_numpy(mean), torch.from_numpy(std)
    trained = list(model.parameters())
    if args.freeze:
        if not (args.init and args.tempo):
            sys.exit("train_beat_model: --freeze needs --init and --tempo")
        trained = list(model.tempo_conv.parameters()) + list(model.tempo_out.parameters())
        for p_ in model.parameters():
            p_.requires_grad_(False)
        for p_ in trained:
            p_.requires_grad_(True)
    params = sum(p.numel() for p in model.parameters())
    print(f"model: {params} parameters ({sum(p.numel() for p in trained)} trained), causal={args.causal}", flush=True)
    opt = torch.optim.Adam(trained, lr=args.lr)
    sched = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, factor=0.5, patience=2)
    vrng = np.random.default_rng(12345)
    # Unweighted whatever --offbeat-weight is: the validation losses of runs
    # with and without it then measure the same thing.
    vbatches = list(batches(valid, args.segment * 2, 4, vrng))[:40]
    best, start = math.inf, time.time()
    for epoch in range(args.epochs):
        model.train()
        tl, tn = 0.0, 0
        if args.freeze:
            model.eval()  # the frozen part without dropout, as it runs in the library
        for x, yb, yd, m, yt in batches(train, args.segment, args.batch, rng, args.offbeat_weight):
            opt.zero_grad()
            l = loss_of(model, x, yb, yd, m, yt, mean_t, std_t, args.tempo_weight)
            l.backward()
            nn.utils.clip_grad_norm_(trained, 5.0)
            opt.step()
            tl, tn = tl + l.item(), tn + 1
            if (time.time() - start) / 60 > args.minutes:
                break
        model.eval()
        stats = {}
        with torch.no_grad():
            vl = np.mean([loss_of(model, *b, mean_t, std_t, args.tempo_weight, stats).item() for b in vbatches])
        sched.step(vl)
        mins = (time.time() - start) / 60
        tempo = (f" tempo ce {stats['tempo_ce'] / max(stats['n'], 1):.3f} acc {stats['right'] / max(stats['n'], 1):.3f}"
                 if stats else "")
        print(f"epoch {epoch}: train {tl / max(tn, 1):.4f} valid {vl:.4f}{tempo} lr {opt.param_groups[0]['lr']:.1e} "
              f"{mins:.1f} min", flush=True)
        if vl < best:
            best = vl
            export(model, mean, std, args, args.out,
                   f"robodance beat TCN, {params} parameters, causal={args.causal}, tempo head {args.tempo}"
                   f"{' (trained alone on ' + os.path.basename(args.init) + ')' if args.freeze else ''}, trained {mins:.0f} min on "
                   f"{hours(train):.1f} h of rendered MIDI (train/render_midi.py), training seed {args.seed}; "
                   f"valid loss {vl:.4f} at epoch {epoch}")
        if mins > args.minutes:
            break
    print(f"best valid loss {best:.4f}; wrote {args.out}", flush=True)


if __name__ == "__main__":
    main()
