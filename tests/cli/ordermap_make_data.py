#!/usr/bin/python3
"""Input recordings for tests/cli/test_ordermap.sh, in the gearbench-recording HDF5
layout (docs/io.md), written with h5py: a 600 -> 3000 rpm linear run-up in 10 s at
25.6 kHz from angle 0.2 rad:
  tach     4 ppr tape (ppr attribute), rising edges where sin(4 theta) rises through 0
  acc_a    1.0 cos(theta + 0.3) + 0.4 cos(2.5 theta - 1.0)      (m/s2)
  acc_b    0.6 cos(6 theta + 0.5) + 0.2 cos(17 theta)           (m/s2)
Files: runup.h5, short.h5 (0.3 s: fewer revolutions than a frame of 100), noppr.h5 (the
tach without its ppr attribute).
usage: ordermap_make_data.py DIR"""
import os
import sys

import h5py
import numpy as np

FS = 25600.0
DUR = 10.0
F0, F1 = 600.0 / 60.0, 3000.0 / 60.0


def theta(t):
    return 0.2 + 2 * np.pi * (F0 * t + 0.5 * (F1 - F0) / DUR * t * t)


def write(path, chans):
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "gearbench-recording"
        f.attrs["version"] = np.int32(1)
        g = f.create_group("channels")
        for name, (data, ppr, unit) in chans.items():
            d = g.create_dataset(name, data=data)
            d.attrs["sample_rate"] = FS
            d.attrs["unit"] = unit
            if ppr:
                d.attrs["ppr"] = np.int32(ppr)


def main():
    out = sys.argv[1]
    t = np.arange(int(DUR * FS)) / FS
    th = theta(t)
    tach = 2.5 + 2.5 * np.tanh(8.0 * np.sin(4 * th))
    a = 1.0 * np.cos(th + 0.3) + 0.4 * np.cos(2.5 * th - 1.0)
    b = 0.6 * np.cos(6 * th + 0.5) + 0.2 * np.cos(17 * th)
    write(os.path.join(out, "runup.h5"), {"tach": (tach, 4, "V"), "acc_a": (a, 0, "m/s2"),
                                          "acc_b": (b, 0, "m/s2")})
    n = int(0.3 * FS)
    write(os.path.join(out, "short.h5"), {"tach": (tach[:n], 4, "V"), "acc_a": (a[:n], 0, "m/s2")})
    write(os.path.join(out, "noppr.h5"), {"tach": (tach, 0, "V"), "acc_a": (a, 0, "m/s2")})


if __name__ == "__main__":
    main()
