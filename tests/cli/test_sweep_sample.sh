#!/usr/bin/env bash
# `gearbench sweep --sample` (docs/uncertainty.md) on the shipped parameters (0.2 s per
# point): a Latin hypercube's points in sweep.json (one per stratum of each factor, the
# same for the same seed, others for another), its bands ordered (p5 <= p50 <= p95,
# inside [min, max]) and the mean and sd those of the points; Saltelli's design
# (--sobol) of N (d + 2) points whose inert factor (simulation.step_s: rk4's step,
# unused by radau5 and CVODE) gets S_i = S_Ti = 0 for every quantity while friction.mu
# carries the efficiency's variance; shards merged and a stopped run resumed give the unsharded
# files byte for byte, the bands only once the design is whole; the refusals (64 with
# the reason: malformed spec, SD <= 0, LO >= HI, N too small, a distribution leaving
# the key's range, integer and choice keys, option misuse; 78 an unknown key).
source "$(dirname "$0")/lib.sh"
export GB_NO_PROGRESS=1
same_dirs() {
    for f in sweep.json sweep.csv sweep.html; do
        cmp -s "$1/$f" "$2/$f" || { fail "$3: $f differs"; return 1; }
    done
    pass "$3: sweep.json, sweep.csv, sweep.html identical"
}

LHS=(--duration 0.2 --sample 8 --dist friction.mu=normal:0.05:0.005
     --dist operation.gear_torque_Nm=uniform:6:10)
expect 0 "LHS of 8 points" -- "$G" sweep "${LHS[@]}" --seed 5 -o lhs
stderr_has "8 of 8 points"
"$PY" - <<'EOF' && pass "LHS: strata, bands ordered, mean and sd of the points" || fail "LHS outputs"
import json, csv, math, statistics
d = json.load(open('lhs/sweep.json'))
assert d['design']['kind'] == 'lhs' and d['design']['samples'] == 8 and d['design']['seed'] == 5
assert [f['key'] for f in d['design']['factors']] == ['friction.mu', 'operation.gear_torque_Nm']
assert d['design']['factors'][0]['dist'] == 'normal:0.05:0.005'
assert d['grid']['axes'] == [] and d['grid']['points'] == 8
pts = d['points']
assert [p['index'] for p in pts] == list(range(8)) and all(p['status'] == 'ok' for p in pts)
T = [p['values']['operation.gear_torque_Nm'] for p in pts]
assert sorted(int((t - 6) / 4 * 8) for t in T) == list(range(8)), T      # one per stratum
# the normal's strata: Phi((mu - 0.05) / 0.005), one point per eighth
Phi = lambda x: 0.5 * math.erfc(-x / math.sqrt(2))
M = [p['values']['friction.mu'] for p in pts]
assert sorted(int(Phi((m - 0.05) / 0.005) * 8) for m in M) == list(range(8)), M
u = d['uncertainty']
assert u['points'] == 8 and u['failed'] == 0
assert set(u['quantities']) == {'index_tsa.bearing_%s_%s' % (b, x) for b in ('worm', 'gear')
                                for x in 'xyz'} | {'index_tsa.te', 'efficiency'}
for name, q in u['quantities'].items():
    b = q['band']
    assert b['n'] == 8 and 'sobol' not in q
    assert b['min'] <= b['p5'] <= b['p50'] <= b['p95'] <= b['max'], (name, b)
    key = name.split('.', 1)[1] if name != 'efficiency' else None
    ys = [p['index_tsa'][key] if key else p['efficiency'] for p in pts]
    assert abs(b['mean'] - statistics.fmean(ys)) <= 1e-12 * abs(b['mean'])
    assert abs(b['sd'] - statistics.stdev(ys)) <= 1e-9 * b['sd']
    assert b['min'] == min(ys) and b['max'] == max(ys)
    assert abs(b['p50'] - statistics.median(ys)) <= 1e-12 * abs(b['p50'])
# efficiency: (cos phi_n - mu tan lambda) / (cos phi_n + mu / tan lambda) over mu's +-6 SD
phi, lam = math.radians(20), math.atan(1 * 45.2 / (30 * 16))
eta = lambda mu: (math.cos(phi) - mu * math.tan(lam)) / (math.cos(phi) + mu / math.tan(lam))
e = u['quantities']['efficiency']['band']
assert eta(0.08) < e['min'] and e['max'] < eta(0.02), e
rows = list(csv.DictReader(open('lhs/sweep.csv')))
assert [float(r['friction.mu']) for r in rows] == M
html = open('lhs/sweep.html').read()
assert 'Uncertainty' in html and 'Percentile bands' in html
EOF

expect 0 "the same seed again" -- "$G" sweep "${LHS[@]}" --seed 5 --jobs 1 -o lhs2
same_dirs lhs lhs2 "same seed, 1 thread vs 2"
expect 0 "another seed" -- "$G" sweep "${LHS[@]}" --seed 6 -o lhs6
"$PY" - <<'EOF' && pass "another seed draws other points" || fail "seed 6 drew seed 5's points"
import json
a = json.load(open('lhs/sweep.json'))['points']
b = json.load(open('lhs6/sweep.json'))['points']
assert all(p['values'] != q['values'] for p, q in zip(a, b))
EOF

SOB=(--duration 0.2 --sample 8 --sobol --dist friction.mu=uniform:0.03:0.07
     --dist simulation.step_s=uniform:1e-6:1e-5)
