#!/usr/bin/python3
"""Input recording for tests/cli/test_ordertrack.sh, in the gearbench-recording HDF5
layout (docs/io.md), and the known answers the test compares against.

A run-up 600 -> 3000 rpm in 8 s (theta(t) = 2 pi (f0 t + (f1 - f0) t^2 / (2 T)), f0 = 10 Hz,
f1 = 50 Hz) at 25.6 kHz:
  tach   25 ppr tape (ppr attribute), rising edges at theta = 2 pi k / 25
  acc    1.0 cos(theta + 0.3) + 0.5 cos(2 theta - 0.4) + 0.25 cos(3.57 theta + 1.0)   (m/s2)
  res    order 4 through an SDOF resonance at 120 Hz, damping 0.05 (crossed at 1800 rpm,
         t = 4 s): |H(4 f)| cos(4 theta + arg H(4 f)), H(f) = 1 / (1 - (f/fn)^2 + 2 i z f/fn)
         normalised to 1 at f = 0, plus 0.3 cos(theta)                                 (m/s2)
  close  cos(3.57 theta) + 0.5 cos(3.75 theta + 0.5): two close orders                (m/s2)
refs.h5: the shaft as an encoder angle channel (rad) and as an edge list (the 25 ppr
tape's exact edge times, s), with acc; nan.h5: acc with a NaN.
usage: ordertrack_make_data.py DIR"""
import os
import sys

import h5py
import numpy as np

FS = 25600.0
DUR = 8.0
F0, F1 = 10.0, 50.0
FN, ZETA = 120.0, 0.05


def theta(t):
    return 2 * np.pi * (F0 * t + 0.5 * (F1 - F0) / DUR * t * t)


def shaft_hz(t):
    return F0 + (F1 - F0) / DUR * t


def sdof(f):
    r = f / FN
    return 1.0 / (1.0 - r * r + 2j * ZETA * r)


def write(path, chans):
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "gearbench-recording"
        f.attrs["version"] = np.int32(1)
        g = f.create_group("channels")
        for name, (data, rate, ppr, unit) in chans.items():
            d = g.create_dataset(name, data=data)
            d.attrs["sample_rate"] = float(rate)
            d.attrs["unit"] = unit
            if ppr:
                d.attrs["ppr"] = np.int32(ppr)


def main():
    out = sys.argv[1]
    n = int(DUR * FS)
    t = np.arange(n) / FS
    th = theta(t)
    tach = 2.5 + 2.5 * np.tanh(8.0 * np.sin(25 * th))
    acc = np.cos(th + 0.3) + 0.5 * np.cos(2 * th - 0.4) + 0.25 * np.cos(3.57 * th + 1.0)
    h = sdof(4 * shaft_hz(t))
    res = np.abs(h) * np.cos(4 * th + np.angle(h)) + 0.3 * np.cos(th)
    close = np.cos(3.57 * th) + 0.5 * np.cos(3.75 * th + 0.5)
    write(os.path.join(out, "runup.h5"), {"tach": (tach, FS, 25, "V"), "acc": (acc, FS, 0, "m/s2"),
                                          "res": (res, FS, 0, "m/s2"), "close": (close, FS, 0, "m/s2")})
    # the same run-up's shaft as an encoder angle (rad) and as the tape's exact edge times
    a = (F1 - F0) / DUR
    k = np.arange(1, int(theta(DUR) / (2 * np.pi) * 25))
    edges = (-F0 + np.sqrt(F0 * F0 + 2 * a * k / 25.0)) / a
    write(os.path.join(out, "refs.h5"), {"angle": (th, FS, 0, "rad"), "edges": (edges, 1.0, 25, "s"),
                                         "acc": (acc, FS, 0, "m/s2")})
    nan = acc.copy()
    nan[40000] = np.nan
    write(os.path.join(out, "nan.h5"), {"tach": (tach, FS, 25, "V"), "acc": (nan, FS, 0, "m/s2")})


if __name__ == "__main__":
    main()
