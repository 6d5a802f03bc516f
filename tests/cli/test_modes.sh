#!/usr/bin/env bash
# End-to-end `gearbench modes`: the JSON document against an independent numpy
# eigen-analysis of K = k_m v v^T + supports and M built here from the paper's values
# at the mesh stiffness the command reports; the worm torsion mode on top, overdamped
# at beta = 5e-4 s; Rayleigh ratios; the RK4 step limit; the text table; exit codes.
source "$(dirname "$0")/lib.sh"

check_json() { # $1 = beta
"$PY" - "$1" <<'EOF'
import json, math, sys
import numpy as np
beta = float(sys.argv[1])
d = json.load(open('out'))
modes = d['modes']
assert len(modes) == 8, len(modes)
f = [m['frequency_hz'] for m in modes]
assert f == sorted(f), f
assert all(m['dof'] in ('x_w', 'y_w', 'z_w', 'theta_w', 'x_g', 'y_g', 'z_g', 'theta_g') for m in modes)
# independent model: RH CW, lambda from the radii, k at the reported tangent stiffness
phi, rw, rg = math.radians(20), 0.016, 0.0452
lam = math.atan(rg / (30 * rw))
c1, c2, c3 = math.cos(phi) * math.sin(lam), math.cos(phi) * math.cos(lam), math.sin(phi)
n = np.array([c1, -c2, c3])
v = np.concatenate([n, [rw * n[0]], -n, [-rg * n[1]]])
K = d['mesh_stiffness_N_per_m'] * np.outer(v, v) + np.diag([1e8, 1e8, 1e8, 5.5e5, 1e8, 1e8, 1e8, 0])
m = np.array([0.8, 0.8, 0.8, 6e-5, 0.9, 0.9, 0.9, 9e-4])
A = K / np.sqrt(np.outer(m, m))
w = np.sqrt(np.linalg.eigvalsh(A)) / (2 * math.pi)
for a, b in zip(f, w):
    assert abs(a / b - 1) < 1e-9, (a, b)
for md in modes:
    om = 2 * math.pi * md['frequency_hz']
    assert abs(md['damping_ratio'] - (1 / (2 * om) + beta * om / 2)) < 1e-9 * md['damping_ratio']
    s = np.array(md['shape'])
    assert abs(s @ (m * s) - 1) < 1e-9
top = modes[-1]
assert top['dof'] == 'theta_w' and 14000 < top['frequency_hz'] < 16500, top
assert abs(d['mesh_force_N'] - 8 / (rg * (c2 - 0.05 * math.sin(lam)))) < 1e-6 * d['mesh_force_N']
# rk4: overdamped top mode, fast eigenvalue -omega (zeta + sqrt(zeta^2 - 1)), real limit 2.7853
om, z = 2 * math.pi * top['frequency_hz'], top['damping_ratio']
if z > 1:
    h = 2.785293563 / (om * (z + math.sqrt(z * z - 1)))
    assert abs(d['rk4_max_step_s'] / h - 1) < 0.05, (d['rk4_max_step_s'], h)
print('modes json ok')
EOF
}

expect 0 "modes --json" -- "$G" modes --json
check_json 5e-4 || fail "modes JSON: $(head -c 400 out)"
"$PY" -c "
import json; d = json.load(open('out')); assert d['modes'][-1]['damping_ratio'] > 20
assert 5e-7 < d['rk4_max_step_s'] < 7e-7, d['rk4_max_step_s']" || fail "paper's beta: $(head -c 400 out)"

expect 0 "modes at beta 1e-5 s" -- "$G" modes --set damping.beta_s=1e-5 --json
check_json 1e-5 || fail "modes JSON (beta 1e-5): $(head -c 400 out)"
"$PY" -c "
import json; d = json.load(open('out')); assert d['rk4_max_step_s'] > 1e-5, d['rk4_max_step_s']" ||
    fail "rk4 limit at beta 1e-5"

expect 0 "text table" -- "$G" modes --shapes
[ "$(grep -cE '^ +[1-8] +[0-9.]+ +[0-9.]+ +(x|y|z|theta)_(w|g)$' out)" -eq 8 ] || fail "table rows: $(cat out)"
grep -q "largest stable rk4 step" out || fail "no rk4 line"
grep -q "mass-normalised shapes" out || fail "no shapes"

expect 0 "the load moves the operating point" -- "$G" modes --torque-nm 12 --json
"$PY" -c "
import json, math; d = json.load(open('out'))
lam = math.atan(45.2 / 480); c2 = math.cos(math.radians(20)) * math.cos(lam)
assert abs(d['mesh_force_N'] / (12 / (0.0452 * (c2 - 0.05 * math.sin(lam)))) - 1) < 1e-6" ||
    fail "12 N m mesh force"

printf '[friction]\nmu = 0.05\nzeta = 1\n' > bad.ini
expect 66 "missing parameter file" -- "$G" modes --params nope.ini
expect 78 "unknown key in the file" -- "$G" modes --params bad.ini
stderr_has "bad.ini:3: unknown parameter 'friction.zeta'"
expect 78 "unknown --set key" -- "$G" modes --set damping.gamma=1
expect 78 "negative inertia" -- "$G" modes --set inertia.gear_inertia_kgm2=-1
expect 65 "a load that opens the mesh" -- "$G" modes --torque-nm -5
stderr_has "separates the teeth"
expect 64 "unknown option" -- "$G" modes --verbose
expect 64 "stray argument" -- "$G" modes extra
expect 64 "bad --torque-nm" -- "$G" modes --torque-nm x
expect 0 "--help" -- "$G" modes --help
grep -q "example" out || fail "--help has no example"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all modes checks passed"