expect 0 "Saltelli design, 8 x (2 + 2) points" -- "$G" sweep "${SOB[@]}" --seed 3 -o sob
stderr_has "32 of 32 points"
"$PY" - <<'EOF' && pass "Sobol: an inert factor gets S = ST = 0, mu carries the efficiency" || fail "Sobol outputs"
import json
d = json.load(open('sob/sweep.json'))
assert d['design']['kind'] == 'saltelli' and d['grid']['points'] == 32
pts = d['points']
A, B = pts[0:8], pts[8:16]
keys = ['friction.mu', 'simulation.step_s']
for i, key in enumerate(keys):
    AB = pts[(2 + i) * 8:(3 + i) * 8]
    for j in range(8):     # AB_i = A with factor i from B
        for k2 in keys:
            src = B[j] if k2 == key else A[j]
            assert AB[j]['values'][k2] == src['values'][k2]
u = d['uncertainty']
assert u['bootstrap'] == 200 and 'Saltelli' in u['estimator'] and 'Jansen' in u['estimator']
for name, q in u['quantities'].items():
    b, s = q['band'], q['sobol']
    assert b['n'] == 16 and b['p5'] <= b['p50'] <= b['p95'], (name, b)
    assert s['used'] == 8
    assert s['S']['simulation.step_s'] == 0 and s['ST']['simulation.step_s'] == 0, (name, s)
s = u['quantities']['efficiency']['sobol']
assert s['ST']['friction.mu'] > 0.5 and s['S']['friction.mu'] > 0.5, s
assert s['S_lo']['friction.mu'] <= s['S']['friction.mu'] <= s['S_hi']['friction.mu']
html = open('sob/sweep.html').read()
assert 'Sobol' in html and 'S_Ti' in html and html.count('<svg') >= 8
EOF

for i in 1 2; do
    expect 0 "design shard $i/2" -- "$G" sweep "${SOB[@]}" --seed 3 --shard "$i/2" -o "part$i"
done
"$PY" - <<'EOF' && pass "shards hold no bands" || fail "a shard has bands"
import json
for i in (1, 2):
    d = json.load(open('part%d/sweep.json' % i))
    assert 'uncertainty' not in d and len(d['points']) == 16
EOF
expect 0 "merge the design's shards" -- "$G" sweep --merge part1 part2 -o merged
same_dirs sob merged "merged shards = one run"

GEARBENCH_SWEEP_STOP_AFTER=5 expect 64 "a design stopped after 5 points" -- "$G" sweep "${SOB[@]}" --seed 3 --jobs 1 -o res
expect 0 "resumed" -- "$G" sweep "${SOB[@]}" --seed 3 --resume -o res
stderr_has "resumed: 5 points"
same_dirs sob res "resumed = uninterrupted"
GEARBENCH_SWEEP_STOP_AFTER=3 expect 64 "stopped again" -- "$G" sweep "${SOB[@]}" --seed 3 --jobs 1 -o res2
expect 65 "resume with another seed" -- "$G" sweep "${SOB[@]}" --seed 4 --resume -o res2
stderr_has "seed 3"

# ---- refusals -----------------------------------------------------------------------
refuse() {   # CODE MESSAGE-PART -- args...
    local code=$1 says=$2
    shift 3
    expect "$code" "refused: $says" -- "$G" sweep --duration 0.2 "$@" -o bad && stderr_has "$says"
}
refuse 64 "not normal:MEAN:SD or uniform:LO:HI" -- --sample 8 --dist friction.mu=gamma:1:2
refuse 64 "SD must be > 0" -- --sample 8 --dist friction.mu=normal:0.05:0
refuse 64 "SD must be > 0" -- --sample 8 --dist friction.mu=normal:0.05:-0.01
refuse 64 "LO must be < HI" -- --sample 8 --dist friction.mu=uniform:0.07:0.03
refuse 64 "LO must be < HI" -- --sample 8 --dist friction.mu=uniform:0.05:0.05
refuse 64 "two numbers" -- --sample 8 --dist friction.mu=normal:0.05
refuse 64 "at least 4 samples" -- --sample 2 --dist friction.mu=uniform:0.03:0.07
refuse 64 "at MEAN - 6 SD, outside the physical range" -- --sample 8 --dist friction.mu=normal:0.05:0.01
refuse 64 "friction.mu = 1.2 is outside [0, 1]" -- --sample 8 --dist friction.mu=uniform:0.5:1.2
refuse 64 "real-valued" -- --sample 8 --dist gearbox.gear_teeth=uniform:20:40
refuse 64 "no numeric range" -- --sample 8 --dist simulation.integrator=uniform:0:1
refuse 64 "sampled twice" -- --sample 8 --dist friction.mu=uniform:0.03:0.07 --dist friction.mu=uniform:0.03:0.05
refuse 64 "--dist needs --sample N" -- --dist friction.mu=uniform:0.03:0.07
refuse 64 "--sobol needs --sample N" -- --sobol --vary friction.mu=0,0.05
refuse 64 "nothing to sample" -- --sample 8
refuse 64 "give one or the other" -- --sample 8 --dist friction.mu=uniform:0.03:0.07 --vary damping.beta_s=1e-5,5e-4
refuse 64 "not a seed" -- --sample 8 --dist friction.mu=uniform:0.03:0.07 --seed -3
refuse 78 "unknown parameter" -- --sample 8 --dist friction.nu=uniform:0.03:0.07
expect 64 "--merge takes no --sample" -- "$G" sweep --merge part1 part2 --sample 8 -o bad
stderr_has "--sample"
[ ! -e bad ] && pass "nothing written by the refusals" || fail "a refusal wrote 'bad'"

[ "$failures" -eq 0 ] || { echo "$failures failure(s)"; exit 1; }
echo "all sweep --sample checks passed"
