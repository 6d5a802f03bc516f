#!/usr/bin/env bash
# End-to-end: the model on a run-up (simulate --speed-profile / --torque-profile,
# docs/model.md "Speed and torque laws") and the Campbell diagram (docs/campbell.md).
# - the constant-speed simulate is the previous build's to the bit (the CSV of
#   simulate_constant_ref.csv, written by the build before the laws existed, on CVODE);
# - a ramp's tach: its rising edges at the closed-form times (the motor angle
#   w0 t + a t^2 / 2 inverted), the theta_worm channel on the closed form;
# - a profile file read and interpolated (the same closed form per segment);
# - the model's run-up through its theta_g mode: the mesh-order amplitude of the gear's
#   angular acceleration, computed here from the tach and theta_gear with numpy/scipy
#   (runup_peak.py), peaks at campbell's crossing speed shifted by the sweep's lag,
#   within the tolerance derived below from the sweep rate and the damping;
# - campbell's crossings against rpm = 60 f / k from `modes --json`; its outputs;
# - failure paths with their messages and exit codes.
source "$(dirname "$0")/lib.sh"
export GEARBENCH_DATA_DIR="${GB_SOURCE_DIR:-$HERE/../..}/datasets"

# ---- the constant-speed simulate, bit for bit ------------------------------------------
# The reference was written by CVODE, the default integrator then: the comparison pins it
# (radau5, the default since, differs within its and CVODE's tolerances, not to the bit).
expect 0 "constant-speed simulate (reference settings)" -- \
    "$G" simulate --duration 0.02 --set simulation.sample_rate_Hz=5120 \
    --set simulation.integrator=cvode -o ref.csv --quiet
# (the CSV's checksum lines, added later, cover the path line: left out with it)
grep -v -e '^# meta mesh_stiffness = ' -e '^# checksum = ' -e '^# gearbench-crc32 = ' ref.csv > ref_nopath.csv
if cmp -s ref_nopath.csv "$HERE/simulate_constant_ref.csv"; then
    pass "constant-speed simulate identical to the reference (cmp)"
else
    fail "constant-speed simulate differs from simulate_constant_ref.csv: $(cmp ref_nopath.csv "$HERE/simulate_constant_ref.csv")"
fi
expect 0 "operation.speed_profile = none is the constant case" -- \
    "$G" simulate --duration 0.02 --set simulation.sample_rate_Hz=5120 \
    --set simulation.integrator=cvode \
    --set operation.speed_profile=none --set operation.torque_profile= -o none.csv --quiet
cmp -s ref.csv none.csv && pass "no law: the same bytes" || fail "an empty law changed the output"

# ---- a ramp: the tach's edges at the closed-form times ---------------------------------
expect 0 "simulate a ramp 900 -> 2700 rpm in 1.5 s" -- \
    "$G" simulate --speed-profile ramp:900:2700:1.5 --duration 2 -o ramp.h5
