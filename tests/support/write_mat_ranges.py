#!/usr/bin/python3
"""MAT v4 and v5 files written by scipy.io.savemat, with the values scipy.io.loadmat
reads back from them, for tests/test_mat_ranges.c (the v4/v5 range reads of
src/io/recording_mat.c: docs/io.md, "MAT files" and "Memory").

usage: write_mat_ranges.py OUTDIR
writes into OUTDIR, for each of r4.mat (format='4'), r5.mat (v5, not compressed) and
r5z.mat (v5, compressed):
  FILE            the variables below, and fs = 1000
  FILE.NAME.f64   channel NAME as loadmat gives it, float64 little-endian
and lists every channel, one "FILE NAME LENGTH" a line, in OUTDIR/channels.txt.
The variables (long enough for the reads to straddle the readers' 64 KiB pieces and
the row matrices' 4 MiB blocks):
  rows    8 x 140001 float64 (k x N: one row a channel, rows_1 .. rows_8)
  cols    140001 x 3 float32 (N x k: one column a channel)
  rows16  3 x 800001 int16 (v4: 3 x 300001)
  vec     300001 float64, a row vector (oned_as='row')
  vcol    70001 uint8, a column vector
and, v5 only, two 1x1 structs (one channel each, named after the struct):
  sa      {data: 200001 float64, fs: 500, unit: 'm/s^2', ppr: 25}  (data first)
  sb      {dt: 0.002, units: 'V', ppr: 60, values: 150001 int16}   (data last)
"""
import os
import sys

import numpy as np
import scipy.io as sio


def variables(v4):
    rng = np.random.default_rng(13)
    n16 = 300001 if v4 else 800001
    return {
        "rows": rng.standard_normal((8, 140001)) * np.arange(1, 9)[:, None],
        "cols": rng.standard_normal((140001, 3)).astype(np.float32),
        "rows16": rng.integers(-30000, 30000, size=(3, n16)).astype(np.int16),
        "vec": np.cumsum(rng.standard_normal(300001)),
        "vcol": rng.integers(0, 255, size=(70001, 1)).astype(np.uint8),
        "fs": np.float64(1000.0),
    } | ({} if v4 else {
        "sa": {"data": rng.standard_normal(200001), "fs": 500.0, "unit": "m/s^2", "ppr": 25},
        "sb": {"dt": 0.002, "units": "V", "ppr": 60,
               "values": rng.integers(-30000, 30000, size=150001).astype(np.int16)},
    })


def channels(name, x):
    """gearbench's channels of variable x: a vector whole, a k x N matrix (k < N) by
    rows, an N x k one by columns, named NAME_1 .. NAME_k."""
    x = np.asarray(x)
    if x.ndim != 2 or x.size < 2:
        return []
    d0, d1 = x.shape
    if d0 == 1 or d1 == 1:
        return [(name, x.reshape(-1))]
    if d0 < d1:
        return [("%s_%d" % (name, j + 1), x[j, :]) for j in range(d0)]
    return [("%s_%d" % (name, j + 1), x[:, j]) for j in range(d1)]


def main():
    out = sys.argv[1]
    lines = []
    for fname, fmt, z in (("r4.mat", "4", False), ("r5.mat", "5", False), ("r5z.mat", "5", True)):
        path = os.path.join(out, fname)
        sio.savemat(path, variables(fmt == "4"), format=fmt, do_compression=z, oned_as="row")
        back = sio.loadmat(path)
        for var in ("rows", "cols", "rows16", "vec", "vcol"):
            for name, x in channels(var, back[var]):
                np.ascontiguousarray(x, dtype="<f8").tofile(path + "." + name + ".f64")
                lines.append("%s %s %d" % (fname, name, x.size))
        if fmt == "5":
            for var, field in (("sa", "data"), ("sb", "values")):
                x = back[var][field][0, 0].reshape(-1)
                np.ascontiguousarray(x, dtype="<f8").tofile(path + "." + var + ".f64")
                lines.append("%s %s %d" % (fname, var, x.size))
    with open(os.path.join(out, "channels.txt"), "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
