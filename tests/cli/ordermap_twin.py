#!/usr/bin/python3
"""The order map computed again in numpy (docs/orders.md), independently of the C code,
from the angle-domain signals `gearbench resample` writes (the same chain): frames of W S
samples every round(W S (1 - overlap)) samples, periodic Hann, rfft, single-sided peak
amplitudes 2 |X| / sum(w) (line 0 and the Nyquist line |X| / sum(w)), each frame's speed
60 (W S - 1) / S / (t_last - t_first), speed bins of centre b step (b = round(rpm / step)),
the frames of a bin power averaged; the automatic step as documented. Compares with the
JSON of `gearbench ordermap` and prints the largest difference relative to each
channel's largest amplitude.
usage: ordermap_twin.py ANGLE.h5 MAP.json W ORDERS_MAX [OVERLAP] [STEP]"""
import json
import math
import sys

import h5py
import numpy as np


def nice_up(x):
    p = 10.0 ** math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * p >= x * (1 - 1e-12):
            return m * p
    return 10 * p


def twin(y, t, S, W, orders_max, overlap, step):
    N = W * S
    hop = max(1, int(math.floor(N * (1 - overlap) + 0.5)))
    nf = (len(y) - N) // hop + 1
    starts = np.arange(nf) * hop
    rpm = 60.0 * (N - 1) / S / (t[starts + N - 1] - t[starts])
    if step == 0:
        d = np.sort(np.abs(np.diff(rpm)))
        step = max((rpm.max() - rpm.min()) / 50.0, d[(len(d) - 1) // 2] if len(d) else 0.0)
        step = 1.0 if step < 1.0 else nice_up(step)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(N) / N)
    frames = y[starts[:, None] + np.arange(N)[None, :]] * w
    X = np.fft.rfft(frames, axis=1)
    L = int(math.floor(orders_max * W + 1e-9)) + 1
    a = np.abs(X[:, :L]) * (2.0 / w.sum())
    a[:, 0] *= 0.5
    if 2 * (L - 1) == N:
        a[:, L - 1] *= 0.5
    b = np.floor(rpm / step + 0.5).astype(np.int64)
    bins = np.unique(b)
    out = np.array([np.sqrt(np.mean(a[b == k] ** 2, axis=0)) for k in bins])
    return bins * step, out, step, np.array([np.sum(b == k) for k in bins])


def main():
    angle, mapjson, W, omax = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
    overlap = float(sys.argv[5]) if len(sys.argv) > 5 else 0.5
    step = float(sys.argv[6]) if len(sys.argv) > 6 else 0.0
    d = json.load(open(mapjson))
    f = h5py.File(angle, "r")
    ch = f["channels"]
    S = int(ch["time_at_angle_s"].attrs["sample_rate"])
    t = ch["time_at_angle_s"][()]
    worst = 0.0
    for name, c in d["channels"].items():
        rpm, amp, st, counts = twin(ch[name][()], t, S, W, omax, overlap, step)
        assert st == d["rpm_step"], (st, d["rpm_step"])
        assert np.array_equal(rpm, np.array(d["rpm"])), (rpm, d["rpm"])
        assert list(counts) == d["frames_per_bin"]
        mine = np.array(c["amplitude"])
        assert mine.shape == amp.shape, (mine.shape, amp.shape)
        worst = max(worst, float(np.max(np.abs(mine - amp)) / np.max(amp)))
    print("%.3g" % worst)


if __name__ == "__main__":
    main()