stderr_has "at 900 -> 2700 rpm, 8 N m"
r=$("$PY" - <<'EOF'
import h5py, numpy as np
f = h5py.File("ramp.h5", "r")
ch = f["channels"]
fs = 25600.0
x = ch["tach_worm"][()]
ppr = int(ch["tach_worm"].attrs["ppr"])
meta = f["meta"].attrs
settle = float(meta["settle_s"])
assert meta["speed_profile"] == b"ramp:900:2700:1.5", meta["speed_profile"]
assert float(meta["speed_rpm"]) == 900 and float(meta["speed_rpm_end"]) == 2700
# closed form of the motor angle (rad) from the simulation's start, at record time t
w0, w1, T = 900 * np.pi / 30, 2700 * np.pi / 30, 1.5
a = (w1 - w0) / T
def phi(t):
    t = np.asarray(t, float)
    return w0 * settle + np.where(t < T, w0 * t + a * t * t / 2, w0 * T + a * T * T / 2 + w1 * (t - T))
t = np.arange(len(x)) / fs
# theta_worm (C_R = +1) is the closed form plus the vibration (micro-radians)
th = ch["theta_worm"][()]
dev = np.max(np.abs(th - phi(t)))
assert dev < 1e-4, dev
# rising edges at mid level, linearly interpolated
lv = 0.5 * (np.percentile(x, 1) + np.percentile(x, 99))
i = np.nonzero((x[:-1] < lv) & (x[1:] >= lv))[0]
te = (i + (lv - x[i]) / (x[i + 1] - x[i])) / fs
# the times: solve phi(t_k) = phi(t_0) + 2 pi k / ppr in closed form (the first edge
# sets the tape's phase)
ang0 = phi(te[0])
k = np.arange(len(te))
target = ang0 + 2 * np.pi * k / ppr - w0 * settle
tk = np.where(target < w0 * T + a * T * T / 2,
              (-w0 + np.sqrt(w0 * w0 + 2 * a * target)) / a,
              T + (target - w0 * T - a * T * T / 2) / w1)
# every pulse there: as many edges as the closed form's angle holds pulses
n_want = int((phi(t[-1]) - ang0) / (2 * np.pi / ppr)) + 1
assert abs(len(te) - n_want) <= 1, (len(te), n_want)
# a linear interpolation across a band-limited edge a few samples long times it to a
# fraction of a sample (the vibration, ~1e-6 rad, is far below): 0.25 sample at most,
# and no drift (the mean error 0.05 sample)
err = np.abs(tk - te)
assert err.max() < 0.25 / fs, err.max() * fs
assert abs(np.mean(tk - te)) < 0.05 / fs, np.mean(tk - te) * fs
print("ok %d edges at the closed-form times within %.3f sample (mean %.4f), theta_worm within %.2g rad"
      % (len(te), err.max() * fs, np.mean(tk - te) * fs, dev))
EOF
)
case "$r" in ok*) pass "ramp: ${r#ok }";; *) fail "ramp tach against the closed form: $r";; esac

# ---- a profile file: read and interpolated linearly ------------------------------------
printf 'time_s,rpm\n# up, dwell, down\n0,1200\n0.5,1800\n1.0,1800\n1.4,1000\n' > prof.csv
expect 0 "simulate a CSV speed profile and a torque ramp" -- \
    "$G" simulate --speed-profile prof.csv --torque-profile ramp:4:10:1.4 --duration 1.6 -o prof.h5
stderr_has "at 1200 -> 1000 rpm, 4 -> 10 N m"
r=$("$PY" - <<'EOF'
import h5py, numpy as np
f = h5py.File("prof.h5", "r")
th = f["channels"]["theta_worm"][()]
settle = float(f["meta"].attrs["settle_s"])
t = np.arange(len(th)) / 25600.0
tp = np.array([0, 0.5, 1.0, 1.4]); vp = np.array([1200, 1800, 1800, 1000]) * np.pi / 30
# numerical integral of the linear interpolant (np.interp, ends held) on a fine grid
tt = np.linspace(0, t[-1], 400001)
w = np.interp(tt, tp, vp)
phi = vp[0] * settle + np.concatenate([[0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(tt))])
dev = np.max(np.abs(th - np.interp(t, tt, phi)))
assert dev < 1e-4, dev
assert float(f["meta"].attrs["torque_Nm"]) == 4 and float(f["meta"].attrs["torque_Nm_end"]) == 10
print("ok theta_worm within %.2g rad of the interpolated profile's integral" % dev)
EOF
)
case "$r" in ok*) pass "profile: ${r#ok }";; *) fail "profile against np.interp: $r";; esac

