#!/usr/bin/env bash
# `gearbench fit` (docs/fit.md) on a campaign whose bench is the model itself
# (beta x 2): the refusals with their messages and exit codes (64: an unknown key with
# the nearest one, LO >= HI, a malformed spec, a start outside its bounds, bounds outside
# the key's range, a choice key, no --free, no -o; 66 a missing campaign), nothing
# written on error; a parameter with no effect on the objective (gearbox.module_mm,
# informative only) reported not identifiable with stderr null and kept at its start in
# params.ini; bounds respected by the transform when the truth lies outside them; the
# folder's files; --jobs 1 and --jobs 2 give the same fit.json (times aside).
# The recovery of known parameters is test_fit_slow.sh.
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/fit_campaign.sh"
export GB_NO_PROGRESS=1
make_fit_campaign c 1e-6 1e-12 cvode damping.beta_s=1e-3 || fail "building the campaign"
C=c/campaign.ini

expect 64 "unknown key" -- "$G" fit $C --free inertia.worm_mas_kg -o x
stderr_has "unknown parameter"
stderr_has "inertia.worm_mass_kg"
expect 64 "LO >= HI" -- "$G" fit $C --free damping.beta_s=1e-3:1e-4 -o x
stderr_has "must be below HI"
expect 64 "malformed bounds" -- "$G" fit $C --free damping.beta_s=1e-4 -o x
stderr_has "KEY=LO:HI"
expect 64 "start outside its bounds" -- "$G" fit $C --free damping.beta_s=1e-3:2e-3 -o x
stderr_has "is not inside its bounds"
expect 64 "bounds outside the physical range" -- "$G" fit $C --free friction.mu=0.01:2 -o x
stderr_has "physical range"
expect 64 "a choice cannot be fitted" -- "$G" fit $C --free friction.normal_force -o x
stderr_has "not a numeric parameter"
expect 64 "the same key twice" -- "$G" fit $C --free friction.mu --free friction.mu -o x
stderr_has "given twice"
expect 64 "no --free" -- "$G" fit $C -o x
expect 64 "no -o" -- "$G" fit $C --free friction.mu
expect 66 "missing campaign" -- "$G" fit nowhere.ini --free friction.mu -o x
[ ! -e x ] && pass "nothing written on error" || fail "x was written"

# beta bounded below its true value (1e-3): the fit stays inside the bound; module_mm
# has no effect on anything the checks compare
expect 0 "fit, 2 threads" -- "$G" fit $C --free damping.beta_s=4e-4:5.5e-4 --free gearbox.module_mm \
    --max-iter 3 --jobs 2 -o f2 --json
check "fit.json summary" "
p = d['parameters']
b, m = p['damping.beta_s'], p['gearbox.module_mm']
assert 4e-4 < b['value'] < 5.5e-4, b             # the truth, 1e-3, lies beyond hi
assert b['value'] > b['start'], b                 # moved towards it
assert m['identifiable'] is False and m['stderr'] is None, m
assert 'no effect' in m['reason'], m['reason']
assert m['calibrated'] == m['start'] == 3, m
assert d['objective']['residuals'] == d['objective']['te_residuals'] + d['objective']['shape_residuals'] + d['objective']['trend_residuals']
assert d['objective']['chi2'] < d['objective']['chi2_start']
assert len(d['cost_history']) == d['solver']['iterations'] + 1
"
for f in fit.json params.ini fit.html before/results.json before/report.html after/results.json after/report.html; do
    [ -s f2/$f ] || fail "f2/$f missing"
done
pass "fit.json, params.ini, fit.html, before/, after/"
"$PY" "$HERE/../support/check_report.py" f2/fit.html chart-1 > report.log 2>&1 \
    && pass "fit.html: self-contained, renders" || fail "fit.html: $(tail -3 report.log)"
[ -z "$(ls -A f2 | grep lock)" ] && pass "no lock files inside DIR" || fail "lock files in DIR: $(ls -A f2)"
"$PY" - <<'PYEOF' && pass "fit.json: parameters, correlation, singular values, evaluations" || fail "fit.json content"
import json
d = json.load(open('f2/fit.json'))
assert d['format'] == 'gearbench-fit' and d['schema_version'] == 1
keys = d['correlation']['keys']
assert keys == ['damping.beta_s', 'gearbox.module_mm']
assert d['correlation']['matrix'][0][0] == 1.0 and d['correlation']['matrix'][1][1] is None
sv = d['singular_values']
assert len(sv) == 2 and sv[0] > 0 and sv[1] == 0
assert all(e['kind'] in ('f', 'jacobian', 'final') and e['seconds'] > 0 for e in d['evaluations'])
assert sum(e['kind'] == 'final' for e in d['evaluations']) == 2
# the TE's weights, one per order 1..K and test (docs/fit.md "Weights"): the real and
# imaginary part of each order are two of the TE residuals, each weight a standard error
K = len(d['noise'][0]['te_orders_m'])
assert K > 0 and all(len(n['te_orders_m']) == K for n in d['noise']), d['noise']
assert 2 * K * len(d['noise']) == d['objective']['te_residuals'], (K, d['objective'])
assert all(0 < w < 1e-6 for n in d['noise'] for w in n['te_orders_m']), d['noise']
for k, v in d['parameters'].items():
    assert set(v) >= {'start', 'value', 'stderr', 'identifiable', 'reason', 'lo', 'hi', 'transform'}
    # the adequacy rule (docs/fit.md): above reduced chi2 4 nothing is identifiable, and
    # the reason says why
    if d['objective']['reduced_chi2'] > 4:
        assert v['identifiable'] is False, (k, v, d['objective'])
        assert k == 'gearbox.module_mm' or 'does not reproduce the bench' in v['reason'], v
PYEOF
"$PY" - <<'PYEOF' && pass "params.ini: every line within the reader's 198 characters" || fail "a long line in params.ini"
assert all(len(l.rstrip('\n')) <= 198 for l in open('f2/params.ini'))
PYEOF
grep -q "^beta_s = " f2/params.ini && grep -q "^module_mm = 3$" f2/params.ini \
    && pass "params.ini: beta fitted, module_mm at its start" || fail "params.ini: $(cat f2/params.ini)"
expect 0 "the calibrated params.ini loads" -- "$G" simulate --params f2/params.ini --duration 0.05 -o p.h5

expect 0 "fit, 1 thread" -- "$G" fit $C --free damping.beta_s=4e-4:5.5e-4 --free gearbox.module_mm \
    --max-iter 3 --jobs 1 -o f1 --quiet
"$PY" - <<'PYEOF' && pass "--jobs 1 = --jobs 2 (fit.json without times)" || fail "--jobs 1 and 2 differ"
import json
def strip(d):
    for e in d['evaluations']:
        e.pop('seconds')
    d.pop('seconds'); d.pop('jobs')
    return d
a, b = (strip(json.load(open(f + '/fit.json'))) for f in ('f1', 'f2'))
assert a == b
PYEOF
cmp -s f1/params.ini f2/params.ini && pass "params.ini identical" || fail "params.ini differs"
exit $((failures > 0))
