#!/usr/bin/python3
"""Maintenance tool: writes datasets/fe-displacements-estimate.csv, a synthetic stand-in
for the paper's FE result (12 pitch positions x the 7 worm torques of Table 5).

THIS IS AN ESTIMATE, NOT THE PAPER'S (CONFIDENTIAL) FE RESULT. It comes from a small
model of tooth-pair compliance for the paper's gearbox (right-hand ZI worm, Z_w = 1,
Z_g = 30, m = 3 mm, phi_n = 20 deg, R_w = 16 mm, R_g = 45.2 mm), made so that
`gearbench stiffness` turns it into datasets/mesh-stiffness.csv through the real
pipeline (paper Eqs. 19-21, Fig. 12):

    /usr/bin/python3 datasets/tools/make_fe_estimate.py > datasets/fe-displacements-estimate.csv
    gearbench stiffness datasets/fe-displacements-estimate.csv -o datasets/mesh-stiffness.csv

The model (all choices are documented estimates):
- contact ratio 8/3: a tooth pair enters the mesh at pitch fraction 1/3 (mod 1) and
  leaves 8/3 pitches later, so two pairs carry the load from 0 to 1/3 of the pitch and
  three from 1/3 to 1 (paper section 5.1: at 0 % two teeth, at 33 % a third comes in);
- each pair is a Hertzian point contact F = K_H g(s) c^(3/2) in series with a linear
  tooth/foundation spring k_B g(s) c, where s in [0, 1] is the position along its path of
  contact and g(s) = 0.4 + 0.6 sin(pi s) makes the pair softer near tip contact at
  engagement and exit; K_H = 2.8e11 N/m^1.5 and k_B = 1.0e9 N/m give a secant mesh
  stiffness (Eq. 19) of about 1.5e8 to 5e8 N/m over the torques of Table 5, stiffening
  with load like a Hertzian contact (k ~ c^(1/2)) that the tooth bending tempers;
- all pairs share one compression c along the line of action (rigid bodies); the load
  F = T / R_w (the force convention of Eq. 19) fixes c: sum_j F_j(c) = T / R_w;
- c = x_r is split into the averaged displacements of Eq. 20 like the paper's Fig. 8:
  worm rotation first (55 %), the y translations (22 %), gear rotation (15 %), x and z
  translations (4 % each), the shares drifting a little with the pitch position; the
  rotations are given as tangential deflections at the radii of Table 6
  (u_theta = theta r_FE, r_FE,w = 1.0e-4 m, r_FE,g = 3.5e-4 m, Eq. 21).
Sign convention (gearbench/mesh.h): Eq. 20 as printed, x_r > 0 under the applied worm
torque; the worm turns by a negative u_theta,w.

Deterministic: pure Python floats, fixed iteration counts, values printed with 10
significant digits (far above what the surface needs, far below libm differences).
"""
import math
import sys

Z_W, Z_G = 1, 30
PHI_N = math.radians(20.0)
R_W, R_G = 0.016, 0.0452
LAMBDA = math.atan(Z_W * R_G / (Z_G * R_W))     # 5.379 deg, from the radii
R_FE_W, R_FE_G = 1.0e-4, 3.5e-4                 # Table 6
C1 = math.cos(PHI_N) * math.sin(LAMBDA)
C2 = math.cos(PHI_N) * math.cos(LAMBDA)
C3 = math.sin(PHI_N)

TORQUES = [0.5, 2.0, 5.0, 8.0, 12.0, 15.0, 20.0]   # Table 5, N m on the worm
POSITIONS = [i / 12.0 for i in range(12)]          # 0 % .. 91.7 % of the pitch

CONTACT_RATIO = 8.0 / 3.0
ENTRY = 1.0 / 3.0
K_H = 2.8e11      # N / m^1.5, Hertz constant of one pair at g = 1
K_B = 1.0e9       # N / m, tooth bending + foundation of one pair at g = 1


def g(s):
    return 0.4 + 0.6 * math.sin(math.pi * s)


def active_pairs(p):
    """Path positions s of the pairs in contact at pitch fraction p."""
    out = []
    for n in range(-4, 2):
        s = (p - (n + ENTRY)) / CONTACT_RATIO
        if 0.0 <= s < 1.0:
            out.append(s)
    return out


def pair_force(s, c):
    """Force of one pair at compression c: solve c = (F / kh)^(2/3) + F / kb."""
    kh, kb = K_H * g(s), K_B * g(s)
    lo, hi = 0.0, min(kb * c, kh * c ** 1.5)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if (mid / kh) ** (2.0 / 3.0) + mid / kb < c:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def compression(p, torque):
    f = torque / R_W
    pairs = active_pairs(p)
    lo, hi = 0.0, 1e-4
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if sum(pair_force(s, mid) for s in pairs) < f:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def displacements(p, xr):
    drift = 0.02 * math.sin(2.0 * math.pi * p)
    f_tw, f_y, f_tg = 0.55 + drift, 0.22 - 0.5 * drift, 0.15 - 0.5 * drift
    f_x = f_z = 0.04
    xw, xg = 0.5 * f_x * xr / C1, -0.5 * f_x * xr / C1
    yw, yg = -0.6 * f_y * xr / C2, 0.4 * f_y * xr / C2
    zw, zg = 0.5 * f_z * xr / C3, -0.5 * f_z * xr / C3
    uthw = -f_tw * xr / (C1 * R_W) * R_FE_W
    uthg = -f_tg * xr / (C2 * R_G) * R_FE_G
    return [xw, yw, zw, uthw, xg, yg, zg, uthg]


def main():
    w = sys.stdout.write
    w("# ESTIMATE, NOT THE PAPER'S FE RESULT: synthetic averaged FE displacements for the\n")
    w("# paper's worm gearbox (RH ZI worm, Z 1/30, m 3 mm, phi_n 20 deg, R_w 16 mm, R_g 45.2 mm),\n")
    w("# 12 pitch positions x the 7 worm torques of Table 5, from a documented tooth-pair\n")
    w("# compliance model (two pairs in contact from 0 to 1/3 of the pitch, three from 1/3 to 1;\n")
    w("# Hertzian contact in series with tooth bending). Made by datasets/tools/make_fe_estimate.py.\n")
    w("# Displacements in m; uthw, uthg tangential at r_FE,w = 1.0e-4 m, r_FE,g = 3.5e-4 m (Table 6).\n")
    w("pitch_fraction,torque_Nm,xw,yw,zw,uthw,xg,yg,zg,uthg\n")
    for p in POSITIONS:
        for t in TORQUES:
            d = displacements(p, compression(p, t))
            w("%.10g,%.10g,%s\n" % (p, t, ",".join("%.10g" % v for v in d)))


if __name__ == "__main__":
    main()
