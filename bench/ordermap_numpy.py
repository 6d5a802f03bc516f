#!/usr/bin/python3
"""`gearbench ordermap` in numpy/scipy (docs/orders.md), the twin of bench_ordermap and of
tests/cli/test_ordermap.sh: read the gearbench-recording HDF5 with h5py (the tach and the
ppr-0 channels), tach edges by threshold crossing at the mid level with linear
interpolation, scipy CubicSpline (not-a-knot) for theta(t) through the edges, its
inverse at the uniform angle grid by Newton steps on the spline, CubicSpline resampling
of every channel at the grid's times, then the map: frames of W S samples every
round(W S (1 - overlap)), periodic Hann, rfft, single-sided peak amplitudes 2|X|/sum(w)
(line 0: |X|/sum(w)), each frame's speed 60 W / (the time its W revolutions take),
speed bins of centre b step (b = round(rpm / step)), power averaged per bin; the
automatic step as documented. No anti-alias filter (the C chain removes the orders above
S/2 exactly; the test signals hold none). Vectorised throughout.
usage: ordermap_numpy.py FILE.h5 TACH [ORDERS_MAX] [RESOLUTION] [OUT.json]
  [--first-edge S --revolutions R]  (take the analysed revolutions given, as the C run
  chose them, instead of choosing them: first stripe-0 edge 1.5 ms in, the last edge
  1.5 ms before the end) -> the JSON document of `gearbench ordermap --json` (the fixed
  keys and rpm_step, frames_per_bin) on OUT.json or stdout; timings on stderr."""
import json
import math
import sys
import time

import h5py
import numpy as np
from scipy.interpolate import CubicSpline


def nice_up(x):
    p = 10.0 ** math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * p >= x * (1 - 1e-12):
            return m * p
    return 10 * p


def edges(x, fs):
    th = 0.5 * (x.min() + x.max())
    i = np.nonzero((x[:-1] < th) & (x[1:] >= th))[0]
    return (i + (th - x[i]) / (x[i + 1] - x[i])) / fs


def angle_grid(te, ppr, S, first_edge=None, revolutions=None, t_end=None):
    theta_e = 2 * np.pi * np.arange(len(te)) / ppr
    sp = CubicSpline(te, theta_e)
    if first_edge is None:
        margin = 1.5e-3
        k0 = int(np.searchsorted(te, margin))
        last = int(np.searchsorted(te, t_end - margin, side="right")) - 1
        revolutions = (last - k0) // ppr
    else:
        k0 = int(np.argmin(np.abs(te - first_edge)))
    th = theta_e[k0] + 2 * np.pi * np.arange(revolutions * S) / S

    def inverse(th):
        # linear between the edges, then Newton on the spline
        t = np.interp(th, theta_e, te)
        d = sp.derivative()
        for _ in range(4):
            t = t - (sp(t) - th) / d(t)
        return t
    return inverse(th), revolutions, theta_e[k0], inverse


def ordermap(y, S, W, orders_max, overlap, step, theta0, inverse):
    N = W * S
    hop = max(1, int(math.floor(N * (1 - overlap) + 0.5)))
    nf = (len(y) - N) // hop + 1
    starts = np.arange(nf) * hop
    # each frame's mean speed: W revolutions over the time they take
    a = theta0 + 2 * np.pi * starts / S
    rpm = 60.0 * W / (inverse(a + 2 * np.pi * W) - inverse(a))
    if step == 0:
        d = np.sort(np.abs(np.diff(rpm)))
        step = max((rpm.max() - rpm.min()) / 50.0, d[(len(d) - 1) // 2] if len(d) else 0.0)
        step = 1.0 if step < 1.0 else nice_up(step)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(N) / N)
    L = int(math.floor(orders_max * W + 1e-9)) + 1
    X = np.fft.rfft(y[starts[:, None] + np.arange(N)[None, :]] * w, axis=1)[:, :L]
    a2 = (X.real ** 2 + X.imag ** 2) * (2.0 / w.sum()) ** 2
    a2[:, 0] *= 0.25
    b = np.floor(rpm / step + 0.5).astype(np.int64)
    bins, inv, counts = np.unique(b, return_inverse=True, return_counts=True)
    acc = np.zeros((len(bins), L))
    np.add.at(acc, inv, a2)
    return bins * step, np.sqrt(acc / counts[:, None]), step, counts


def main():
    args = sys.argv[1:]
    first = revs = None
    if "--first-edge" in args:
        i = args.index("--first-edge")
        first = float(args[i + 1])
        del args[i:i + 2]
    if "--revolutions" in args:
        i = args.index("--revolutions")
        revs = int(args[i + 1])
        del args[i:i + 2]
    path, tach = args[0], args[1]
    orders_max = float(args[2]) if len(args) > 2 else 50.0
    resolution = float(args[3]) if len(args) > 3 else 0.25
    out = args[4] if len(args) > 4 else None
    W = int(round(1.0 / resolution))
    S = 8
    while S < 2 * (orders_max + 1):
        S *= 2
    t0 = time.perf_counter()
    with h5py.File(path, "r") as f:
        ch = f["channels"]
        names = [n for n in ch if n != tach and int(ch[n].attrs.get("ppr", 0)) == 0]
        x = ch[tach][()].astype(np.float64)
        fs = float(ch[tach].attrs["sample_rate"])
        ppr = int(ch[tach].attrs["ppr"])
        sig = {n: ch[n][()].astype(np.float64) for n in names}
    t1 = time.perf_counter()
    te = edges(x, fs)
    tq, R, theta0, inverse = angle_grid(te, ppr, S, first, revs, (len(x) - 1) / fs)
    tt = np.arange(len(x)) / fs
    doc = {"channels": {}}
    for n in names:
        y = CubicSpline(tt, sig[n])(tq)
        rpm, amp, step, counts = ordermap(y, S, W, orders_max, 0.5, 0.0, theta0, inverse)
        doc["rpm"] = rpm.tolist()
        doc["orders"] = (np.arange(amp.shape[1]) / W).tolist()
        doc["rpm_step"] = step
        doc["frames_per_bin"] = counts.tolist()
        doc["revolutions"] = R
        doc["channels"][n] = {"amplitude": amp.tolist()}
    t2 = time.perf_counter()
    text = json.dumps(doc)
    if out:
        open(out, "w").write(text)
    else:
        print(text)
    print("numpy| read_s %.4f" % (t1 - t0), file=sys.stderr)
    print("numpy| map_s %.4f" % (t2 - t1), file=sys.stderr)


if __name__ == "__main__":
    main()
