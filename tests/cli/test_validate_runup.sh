#!/usr/bin/env bash
# `gearbench validate` with a run-up test (check 3, docs/validate.md): a bench that is
# the model itself over a ramp passes (exit 0, the summary's check-3 table, --json's
# runup_tests), a softer gear bearing on the bench moves the 2x resonance and fails
# (exit 1, everything written); a run-up test with a steady recording exits 65, a bad
# check-3 tolerance or key exits 78 naming the line.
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