# ---- the run-up through a mode ---------------------------------------------------------
# A gear inertia of 0.2 kg m^2 puts the theta_g mode at 101 Hz, crossed by the mesh
# order (Z_w = 1) at 6060 rpm; beta = 6e-5 s gives it a damping ratio of 0.019; mu = 0
# so that the symmetric problem `modes` solves is the model's exact linearisation (with
# the paper's mu = 0.05 the friction's non-symmetric stiffness mu k t v^T moves the
# resonance 0.4 % below it: docs/campbell.md).
M="--set inertia.gear_inertia_kgm2=0.2 --set damping.alpha_per_s=0 --set damping.beta_s=6e-5 --set friction.mu=0"
expect 0 "campbell: the mesh order's crossing" -- "$G" campbell --rpm 5000:7000 --harmonics 1 $M --json
cp out campbell.json
expect 0 "modes at the same operating point" -- "$G" modes $M --json
cp out modes.json
T_RAMP=8
expect 0 "run-up 5000 -> 7000 rpm in $T_RAMP s" -- "$G" simulate $M --integrator radau5 \
    --speed-profile ramp:5000:7000:$T_RAMP --duration $T_RAMP -o up.h5 --quiet
expect 0 "coast-down 7000 -> 5000 rpm in $T_RAMP s" -- "$G" simulate $M --integrator radau5 \
    --speed-profile ramp:7000:5000:$T_RAMP --duration $T_RAMP -o down.h5 --quiet
"$PY" "$HERE/runup_peak.py" up.h5 --order 1 --json > up.json || fail "runup_peak.py up.h5"
"$PY" "$HERE/runup_peak.py" down.h5 --order 1 --json > down.json || fail "runup_peak.py down.h5"
r=$("$PY" - "$T_RAMP" <<'EOF'
import json, math, sys
T = float(sys.argv[1])
c = json.load(open("campbell.json")); m = json.load(open("modes.json"))
x = [k for k in c["crossings"] if k["harmonic"] == 1 and k["mode"] == 1]
assert len(x) == 1, c["crossings"]
x = x[0]
f = m["modes"][0]["frequency_hz"]; zeta = m["modes"][0]["damping_ratio"]
assert abs(x["rpm"] - 60 * f) < 1e-9 * x["rpm"], (x["rpm"], 60 * f)
up = json.load(open("up.json"))["peak_rpm"]; down = json.load(open("down.json"))["peak_rpm"]
# The tolerance, from the sweep rate and the damping. Near resonance the complex
# amplitude A of a mode of decay rate G = zeta w_n (time constant tau = 1 / G) obeys
# A' = -(G + i D(t)) A + F, D the detuning; its slow-sweep solution
# A = F / (G + i D) + i D' F / (G + i D)^3 + ... puts the peak of |A| where
# D = 2 D' / G: the response peaks late by 2 tau of sweep, a speed shift
# s = 2 (rpm rate) tau, up on a run-up and down on a coast-down. The next term is
# smaller by the sweep parameter kappa = (excitation frequency rate) tau / (zeta f_n),
# so the measured peak must sit at crossing +- s within s (2 kappa) (+ 1 rpm for the
# peak's parabola through blocks 2.5 rpm apart).
rate = 2000.0 / T                         # rpm / s of the worm (order 1: Hz rate = rate / 60)
tau = 1 / (zeta * 2 * math.pi * f)
s = 2 * rate * tau
kappa = (rate / 60) * tau / (zeta * f)
tol = s * 2 * kappa + 1.0
cr = x["rpm"]
assert abs(up - (cr + s)) < tol, ("run-up", up, cr, s, tol)
assert abs(down - (cr - s)) < tol, ("coast-down", down, cr, s, tol)
# the lag is the sweep's: the two peaks straddle the crossing
assert down < cr < up, (down, cr, up)
print("ok crossing %.2f rpm (f %.3f Hz, zeta %.4f); peaks up %.2f, down %.2f rpm; lag 2 rate tau = %.2f rpm, "
      "tolerance %.2f rpm (kappa %.3f); up-down mean %.2f rpm (%.3f %%)"
      % (cr, f, zeta, up, down, s, tol, kappa, (up + down) / 2, 100 * ((up + down) / 2 / cr - 1)))
EOF
)
case "$r" in ok*) pass "run-up through the theta_g mode: ${r#ok }";; *) fail "run-up peak: $r";; esac

