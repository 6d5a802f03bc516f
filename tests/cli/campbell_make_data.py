#!/usr/bin/python3
"""Input recordings for tests/cli/test_campbell_bench.sh, in the gearbench-recording HDF5
layout (docs/io.md), written with h5py, at 16384 Hz:
  runup.h5   a 15000 -> 30000 rpm linear run-up of the worm in 20 s from angle 0.2 rad:
             tach_worm  1 ppr, rising edges where sin(theta) rises through 0 (V)
             acc        Re(H(3 f_rev) e^{i 3 theta}) + 0.3 cos(theta + 0.4) + noise (m/s2):
                        the mesh order 3 (the third harmonic of Z_w = 1) through a
                        one-degree-of-freedom resonance H(f) = 1 / (1 - r^2 + 2 i zeta r),
                        r = f / F_N, zeta = ZETA: its amplitude along the order is largest
                        at rpm = 60 F_N sqrt(1 - 2 zeta^2) / 3
             acc_flat   0.5 cos(3 theta) (no resonance: the largest value on the window's edge)
  steady.h5  5 s at a constant 20000 rpm, the same channels
usage: campbell_make_data.py DIR F_N_HZ [ZETA]"""
import os
import sys

import h5py
import numpy as np

FS = 16384.0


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


def channels(theta, f_rev, fn, zeta, seed):
    r = 3.0 * f_rev / fn
    h = 1.0 / (1.0 - r * r + 2j * zeta * r)
    rng = np.random.default_rng(seed)
    acc = np.real(h * np.exp(3j * theta)) + 0.3 * np.cos(theta + 0.4) + 0.01 * rng.standard_normal(len(theta))
    tach = 2.5 + 2.5 * np.tanh(8.0 * np.sin(theta))
    return {"tach_worm": (tach, 1, "V"), "acc": (acc, 0, "m/s2"), "acc_flat": (0.5 * np.cos(3 * theta), 0, "m/s2")}


def main():
    out, fn = sys.argv[1], float(sys.argv[2])
    zeta = float(sys.argv[3]) if len(sys.argv) > 3 else 0.02
    dur, f0, f1 = 20.0, 15000.0 / 60.0, 30000.0 / 60.0
    t = np.arange(int(dur * FS)) / FS
    theta = 0.2 + 2 * np.pi * (f0 * t + 0.5 * (f1 - f0) / dur * t * t)
    write(os.path.join(out, "runup.h5"), channels(theta, f0 + (f1 - f0) * t / dur, fn, zeta, 1))
    t = np.arange(int(5.0 * FS)) / FS
    theta = 0.2 + 2 * np.pi * (20000.0 / 60.0) * t
    write(os.path.join(out, "steady.h5"), channels(theta, np.full(len(t), 20000.0 / 60.0), fn, zeta, 2))


if __name__ == "__main__":
    main()
