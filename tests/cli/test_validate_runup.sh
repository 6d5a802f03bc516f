#!/usr/bin/env bash
# `gearbench validate` with a run-up test (check 3, docs/validate.md): a bench that is
# the model itself over a ramp passes (exit 0, the summary's check-3 table, --json's
# runup_tests), a softer gear bearing on the bench moves the 2x resonance and fails
# (exit 1, everything written); the report's Campbell diagram and results.json's crossings
# (the model's at its modes' speeds, the bench's resonance beside them); a run-up test
# with a steady recording exits 65, a bad check-3 tolerance or key exits 78 naming the line.
source "$(dirname "$0")/lib.sh"
export GB_NO_PROGRESS=1
SETS=(--set damping.beta_s=1e-4 --set inertia.gear_inertia_kgm2=0.3 --set simulation.sample_rate_Hz=12800)
"$G" simulate "${SETS[@]}" --speed-profile ramp:1200:4000:4 --duration 4 --torque-nm 8 -o self.h5 2>err ||
    fail "simulate: $(cat err)"
"$G" simulate "${SETS[@]}" --set stiffness.bearing_gear_y_N_per_m=5e7 --speed-profile ramp:1200:4000:4 \
    --duration 4 --torque-nm 8 -o soft.h5 2>err || fail "simulate soft: $(cat err)"
"$G" simulate "${SETS[@]}" --speed-rpm 2400 --duration 1.5 --torque-nm 8 -o steady.h5 2>err ||
    fail "simulate steady: $(cat err)"
camp() {   # camp NAME RECORDING [lines...]: a run-up campaign
    local name=$1 rec=$2
    shift 2
    { printf '[campaign]\n'; for l in "$@"; do printf '%s\n' "$l"; done
      printf '[pairs]\nbearing_worm_y = bearing_worm_y\nbearing_gear_y = bearing_gear_y\n'
      printf '[test ru]\nrecording = %s\nkind = runup\ngear_torque_Nm = 8\n' "$rec"; } > "$name.ini"
}
camp self self.h5
expect 0 "the model as its own run-up bench" -- "$G" validate self.ini "${SETS[@]}" -o out_self
grep -q "^check 3 run-up" out && grep -q "^ru .* 6/6 .* pass$" out || fail "summary table: $(cat out)"
grep -q "bearing_gear_y 2x: correlation 1.000; bench 25[0-9][0-9] rpm, model 25[0-9][0-9] rpm (speed [+-]0.0 %" out ||
    fail "summary's peak line: $(cat out)"
[ -s out_self/report.html ] && grep -q 'id="check3"' out_self/report.html && grep -q 'id="runup-maps-0"' out_self/report.html ||
    fail "report.html has no check-3 section"
# the Campbell diagram of the run-up (docs/validate.md "Check 3"): the figure over the bench's
# rpm-frequency map and its crossings' table in the report; in results.json the 2x and 3x
# mesh lines cross the gear torsion mode where `gearbench modes` puts it (rpm = 60 f / k,
# to 1e-9), and at the 2x crossing the map's resonance bin holds the speed where the order
# cut peaks (check 3's own 2536 rpm: within half the map's bin), above the crossing by the
# run-up's lag (the response peaks after the crossing, docs/campbell.md); the same
# crossings and bench speeds as `campbell --recording` on the same recording and channel
grep -q 'id="runup-campbell-0"' out_self/report.html && grep -q 'id="runup-crossings-0"' out_self/report.html &&
    grep -q 'Campbell diagram over the bench map of bearing_gear_y' out_self/report.html &&
    grep -q '<td>mesh x2 (order 2)</td>' out_self/report.html || fail "report.html has no Campbell diagram or crossings"
expect 0 "modes at 8 N m" -- "$G" modes "${SETS[@]}" --torque-nm 8 --json
F1=$("$PY" -c "import json; d=json.load(open('out')); print(repr(d['modes'][0]['frequency_hz']))")
expect 0 "campbell --recording on the run-up" -- "$G" campbell --recording self.h5 --tach tach_worm \
    --channel bearing_gear_y "${SETS[@]}" --torque-nm 8 --json
mv out cmd.json
cp out_self/results.json out
check "results.json: the Campbell crossings at the modes' speeds, the bench resonance in its bin" "
f1 = $F1
assert 80 < f1 < 85, f1
r = d['runup_tests'][0]
cb = r['campbell']
assert cb['channel'] == 'bearing_gear_y' and cb['torque_Nm'] == 8 and not cb['torque_varies'], cb['channel']
assert abs(cb['modes_hz'][0] / f1 - 1) < 1e-12, cb['modes_hz']
assert [l['harmonic'] for l in cb['lines']] == [1, 2, 3]
lo, hi = cb['rpm']
assert 1200 <= lo < 1600 and 3600 < hi <= 4000, cb['rpm']
xs = {x['harmonic']: x for x in cb['crossings'] if x['mode'] == 1}
assert sorted(xs) == [2, 3], cb['crossings']
for h, x in xs.items():
    assert abs(x['rpm'] / (60 * f1 / h) - 1) < 1e-9 and x['dof'] == 'theta_g', x