# ---- campbell: closed-form crossings and outputs ---------------------------------------
expect 0 "campbell over the shipped gearbox" -- "$G" campbell --rpm 600:30000 --orders 2.5,40 --json
cp out cs.json
expect 0 "modes of the shipped gearbox" -- "$G" modes --json
cp out ms.json
r=$("$PY" - <<'EOF'
import json
c = json.load(open("cs.json")); m = json.load(open("ms.json"))
f = [x["frequency_hz"] for x in m["modes"]]
lines = [(1, 1), (2, 2), (3, 3), (2.5, 0), (40, 0)]
assert [(l["order"], l["harmonic"]) for l in c["lines"]] == lines, c["lines"]
want = sorted((60 * fj / k, k, j + 1) for k, _ in lines for j, fj in enumerate(f) if 600 <= 60 * fj / k <= 30000)
got = sorted((x["rpm"], x["order"], x["mode"]) for x in c["crossings"])
assert len(got) == len(want), (got, want)
for (r1, k1, j1), (r2, k2, j2) in zip(got, want):
    assert k1 == k2 and j1 == j2 and abs(r1 / r2 - 1) < 1e-12, (r1, r2)
assert c["depends_on"] == "torque" and c["torque_varies"] is False
assert len(c["rpm"]) == 201 and c["rpm"][0] == 600 and c["rpm"][-1] == 30000
print("ok %d crossings at 60 f / k" % len(got))
EOF
)
case "$r" in ok*) pass "campbell: ${r#ok }";; *) fail "campbell closed form: $r";; esac
expect 0 "campbell text" -- "$G" campbell --rpm 600:30000
grep -q "crossings (order rpm / 60 = f_mode)" out && grep -q "22980.07" out \
    && pass "text lists the third mesh harmonic crossing theta_g at 22980.07 rpm" || fail "text: $(cat out)"
expect 0 "campbell -o csv" -- "$G" campbell --rpm 600:30000 --orders 40 -o c.csv
head -1 c.csv | grep -q '^order,harmonic,mode,dof,rpm,frequency_hz,damping_ratio,torque_Nm$' \
    && [ "$(($(wc -l < c.csv) - 1))" -eq "$("$PY" -c "import json; print(len(json.load(open('cs.json'))['crossings']) - sum(1 for x in json.load(open('cs.json'))['crossings'] if x['order'] == 2.5))")" ] \
    && pass "csv: one row per crossing" || fail "csv: $(cat c.csv)"
expect 0 "campbell -o html" -- "$G" campbell --rpm 600:30000 --orders 40 -o c.html
grep -q '<svg' c.html && grep -q 'Campbell diagram' c.html && grep -q 'crossing-table' c.html \
    && ! grep -q 'http://\|https://' <(grep -v 'xmlns' c.html) \
    && pass "html: the diagram (SVG) and the crossings' table, no network reference" || fail "html page"
expect 0 "campbell with the run-up's laws" -- "$G" campbell --rpm 600:3000 --orders 40 \
    --speed-profile ramp:600:3000:10 --torque-profile ramp:0.5:12:10 --set damping.beta_s=1e-5 --json
check "the torque follows the laws: 0.5 + 11.5 (rpm - 600) / 2400" \
    "assert d['torque_varies'] is True
assert all(abs(t - (0.5 + 11.5 * (r - 600) / 2400)) < 1e-9 for r, t in zip(d['rpm'], d['torque_Nm']))
assert d['modes'][0]['frequency_hz'][-1] > d['modes'][0]['frequency_hz'][0] + 5
assert d['crossings'] and all(abs(x['order'] * x['rpm'] / 60 - x['frequency_hz']) < 1e-9 * x['frequency_hz'] for x in d['crossings'])"

