#!/usr/bin/env bash
# End-to-end `gearbench orders`: from a TSA recording (`tsa -o`), from a time
# recording with --tach, --max-order, the phases of known components (relative
# between channels, so independent of where the angle grid starts), and the exit
# codes of bad input (64 not angle-domain / bad option, 65 partial revolution or
# NaN, 66 missing file).
source "$(dirname "$0")/lib.sh"

"$PY" "$HERE/angle_make_data.py" . || { echo "FAIL: cannot make the inputs" >&2; exit 1; }

expect 0 "tsa -o" -- "$G" tsa rec.h5 --tach tach_worm --json -o tsa.h5
cp out tsa.json
expect 0 "orders of a TSA recording" -- "$G" orders tsa.h5 --json
check "JSON form, index and orders equal tsa's, phases in degrees" "
t = json.load(open('tsa.json'))
assert sorted(d['channels']) == ['acc_worm_x', 'acc_worm_y']
x, y = d['channels']['acc_worm_x'], d['channels']['acc_worm_y']
assert len(x['orders']) == 512 and len(x['phase_deg']) == 512
assert x['samples_per_rev'] == 1024 and x['revolutions'] == 1
for n in ('acc_worm_x', 'acc_worm_y'):
    assert d['channels'][n]['index'] == t['channels'][n]['index']
    assert max(abs(a - b) for a, b in zip(d['channels'][n]['orders'], t['channels'][n]['orders'])) < 1e-12
# x = 1.5 cos(th + 0.3) + 0.4 cos(2 th), y = 0.7 cos(th - 1) + 0.4 cos(2 th + 0.5)
w = lambda a: (a + 180.0) % 360.0 - 180.0
assert abs(w(x['phase_deg'][1] - y['phase_deg'][1] - math.degrees(1.3))) < 0.5, (x['phase_deg'][1], y['phase_deg'][1])
assert abs(w(x['phase_deg'][2] - y['phase_deg'][2] + math.degrees(0.5))) < 0.5
assert all(-180.0 <= p <= 180.0 for p in x['phase_deg'])"

expect 0 "--max-order 5" -- "$G" orders tsa.h5 --max-order 5 --channels acc_worm_y --json
check "six orders of one channel" "
assert list(d['channels']) == ['acc_worm_y']
c = d['channels']['acc_worm_y']
assert len(c['orders']) == 6 and len(c['phase_deg']) == 6 and abs(c['orders'][1] / 0.7 - 1) < 3e-3"
expect 0 "--mesh-order 2" -- "$G" orders tsa.h5 --mesh-order 2 --json
check "index at order 2" "
c = d['channels']['acc_worm_x']
assert c['index'] == c['orders'][2]"

expect 0 "orders from a time recording (--tach)" -- "$G" orders rec.h5 --tach tach_worm --json
check "same as through tsa -o" "
t = json.load(open('tsa.json'))
for n in ('acc_worm_x', 'acc_worm_y'):
    assert d['channels'][n]['index'] == t['channels'][n]['index']
    assert d['channels'][n]['revolutions'] == t['revolutions']"

expect 0 "text output" -- "$G" orders tsa.h5 --max-order 2
grep -q "^channel 'acc_worm_x': 1 revolutions of 1024 samples" out && grep -qE "^ +2 +0\.4" out \
    && pass "text tables" || fail "text tables: $(cat out)"

# --- failures
expect 64 "time recording without --tach" -- "$G" orders rec.h5
stderr_has "angle-domain"
expect 65 "partial revolution" -- "$G" orders angle_bad.h5
stderr_has "whole revolutions"
expect 65 "NaN in an angle-domain channel" -- "$G" orders angle_nan.h5
stderr_has "NaN"
expect 64 "bad --max-order" -- "$G" orders tsa.h5 --max-order -1
expect 64 "-o does not apply" -- "$G" orders tsa.h5 -o x.h5
expect 64 "--ppr without --tach" -- "$G" orders tsa.h5 --ppr 25
expect 64 "unknown channel" -- "$G" orders tsa.h5 --channels nope
stderr_has "nope"
expect 64 "--mesh-order above S/2" -- "$G" orders tsa.h5 --mesh-order 600
expect 66 "missing file" -- "$G" orders nothere.h5
expect 0 "--help" -- "$G" orders --help
grep -q "^usage: gearbench orders" out && pass "usage text" || fail "usage text"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
