"""The mesh-order amplitude of a simulated run-up against speed, computed here from the
recording alone, independently of gearbench's chain (numpy/scipy): the tach's rising
edges (threshold at mid level, linear interpolation), the worm angle through them (a
cubic spline of 2 pi k / ppr at the edge times), the channel resampled on a uniform angle
grid, and the order amplitude over blocks of whole revolutions (one DFT bin: exact for
an order that is periodic in the block). The speed of the peak is refined by a parabola
through the three largest points in log amplitude (a Gaussian fit to the peak's top).

usage: runup_peak.py REC.h5 --order K [--channel NAME|accel_gear] [--revs R] [--json]
accel_gear: the gear's angular acceleration, d2 theta_gear / dt2 by central differences
(the model's angles are exact to rounding; an accelerometer's view of the gear mode)."""
import argparse
import json
import sys

import h5py
import numpy as np
from scipy.interpolate import CubicSpline


def read(path, name):
    with h5py.File(path, "r") as f:
        ds = f[name] if name in f else f["channels"][name]
        x = np.asarray(ds[()], dtype=float)
        attrs = dict(ds.attrs)
        fs = None
        for src in (ds.attrs, f.attrs):
            for k in ("sample_rate", "sample_rate_hz", "sample_rate_Hz"):
                if k in src:
                    fs = float(np.asarray(src[k]).ravel()[0])
                    break
            if fs:
                break
        ppr = int(np.asarray(attrs.get("ppr", 0)).ravel()[0]) if "ppr" in attrs else 0
    return x, fs, ppr


def rising_edges(x, fs):
    lo, hi = np.percentile(x, 1), np.percentile(x, 99)
    th = 0.5 * (lo + hi)
    i = np.nonzero((x[:-1] < th) & (x[1:] >= th))[0]
    frac = (th - x[i]) / (x[i + 1] - x[i])
    return (i + frac) / fs


def amplitude_per_speed(t_edges, ppr, sig, fs, order, revs, spr=64):
    theta = 2 * np.pi * np.arange(len(t_edges)) / ppr
    spline = CubicSpline(t_edges, theta)
    t = np.arange(len(sig)) / fs
    keep = (t >= t_edges[0]) & (t <= t_edges[-1])
    t, sig = t[keep], sig[keep]
    ang = spline(t)
    n_rev = int((theta[-1] - theta[0]) / (2 * np.pi))
    grid = theta[0] + 2 * np.pi * np.arange(n_rev * spr) / spr
    y = np.interp(grid, ang, sig)
    # the times of whole revolutions: invert the spline on the edges (every ppr-th edge)
    rev_times = t_edges[::ppr][: n_rev + 1]
    rpm, amp = [], []
    k = int(round(order * revs))
    for b in range(0, n_rev - revs + 1):
        seg = y[b * spr:(b + revs) * spr]
        X = np.fft.rfft(seg)
        amp.append(2 * abs(X[k]) / len(seg))
        rpm.append(60.0 * revs / (rev_times[b + revs] - rev_times[b]))
    return np.array(rpm), np.array(amp)


def peak(rpm, amp):
    i = int(np.argmax(amp))
    i = min(max(i, 1), len(amp) - 2)
    x, y = rpm[i - 1:i + 2], np.log(amp[i - 1:i + 2])
    a, b, _ = np.polyfit(x - x[1], y, 2)
    return float(x[1] - b / (2 * a)) if a < 0 else float(rpm[i])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("rec")
    ap.add_argument("--order", type=float, required=True)
    ap.add_argument("--channel", default="accel_gear")
    ap.add_argument("--tach", default="tach_worm")
    ap.add_argument("--revs", type=int, default=8)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    tach, fs, ppr = read(a.rec, a.tach)
    if a.channel == "accel_gear":
        th, fs2, _ = read(a.rec, "theta_gear")
        dt = 1.0 / fs2
        sig = np.gradient(np.gradient(th, dt), dt)
    else:
        sig, _, _ = read(a.rec, a.channel)
    te = rising_edges(tach, fs)
    rpm, amp = amplitude_per_speed(te, ppr, sig, fs, a.order, a.revs)
    p = peak(rpm, amp)
    out = {"peak_rpm": p, "rpm": rpm.tolist(), "amplitude": amp.tolist(),
           "max_amplitude": float(amp.max()), "ppr": ppr, "edges": len(te)}
    if a.json:
        json.dump(out, sys.stdout)
    else:
        print("peak at %.2f rpm (amplitude %.4g), %d blocks" % (p, amp.max(), len(amp)))


if __name__ == "__main__":
    main()
