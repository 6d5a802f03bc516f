#!/usr/bin/python3
"""The 8-DOF worm gear LP model of gearbench (SPEC section 4) in numpy, integrated with
scipy.integrate.solve_ivp(method="Radau") and an analytic Jacobian: the reference the C
benchmark bench_simulate times itself against. Same equations as src/model/model.c:
delta = v.u, k_m(p) = k0 (1 + ripple cos 2 pi p) (contact loss for delta <= 0),
friction mu N t on the total normal force, Rayleigh damping on the vibration, bearings
and the input shaft spring, the load torque against the gear's rotation; the state is the
deviation from the statics, like the C stepper. Prints one JSON line:
{"seconds", "rhs_evals", "jac_evals", "mean_torque", "bgy_index", "te_index"}.
usage: simulate_scipy.py [--k0 N/m] [--ripple A] [--rpm R] [--torque T] [--beta S]
                         [--duration S] [--settle S] [--rtol R] [--atol A] [--no-jac]"""
import argparse
import json
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp


def model(a):
    phi = math.radians(20.0)
    rw, rg, zw, zg = 0.016, 0.0452, 1, 30
    lam = math.atan(zw * rg / (zg * rw))
    c1, c2, c3 = math.cos(phi) * math.sin(lam), math.cos(phi) * math.cos(lam), math.sin(phi)
    ch, cr = 1.0, 1.0
    n = np.array([c1 * cr, -c2 * ch * cr, c3])
    s = cr * np.array([math.cos(lam), ch * math.sin(lam), 0.0])
    v = np.concatenate([n, [rw * n[0]], -n, [-rg * n[1]]])
    t = np.concatenate([s, [rw * s[0]], -s, [-rg * s[1]]])
    mass = np.array([0.8, 0.8, 0.8, 6e-5, 0.9, 0.9, 0.9, 9e-4])
    ks = np.array([1e8, 1e8, 1e8, 5.5e5, 1e8, 1e8, 1e8, 0.0])
    ext = np.zeros(8)
    ext[7] = ch * cr * a.torque
    return dict(v=v, t=t, mass=mass, ks=ks, ext=ext, zw=zw, cr=cr,
                speed=a.rpm * 2 * math.pi / 60, alpha=1.0, beta=a.beta, mu=0.05,
                k0=a.k0, ripple=a.ripple)


def statics(m):
    # (K_s + k (v + mu t) v^T) u = f_e with the pitch-averaged k = k0
    A = np.diag(m["ks"]) + m["k0"] * np.outer(m["v"] + m["mu"] * m["t"], m["v"])
    return np.linalg.solve(A, m["ext"])


def make_rhs(m, y0):
    v, tv, mass, ks, ext = m["v"], m["t"], m["mass"], m["ks"], m["ext"]
    alpha, beta, mu, k0, rip = m["alpha"], m["beta"], m["mu"], m["k0"], m["ripple"]
    zw, cr, speed = m["zw"], m["cr"], m["speed"]
    inv_m = 1.0 / mass
    pz = zw * cr / (2 * math.pi)

    def kp(tt, u3):
        x = zw * (speed * tt + cr * u3) / (2 * math.pi)
        p = x - math.floor(x)
        c = math.cos(2 * math.pi * p)
        return k0 * (1 + rip * c), -k0 * rip * 2 * math.pi * math.sin(2 * math.pi * p)

    def rhs(tt, z):
        y = y0 + z
        u, w = y[:8], y[8:]
        delta = v @ u
        vw = v @ w
        k, _ = kp(tt, u[3])
        if delta <= 0:
            k = 0.0
        fe, fv = k * delta, beta * k * vw
        nf = max(fe + fv, 0.0)
        f = ext - (fe + fv) * v - alpha * mass * w - mu * nf * tv - ks * (u + beta * w)
        return np.concatenate([w, f * inv_m])

    def jac(tt, z):
        y = y0 + z
        u, w = y[:8], y[8:]
        delta = v @ u
        vw = v @ w
        k, dkp = kp(tt, u[3])
        if delta <= 0:
            k, dkp = 0.0, 0.0
        dk = np.zeros(8)
        dk[3] = dkp * pz
        dfe_du = k * v + delta * dk
        dfv_du = beta * vw * dk
        dfv_dw = beta * k * v
        nf = k * delta + beta * k * vw
        dn_du = dfe_du + dfv_du if nf > 0 else np.zeros(8)
        dn_dw = dfv_dw if nf > 0 else np.zeros(8)
        J = np.zeros((16, 16))
        J[:8, 8:] = np.eye(8)
        J[8:, :8] = -(np.outer(v, dfe_du + dfv_du) + mu * np.outer(tv, dn_du) + np.diag(ks)) * inv_m[:, None]
        J[8:, 8:] = -(np.outer(v, dfv_dw) + mu * np.outer(tv, dn_dw)
                      + np.diag(alpha * mass + beta * ks)) * inv_m[:, None]
        return J

    return rhs, jac


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--k0", type=float, default=4.0e8)
    ap.add_argument("--ripple", type=float, default=0.1)
    ap.add_argument("--rpm", type=float, default=1200.0)
    ap.add_argument("--torque", type=float, default=8.0)
    ap.add_argument("--beta", type=float, default=5e-4)
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--settle", type=float, default=0.1)
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--atol", type=float, default=1e-12)
    ap.add_argument("--fs", type=float, default=25600.0)
    ap.add_argument("--no-jac", action="store_true", help="let Radau difference the Jacobian")
    a = ap.parse_args()
    m = model(a)
    y0 = np.concatenate([statics(m), np.zeros(8)])
    rhs, jac = make_rhs(m, y0)
    n_settle, n = round(a.settle * a.fs), round(a.duration * a.fs)
    t_eval = (n_settle + np.arange(n)) / a.fs
    atol = np.concatenate([np.full(8, a.atol), np.full(8, a.atol * a.fs)])
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), np.zeros(16), method="Radau", t_eval=t_eval,
                    rtol=a.rtol, atol=atol, jac=None if a.no_jac else jac)
    secs = time.perf_counter() - t0
    if not sol.success:
        print(json.dumps({"error": sol.message}))
        return 1
    y = sol.y + y0[:, None]
    u, w = y[:8], y[8:]
    torque = -m["cr"] * m["ks"][3] * (u[3] + a.beta * w[3])
    bgy = m["ks"][5] * (u[5] + a.beta * w[5])
    te = m["v"] @ u
    f = a.rpm / 60.0 * m["zw"]
    ph = np.exp(-2j * math.pi * f * t_eval)
    print(json.dumps({"seconds": secs, "rhs_evals": int(sol.nfev),
                      "jac_evals": int(sol.njev), "mean_torque": float(torque.mean()),
                      "bgy_index": float(2 * abs((bgy * ph).mean())),
                      "te_index": float(2 * abs((te * ph).mean()))}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
