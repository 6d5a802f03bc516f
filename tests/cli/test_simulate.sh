#!/usr/bin/env bash
# End-to-end `gearbench simulate`: the numerical bench with the shipped parameters and
# mesh surface, checked with h5py against hand statics (mean mesh force, efficiency);
# CSV output; the simulated recording through `gearbench ias` and `tsa` (when those
# commands exist); rk4 refused at the paper's beta and accepted at 1e-5 s; and every bad
# input with its exit code (64 usage, 66 missing file, 73 cannot create, 78 bad
# configuration), never leaving a partial output file.
source "$(dirname "$0")/lib.sh"
export GB_NO_PROGRESS=1
no_debris() {
    local left
    left=$(ls -A | grep -v -e '^out$' -e '^err$' -e '^sim.h5$' -e '^sim.csv$' -e '^bad.ini$' -e '^rk4.h5$' -e '^radau5.h5$' -e '^env.ini$' || true)
    [ -z "$left" ] || fail "files left behind: $left"
}

# --- the shipped gearbox at 1800 rpm, 12 N m
expect 0 "simulate the shipped gearbox" -- "$G" simulate --speed-rpm 1800 --torque-nm 12 --duration 0.5 -o sim.h5
stderr_has "0.5 s at 1800 rpm, 12 N m (radau5"   # the default integrator
stderr_has "-> sim.h5"
stderr_has "efficiency 0.6358"
"$PY" - <<'EOF' || fail "sim.h5 content"
import h5py, math, numpy as np
with h5py.File('sim.h5', 'r') as f:
    assert f.attrs['format'] in (b'gearbench-recording', 'gearbench-recording'), f.attrs['format']
    ch = f['channels']
    want = ['bearing_worm_x', 'bearing_worm_y', 'bearing_worm_z', 'bearing_gear_x',
            'bearing_gear_y', 'bearing_gear_z', 'theta_worm', 'theta_gear', 'te',
            'mesh_force', 'torque_worm', 'tach_worm', 'tach_gear']
    assert sorted(ch.keys()) == sorted(want), list(ch.keys())
    for k in want:
        assert ch[k].shape == (12800,), (k, ch[k].shape)
        assert ch[k].attrs['sample_rate'] == 25600.0
    assert int(ch['tach_worm'].attrs['ppr']) == 25 and int(ch['tach_gear'].attrs['ppr']) == 215
    meta = f['meta'].attrs
    assert abs(meta['speed_rpm'] - 1800) < 1e-9 and meta['torque_Nm'] == 12
    # hand statics: N = T_g / (R_g (C2 - mu sin(lambda))), T_in = N R_w (C1 + mu cos(lambda))
    lam = math.atan(45.2 / 480); phi = math.radians(20); mu = 0.05
    c1, c2 = math.cos(phi) * math.sin(lam), math.cos(phi) * math.cos(lam)
    N = 12 / (0.0452 * (c2 - mu * math.sin(lam)))
    T = N * 0.016 * (c1 + mu * math.cos(lam))
    fm, tq = ch['mesh_force'][:].mean(), ch['torque_worm'][:].mean()
    assert abs(fm / N - 1) < 1e-4, (fm, N)
    assert abs(tq / T - 1) < 1e-4, (tq, T)
    eta = 12 / 30 / tq
    assert abs(eta - (math.cos(phi) - mu * math.tan(lam)) / (math.cos(phi) + mu / math.tan(lam))) < 1e-4
    # the worm angle is the total rotation from t = 0, after 0.1 s of settling
    th = ch['theta_worm'][:]
    om = 1800 * 2 * math.pi / 60
    assert abs(th[0] - om * 0.1) < 1e-3 and abs(th[-1] - om * (0.1 + 12799 / 25600)) < 1e-3
    # the tach: 25 rising edges per worm revolution
    x = ch['tach_worm'][:]
    edges = np.count_nonzero((x[:-1] < 2.5) & (x[1:] >= 2.5))
    assert abs(edges - 25 * 15) <= 1, edges
EOF
no_debris

# --- the same chain as a bench recording: IAS and TSA of the simulation
if "$G" help ias >/dev/null 2>&1; then
    expect 0 "ias on the simulation" -- "$G" ias sim.h5 --tach tach_worm --ppr 25 --json
    "$PY" -c "
import json; d = json.load(open('out'))
assert abs(d['mean_rpm'] - 1800) < 1.0, d['mean_rpm']
assert d['missing_pulses'] == 0 and d['pulses'] >= 370, d['pulses']
" || fail "ias result: $(head -c 300 out)"
else
    echo "skip: no 'ias' command yet"
fi
if "$G" help tsa >/dev/null 2>&1; then
    expect 0 "tsa on the simulation" -- "$G" tsa sim.h5 --tach tach_worm --ppr 25 --channels bearing_gear_y,te --json
    "$PY" -c "
import json; d = json.load(open('out'))
assert d['revolutions'] >= 10, d['revolutions']
by = d['channels']['bearing_gear_y']; te = d['channels']['te']
assert by['index'] > 1e-5 and te['index'] > 1e-9, (by['index'], te['index'])
assert abs(by['orders'][0] + 265) < 30, by['orders'][0]   # mean: the gear pushed along -y
" || fail "tsa result: $(head -c 300 out)"
else
    echo "skip: no 'tsa' command yet"
fi