# ---- failure paths -----------------------------------------------------------------------
expect 64 "a ramp without its duration" -- "$G" simulate --speed-profile ramp:600:3000 -o x.h5
stderr_has "--speed-profile: 'ramp:600:3000' is not ramp:RPM0:RPM1:SECONDS"
expect 64 "a ramp with a word" -- "$G" simulate --torque-profile ramp:1:a:2 -o x.h5
stderr_has "--torque-profile: 'ramp:1:a:2' is not ramp:NM0:NM1:SECONDS"
expect 64 "a ramp of zero seconds" -- "$G" simulate --speed-profile ramp:600:3000:0 -o x.h5
stderr_has "duration 0 s must be > 0"
expect 78 "a ramp from 0 rpm" -- "$G" simulate --speed-profile ramp:0:3000:1 -o x.h5
stderr_has "RPM0: speed 0 rpm is outside (0, 30000] rpm"
expect 78 "a ramp to -100 rpm" -- "$G" simulate --speed-profile ramp:600:-100:1 -o x.h5
stderr_has "RPM1: speed -100 rpm is outside"
printf 'time_s,rpm\n0,1000\n1,2000\n1,2500\n' > bad.csv
expect 65 "a profile with a repeated time" -- "$G" simulate --speed-profile bad.csv -o x.h5
stderr_has "bad.csv:4: time 1 s is not after the previous 1 s (the times must increase)"
printf '0,1000\n2,2000\n1.5,2500\n' > bad2.csv
expect 65 "a profile going back in time" -- "$G" simulate --speed-profile bad2.csv -o x.h5
stderr_has "bad2.csv:3: time 1.5 s is not after the previous 2 s"
printf '0,1000\n1,-3\n' > bad3.csv
expect 65 "a profile with a negative speed" -- "$G" simulate --speed-profile bad3.csv -o x.h5
stderr_has "bad3.csv:2: speed -3 rpm is outside (0, 30000] rpm"
expect 66 "a profile that is not there" -- "$G" simulate --speed-profile nothere.csv -o x.h5
stderr_has "operation.speed_profile: cannot open 'nothere.csv'"
expect 64 "a law and its constant" -- "$G" simulate --speed-profile ramp:600:3000:1 --speed-rpm 900 -o x.h5
stderr_has "--speed-profile and --speed-rpm: give the law or the constant, not both"
expect 78 "a speed law with a ripple" -- "$G" simulate --speed-profile ramp:600:3000:1 \
    --set operation.speed_ripple_pct=1 --set operation.speed_ripple_hz=5 -o x.h5
stderr_has "speed_ripple_pct and speed_profile are both set"
expect 78 "--set a bad ramp" -- "$G" simulate --set operation.speed_profile=ramp:1 -o x.h5
stderr_has "operation.speed_profile: 'ramp:1' is not ramp:RPM0:RPM1:SECONDS"
[ ! -e x.h5 ] && pass "no output left by a refused run" || fail "x.h5 left behind"
expect 64 "campbell without --rpm" -- "$G" campbell
stderr_has "no speed range: give --rpm A:B"
expect 64 "campbell --rpm 0:3000" -- "$G" campbell --rpm 0:3000
stderr_has "--rpm: '0:3000': need 0 < A < B <= 30000 rpm"
expect 64 "campbell --rpm -600:3000" -- "$G" campbell --rpm -600:3000
stderr_has "need 0 < A < B"
expect 64 "campbell --rpm 3000:600" -- "$G" campbell --rpm 3000:600
expect 64 "campbell --rpm 600" -- "$G" campbell --rpm 600
stderr_has "--rpm: '600' is not A:B"
expect 64 "campbell --orders 0" -- "$G" campbell --rpm 600:3000 --orders 1,0
stderr_has "--orders: '0' is not an order in (0, 10000]"
expect 64 "campbell without lines" -- "$G" campbell --rpm 600:3000 --harmonics 0
stderr_has "no order lines"
expect 64 "campbell: a torque law alone" -- "$G" campbell --rpm 600:3000 --torque-profile ramp:2:12:10
stderr_has "a torque law without a speed law gives no torque per speed"
expect 64 "campbell -o .txt" -- "$G" campbell --rpm 600:3000 -o c.txt
stderr_has "written as .json, .csv or .html"
expect 73 "campbell -o into a missing folder" -- "$G" campbell --rpm 600:3000 -o no/such/dir/c.json

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all run-up and campbell checks passed"