x = xs[2]
(b,) = x['bench']
cut = [c for c in r['cuts'] if c['bench'] == 'bearing_gear_y' and c['multiple'] == 2][0]
step = cb['rpm_step']
assert b['channel'] == 'bearing_gear_y' and b['found'] and b['local_maximum'] and b['prominence_db'] > 3, b
assert abs(b['rpm'] - cut['exp_peak_rpm']) <= 0.5 * step, (b['rpm'], cut['exp_peak_rpm'], step)
lag = cut['exp_peak_rpm'] - x['rpm']
assert 0 < lag < 0.05 * x['rpm'] and 0 < b['rpm'] - x['rpm'] <= lag + 0.5 * step, (b['rpm'], x['rpm'], lag)
assert abs(b['frequency_hz'] - 2 * b['rpm'] / 60) < 1e-9
c = json.load(open('cmd.json'))
cx = [(y['harmonic'], y['mode'], y['rpm'], y['bench'][0]['rpm'], y['bench'][0]['amplitude']) for y in c['crossings']]
rx = [(y['harmonic'], y['mode'], y['rpm'], y['bench'][0]['rpm'], y['bench'][0]['amplitude']) for y in cb['crossings']]
assert cx == rx, (cx, rx)"
expect 0 "--json" -- "$G" validate self.ini "${SETS[@]}" --json --quiet -o out_self2
check "--json summary: runup_tests without arrays" "
assert d['summary']['runup_tests'] == 1 and d['summary']['pass']
r = d['runup_tests'][0]
assert r['speed_law_source'] == 'tach' and 'rpm' not in r and 'exp' not in r['cuts'][0]
c = [c for c in r['cuts'] if c['bench'] == 'bearing_gear_y' and c['multiple'] == 2][0]
assert c['peak_speed_difference'] < 1e-4 and abs(c['peak_ratio'] - 1) < 1e-3, c
assert d['tolerances']['runup_peak_speed_max'] == 0.05"

camp soft soft.h5
expect 1 "a softer gear bearing moves the resonance" -- "$G" validate soft.ini "${SETS[@]}" -o out_soft
grep -q "FAIL bearing_gear_y 2x: .* (speed -1[45]\.[0-9] %" out || fail "the moved peak: $(cat out)"
[ -s out_soft/results.json ] && [ -s out_soft/report.html ] || fail "outputs not written on a failed check"
cp out_soft/results.json out
check "the softer bench: its resonance leaves the model's 2x crossing's window (no peak there)" "
cb = d['runup_tests'][0]['campbell']
x = [x for x in cb['crossings'] if x['harmonic'] == 2 and x['mode'] == 1][0]
(b,) = x['bench']
assert b['found'] and not b['local_maximum'] and b['rpm'] == b['window_rpm'][0] and b['rpm'] < x['rpm'], (x['rpm'], b)"

# a run-up too short for the Campbell diagram's map (0.4 s: one frame of 4096 samples, one
# speed bin) but long enough for check 3 (five order-tracking windows; no gear tach, so
# no TE): check 3 judges, the diagram is left out with the reason (it is not judged)
"$G" simulate "${SETS[@]}" --speed-profile ramp:3500:4000:0.4 --duration 0.4 --torque-nm 8 -o short.h5 2>err ||
    fail "simulate short: $(cat err)"
camp short short.h5 "tach_gear = no_gear_tach"
expect 0 "a run-up too short for the Campbell map" -- "$G" validate short.ini "${SETS[@]}" -o out_short
cp out_short/results.json out
check "results.json: no Campbell diagram, the reason instead" "
cb = d['runup_tests'][0]['campbell']
assert list(cb) == ['note'] and 'has 1 speed bin' in cb['note'] and 'needs two or more' in cb['note'], cb
assert d['runup_tests'][0]['pass'] and len(d['runup_tests'][0]['cuts']) == 4"
grep -q "No Campbell diagram: run-up test &#39;ru&#39;: the rpm-frequency map of &#39;bearing_gear_y&#39; has 1 speed bin" \
    out_short/report.html || fail "report.html: no note for the missing Campbell diagram: $(grep -o 'No Campbell[^<]*' out_short/report.html)"
! grep -q 'id="runup-campbell-0"' out_short/report.html || fail "a Campbell figure without a map"

camp steady steady.h5
expect 65 "a run-up test with a steady recording" -- "$G" validate steady.ini "${SETS[@]}" -o out_steady
stderr_has "steady.ini:7: test 'ru' is declared a run-up but its worm tach 'tach_worm' measures a steady"
[ ! -e out_steady ] || fail "a refused run wrote out_steady/"

camp badtol self.h5 "[tolerances]" "runup_peak_ratio_max = 0.5"
expect 78 "runup_peak_ratio_max below 1" -- "$G" validate badtol.ini -o out_bad
stderr_has "badtol.ini:3: runup_peak_ratio_max: '0.5' is not 'none' or a number in [1, 1e+06]"
camp badord self.h5 "runup_orders = 1x,-2x"
expect 78 "a bad runup_orders" -- "$G" validate badord.ini -o out_bad
stderr_has "badord.ini:2: runup_orders: '1x,-2x'"
camp badlaw self.h5
sed -i 's/^kind = runup$/speed_profile = ramp:1200:x:4/' badlaw.ini
expect 78 "a bad speed_profile" -- "$G" validate badlaw.ini -o out_bad
stderr_has "badlaw.ini:7: test 'ru': speed_profile:"
[ ! -e out_bad ] || fail "a refused campaign wrote out_bad/"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all validate run-up CLI tests passed"