# --- CSV output
expect 0 "CSV output" -- "$G" simulate --duration 0.02 --quiet -o sim.csv
[ -s err ] && fail "--quiet printed: $(cat err)"
grep -v '^#' sim.csv | head -1 | grep -q '^time_s,bearing_worm_x,' || fail "CSV header: $(grep -v '^#' sim.csv | head -c 200)"
[ "$(grep -vc '^#' sim.csv)" -eq 513 ] || fail "CSV rows: $(grep -vc '^#' sim.csv)"

# --- rk4: the paper's step is unstable at beta = 5e-4 s, stable at 1e-5 s
expect 78 "rk4 at the paper's beta" -- "$G" simulate --integrator rk4 --duration 0.01 -o rk4.h5
stderr_has "theta_w mode at"
stderr_has "needs a step <="
[ -e rk4.h5 ] && fail "rk4.h5 written after a refusal"
expect 0 "rk4 at beta 1e-5 s" -- "$G" simulate --integrator rk4 --step 1e-5 --set damping.beta_s=1e-5 --duration 0.02 -o rk4.h5
stderr_has "(rk4,"
expect 0 "radau5" -- "$G" simulate --integrator radau5 --duration 0.02 -o radau5.h5
stderr_has "(radau5,"
# a step so small that it would overflow the step count (0 steps and static forces
# before) or run for hours: refused by its range, naming the setting, nothing written
for h in 1e-30 1e-12; do
    expect 78 "rk4 step $h" -- "$G" simulate --integrator rk4 --set simulation.step_s=$h --set damping.beta_s=1e-5 --duration 0.01 -o tiny.h5
    stderr_has "simulation.step_s = $h s is outside [1e-09, 0.01] s"
    [ -e tiny.h5 ] && fail "tiny.h5 written after a refusal"
done
# within the range but 1e9 steps per output interval: the step cap names the setting
expect 78 "rk4 step cap" -- "$G" simulate --integrator rk4 --set simulation.step_s=1e-9 --set damping.beta_s=1e-5 \
    --set simulation.sample_rate_Hz=1 --set simulation.settle_s=0 --duration 2 -o tiny.h5
stderr_has "simulation.step_s = 1e-09 s would take 1e+09 rk4 steps"
[ -e tiny.h5 ] && fail "tiny.h5 written after a refusal"
# the implicit integrators' cap names their tolerances (radau5; cvode takes 18 s to reach it)
expect 78 "radau5 step cap" -- "$G" simulate --integrator radau5 --set simulation.rtol=1e-12 --set simulation.atol=1e-20 \
    --set stiffness.mesh_constant_N_per_m=2e8 --set simulation.sample_rate_Hz=1 --set simulation.settle_s=0 --duration 2 -o tiny.h5
stderr_has "radau5 took more than 1000000 steps between two output times"
stderr_has "with simulation.rtol = 1e-12 and simulation.atol = 1e-20: loosen them"
[ -e tiny.h5 ] && fail "tiny.h5 written after a refusal"

# --- bad input
printf '[inertia]\nworm_mass_kg = heavy\n' > bad.ini
expect 66 "missing parameter file" -- "$G" simulate --params nope.ini -o x.h5
stderr_has "cannot open 'nope.ini'"
expect 78 "malformed parameter file" -- "$G" simulate --params bad.ini -o x.h5
stderr_has "bad.ini:2: inertia.worm_mass_kg: 'heavy' is not a number"
expect 78 "unknown --set key" -- "$G" simulate --set gearbox.colour=red -o x.h5
stderr_has "unknown parameter 'gearbox.colour'"
expect 78 "negative mass" -- "$G" simulate --set inertia.worm_mass_kg=-0.8 -o x.h5
stderr_has "inertia.worm_mass_kg = -0.8 kg is outside [0.001, 10000] kg"
expect 66 "missing mesh surface" -- "$G" simulate --set stiffness.mesh_surface=/nonexistent/k.csv -o x.h5
expect 64 "no output" -- "$G" simulate
expect 64 "bad --speed-rpm" -- "$G" simulate --speed-rpm fast -o x.h5
stderr_has "--speed-rpm: 'fast' is not a number"
expect 64 "bad --integrator" -- "$G" simulate --integrator euler -o x.h5
expect 64 "--set without =" -- "$G" simulate --set friction.mu -o x.h5
expect 64 "unknown option" -- "$G" simulate --colour -o x.h5
expect 64 "stray argument" -- "$G" simulate extra -o x.h5
expect 64 "option without its value" -- "$G" simulate -o
expect 73 "output folder missing" -- "$G" simulate --duration 0.01 -o nodir/x.h5
[ -e x.h5 ] && fail "x.h5 written by a failed run"
no_debris

# --- the default parameter file can be redirected
sed 's/^mu = 0.05/mu = 0.0 /' "${GB_SOURCE_DIR:-/nonexistent}/datasets/worm-gear.ini" > env.ini 2>/dev/null &&
    sed -i "s|^mesh_surface = mesh-stiffness.csv|mesh_surface = ${GB_SOURCE_DIR:-}/datasets/mesh-stiffness.csv|" env.ini &&
    { GEARBENCH_PARAMS=$T/env.ini expect 0 "GEARBENCH_PARAMS" -- "$G" simulate --duration 0.05 -o sim.h5
      stderr_has "efficiency 1.000"; }

# --- help
expect 0 "--help" -- "$G" simulate --help
grep -q "example" out || grep -q "Example" out || fail "--help has no example"
grep -q -- "--speed-rpm" out || fail "--help lacks --speed-rpm"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all simulate checks passed"
