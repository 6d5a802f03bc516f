#!/usr/bin/python3
"""Gear condition indicators of a run of TSAs, written independently of src/dsp/indicators.c
(docs/indicators.md): each order's cosine and sine coefficients by explicit inner products
with the sampled cos/sin (no FFT), the signals rebuilt from them, the envelope of the mesh
band by scipy.signal.hilbert, the moments with numpy.

usage: indicators_numpy.py TSAS.f64 S Z REGULAR_SIDEBANDS SER_N NB4_H OUT.txt (NB4_H 0: (Z - 1) // 2)
TSAS.f64: M x S float64 (native), one TSA per row, in run order. OUT.txt: one line per TSA,
the indicators in the order of NAMES below (nan where a denominator signal is empty)."""
import sys

import numpy as np
from scipy.signal import hilbert

NAMES = ["fm0", "fm4", "m6a", "m8a", "na4", "nb4", "energy_ratio", "sideband_level_factor", "ser",
         "kurtosis", "rms", "crest_factor", "peak_to_peak", "rms_residual", "rms_difference"]


def coefficients(x):
    """a_k, b_k with x = sum_k a_k cos(k theta) + b_k sin(k theta), k = 0..S/2"""
    S = len(x)
    theta = 2 * np.pi * np.arange(S) / S
    k = np.arange(S // 2 + 1)
    C = np.cos(np.outer(k, theta))
    Sn = np.sin(np.outer(k, theta))
    a = 2.0 / S * C @ x
    b = 2.0 / S * Sn @ x
    a[0] /= 2
    a[-1] /= 2
    b[0] = b[-1] = 0.0
    return a, b, C, Sn


def rebuild(a, b, C, Sn, orders):
    m = np.zeros_like(a)
    m[list(orders)] = 1.0
    return (a * m) @ C + (b * m) @ Sn


def main():
    path, S, Z, regsb, ser_n, h, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), \
        int(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6]), sys.argv[7]
    X = np.fromfile(path, dtype=np.float64).reshape(-1, S)
    half = S // 2
    mesh = set(range(Z, half + 1, Z))
    side = set()
    for k in mesh:
        for s in (k - 1, k + 1):
            if 1 <= s <= half and s not in mesh:
                side.add(s)
    other = set(range(1, half + 1)) - mesh - side
    residual_orders = other if regsb else other | side
    if h == 0:
        h = (Z - 1) // 2   # the default band
    h = min(h, Z - 1)
    band = [k for k in range(1, half + 1) if Z - h <= k <= Z + h]
    run_vr, run_ve = [], []
    lines = []
    for x in X:
        a, b, C, Sn = coefficients(x)
        amp = np.hypot(a, b)
        amp[0] = abs(a[0])
        rms = np.sqrt(np.mean(x ** 2))
        empty = lambda s: not (np.sqrt(np.mean((s - s.mean()) ** 2)) > 1e-12 * rms)  # noqa: E731
        reg_mesh = rebuild(a, b, C, Sn, mesh)
        res = rebuild(a, b, C, Sn, residual_orders)
        dif = rebuild(a, b, C, Sn, other)
        bandsig = rebuild(a, b, C, Sn, band)
        env = np.abs(hilbert(bandsig))
        nan = float("nan")
        v = {}
        v["rms"] = rms
        v["peak_to_peak"] = x.max() - x.min()
        v["crest_factor"] = np.abs(x).max() / rms
        xc = x - x.mean()
        v["kurtosis"] = nan if empty(x) else np.mean(xc ** 4) / np.mean(xc ** 2) ** 2
        mesh_sum = sum(amp[k] for k in mesh)
        v["fm0"] = nan if empty(reg_mesh) else (x.max() - x.min()) / mesh_sum
        v["sideband_level_factor"] = nan if empty(x) else (amp[Z - 1] + amp[Z + 1]) / np.std(x)
        v["ser"] = nan if ser_n == 0 or amp[Z] <= 1e-12 * rms else \
            sum(amp[Z - i] + amp[Z + i] for i in range(1, ser_n + 1)) / amp[Z]
        dc = dif - dif.mean()
        d2 = np.mean(dc ** 2)
        v["rms_difference"] = np.sqrt(np.mean(dif ** 2))
        v["rms_residual"] = np.sqrt(np.mean(res ** 2))
        if empty(dif):
            v["fm4"] = v["m6a"] = v["m8a"] = nan
        else:
            v["fm4"] = np.mean(dc ** 4) / d2 ** 2
            v["m6a"] = np.mean(dc ** 6) / d2 ** 3
            v["m8a"] = np.mean(dc ** 8) / d2 ** 4
        v["energy_ratio"] = nan if empty(reg_mesh) else v["rms_difference"] / np.sqrt(np.mean(reg_mesh ** 2))
        rc = res - res.mean()
        ec = env - env.mean()
        run_vr.append(np.mean(rc ** 2))
        run_ve.append(np.mean(ec ** 2))
        v["na4"] = nan if empty(res) else np.mean(rc ** 4) / np.mean(run_vr) ** 2
        v["nb4"] = nan if empty(env) else np.mean(ec ** 4) / np.mean(run_ve) ** 2
        lines.append(" ".join("%.17g" % v[n] for n in NAMES))
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
