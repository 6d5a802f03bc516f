#!/usr/bin/env bash
# End-to-end `gearbench validate` (docs/validate.md): a small campaign whose bench
# recordings are simulations of the model (written by `gearbench simulate` with another
# settling time) passes; results.json holds the fixed keys; --json, --tests, --jobs
# (serial and parallel write the same results.json), --no-report, --quiet, a second run
# into the same folder; report.html checked in headless Chromium by the report area's
# tests/support/check_report.py (every chart present, a real screenshot); a tolerance
# that cannot be met exits 1 after writing everything; and every bad input with its exit
# code (64 usage, 66 missing input, 73 cannot create, 78 bad campaign), leaving no output.
source "$(dirname "$0")/lib.sh"
SRC="${GB_SOURCE_DIR:-$(cd "$HERE/../.." && pwd)}"
export GB_NO_PROGRESS=1
stdout_has() { grep -qF -- "$1" out || fail "stdout lacks '$1': $(head -c 2000 out)"; }
no_output() { # no folder $1 and no $1.tmp.*
    [ ! -e "$1" ] || fail "'$1' was created"
    ! ls -d "$1".tmp.* >/dev/null 2>&1 || fail "temporary '$1.tmp.*' left behind"
}

# --- the model: the shipped gearbox with a smooth mesh stiffness surface (fast to
# integrate), at 12.8 kHz; 1.3 s recordings cover a gear revolution at 2100 rpm
awk 'BEGIN { print "pitch_fraction,delta_m,stiffness_N_per_m";
             for (i = 0; i < 24; i++) for (j = 1; j <= 10; j++) {
                 p = i / 24; k = 2e8 * (1 + 0.15 * cos(2 * 3.141592653589793 * p)) * (1 + 0.02 * j);
                 printf "%.17g,%.17g,%.17g\n", p, j * 1e-6, k } }' > surface.csv
sed -e 's/^mesh_surface = .*/mesh_surface = surface.csv/' -e 's/^sample_rate_Hz = .*/sample_rate_Hz = 12800/' \
    "$SRC/datasets/worm-gear.ini" > params.ini
grep -q '^mesh_surface = surface.csv' params.ini || fail "params.ini: mesh_surface not replaced"
mkdir -p bench
for t in 2100:4 2400:4 2400:12; do
    rpm=${t%%:*}; nm=${t##*:}
    "$G" simulate --params params.ini --speed-rpm "$rpm" --torque-nm "$nm" --duration 1.3 \
        --set simulation.settle_s=0.137 --quiet -o "bench/${rpm}rpm_${nm}Nm.h5" 2>err \
        || fail "simulate $rpm rpm $nm N m: $(cat err)"
done

campaign() { # campaign FILE [extra [campaign] lines] [extra sections]
    {
        printf '[campaign]\nname = cli test\nparams = params.ini\nsamples_per_rev = 512\n%b' "${2:-}"
        printf '[pairs]\n'
        for b in worm gear; do for d in x y z; do printf 'bearing_%s_%s = bearing_%s_%s\n' $b $d $b $d; done; done
        for t in 2100:4 2400:4 2400:12; do
            rpm=${t%%:*}; nm=${t##*:}
            printf '[test %srpm_%sNm]\nrecording = bench/%srpm_%sNm.h5\nworm_speed_rpm = %s\ngear_torque_Nm = %s\n' \
                "$rpm" "$nm" "$rpm" "$nm" "$rpm" "$nm"
        done
        printf '%b' "${3:-}"
    } > "$1"
}
campaign good.ini

# --- help
expect 0 "validate --help" -- "$G" validate --help
stdout_has "usage: gearbench validate CAMPAIGN -o DIR"
stdout_has "gearbench validate datasets/campaign/campaign.ini -o out/demo"
stdout_has "te_magnitude_ratio_max"

# --- the good campaign
expect 0 "validate a sim-as-bench campaign" -- "$G" validate good.ini -o res
stdout_has "campaign 'cli test' (good.ini): 3 tests, 6 pairs -> res"
stdout_has "result: PASS (39 checks)"   # with the speed and torque check of each test
stdout_has "index_rises_with_speed   holds / holds"
stdout_has "y_largest                holds / holds"
stdout_has "friction_x_not_z         cannot tell / holds"
for f in results.json report.html tests.csv check2.csv trends.csv te_tsa.csv; do
    [ -s "res/$f" ] || fail "res/$f missing"
done
no_output res.tmp
"$PY" - <<'EOF' || fail "results.json content"
import json, math
d = json.load(open('res/results.json'))
assert d['schema_version'] == 1
assert d['summary'] == {'pass': True, 'checks': 39, 'failed': 0, 'tests': 3, 'tests_failed': 0, 'series': 2}, d['summary']
names = [t['name'] for t in d['tests']]
assert names == ['2100rpm_4Nm', '2400rpm_4Nm', '2400rpm_12Nm'], names
for t in d['tests']:
    tc = t['torque_check']   # the simulated bench's /meta torque_Nm is the declared torque
    assert tc['recorded_Nm'] == t['gear_torque_Nm'] and tc['pass'] is True, tc
    te = t['check1']['te']
    assert te['correlation'] > 0.999 and te['nrmse'] < 0.02, te
    assert abs(te['magnitude_ratio'] - 1) < 0.02, te
    assert -180 < te['shift_deg'] <= 180
    for ch in ('bearing_worm_x', 'bearing_worm_y', 'bearing_gear_z'):
        c2 = t['check2'][ch]
        assert abs(c2['index_exp'] / c2['index_num'] - 1) < 2e-3, (t['name'], ch, c2)
    assert len(t['experiment']['channels']['bearing_worm_y']['tsa']) == 512
    assert len(t['experiment']['te']['orders']) == 41
    assert t['experiment']['mean_rpm'] > 0 and t['model']['revolutions'] > 10
    assert t['model']['contributions']['gear']['z']['friction']['harmonics'] == 0
s = d['series']
assert [x['over'] for x in s] == ['speed', 'torque']
assert s[0]['gear_torque_Nm'] == 4 and s[0]['worm_speed_rpm'] == [2100, 2400]
assert s[1]['worm_speed_rpm'] == 2400 and s[1]['gear_torque_Nm'] == [4, 12]
assert all(c['agreement'] == 1 and c['pass'] for c in s[0]['channels'].values())
f = {x['id']: x for x in d['findings']}
assert f['index_rises_with_speed']['experiment']['verdict'] == 'holds'
assert f['y_largest']['model']['verdict'] == 'holds'
assert f['friction_x_not_z']['experiment']['verdict'] == 'unknown'
assert d['tolerances']['te_correlation_min'] == 0.8 and d['tolerances']['channel_nrmse_max'] is None
assert d['campaign']['worm_tape'] == 'uncorrected'
assert d['model_parameters']['friction.mu'] == '0.050000000000000003' or float(d['model_parameters']['friction.mu']) == 0.05
EOF
head -1 res/tests.csv | grep -q '^test,worm_speed_rpm,gear_torque_Nm,pass,' || fail "tests.csv header"
[ "$(wc -l < res/tests.csv)" -eq 4 ] || fail "tests.csv rows"
[ "$(wc -l < res/check2.csv)" -eq $((1 + 6 * 2 + 6 * 2)) ] || fail "check2.csv rows: $(wc -l < res/check2.csv)"
[ "$(wc -l < res/te_tsa.csv)" -eq 513 ] || fail "te_tsa.csv rows"

# --- the report in a browser: every chart the page must hold
charts=""
for i in 0 1 2; do charts="$charts te-$i te-phys-$i ias-$i orders-te-$i"; for k in 0 1 2 3 4 5; do charts="$charts tsa-$k-$i orders-$k-$i"; done; done
for s in 0 1; do for k in 0 1 2 3 4 5; do charts="$charts bars-$s-$k"; done; charts="$charts norm-$s-x norm-$s-y norm-$s-z"; done
"$PY" "$SRC/tests/support/check_report.py" --exact --screenshot shot.png res/report.html $charts >out 2>err
rc=$?
if [ $rc -eq 0 ]; then
    pass "report.html: $(tail -1 out)"
elif [ $rc -eq 77 ]; then
    echo "SKIP: no browser for the report check ($(tail -1 out))"
else
    fail "report.html check: $(cat out err)"
fi
grep -q 'The worm tape was left uncorrected' res/report.html || fail "report does not say the tape is uncorrected"
grep -q 'housing' res/report.html || fail "report does not state the flat-FRF normalisation"

# --- the same run again into the same folder: files replaced, the user's kept
echo mine > res/notes.txt
expect 0 "serial run into the same folder" -- "$G" validate good.ini -o res --jobs 1 --quiet
[ -s out ] && fail "--quiet printed on stdout"
[ -f res/notes.txt ] || fail "a file of the user's in the output folder was removed"
expect 0 "parallel run" -- "$G" validate good.ini -o res2 --jobs 2 --quiet --no-report
cmp -s res/results.json res2/results.json || fail "results.json differs between --jobs 1 and --jobs 2"
[ -e res2/report.html ] && fail "--no-report wrote report.html"

# --- --json and --tests
expect 0 "--json --tests" -- "$G" validate good.ini -o res3 --json --tests 2400rpm_12Nm,2100rpm_4Nm
"$PY" - <<'EOF' || fail "--json summary"
import json
d = json.load(open('out'))
assert d['schema_version'] == 1 and d['output'] == 'res3'
assert [t['name'] for t in d['tests']] == ['2100rpm_4Nm', '2400rpm_12Nm']
assert 'tsa' not in d['tests'][0]['experiment']['channels']['bearing_worm_y']
assert 'ias' not in d['tests'][0]['experiment']
assert d['summary']['pass'] is True
EOF

# --- a tolerance that cannot be met: exit 1 after writing everything
campaign strict.ini
sed -i 's/^\[pairs\]/[tolerances]\nte_correlation_min = 1\n[pairs]/' strict.ini
expect 1 "a check that fails its tolerance" -- "$G" validate strict.ini -o strict
stderr_has "3 of 39 checks failed their tolerances (see 'strict/report.html')"
stdout_has "result: FAIL (3 of 39 checks outside their tolerances)"
for f in results.json report.html tests.csv check2.csv trends.csv te_tsa.csv; do
    [ -s "strict/$f" ] || fail "strict/$f missing after a failed check"
done
grep -q '"pass": false' strict/results.json || fail "results.json does not record the failure"

# --- bad input: the right code, one clear message, nothing written
expect 64 "no campaign" -- "$G" validate -o x
stderr_has "no campaign file given"
expect 64 "no output folder" -- "$G" validate good.ini
stderr_has "no output folder given (-o DIR)"
expect 64 "unknown option" -- "$G" validate good.ini -o x --frobnicate
expect 64 "bad --jobs" -- "$G" validate good.ini -o x --jobs 0
stderr_has "--jobs: '0' is not an integer"
expect 64 "unknown test" -- "$G" validate good.ini -o x --tests nope
stderr_has "no test 'nope' (tests: 2100rpm_4Nm, 2400rpm_4Nm, 2400rpm_12Nm)"
expect 78 "bad --set" -- "$G" validate good.ini -o x --set friction.nu=1
stderr_has "--set 'friction.nu=1'"
no_output x
expect 66 "missing campaign" -- "$G" validate nowhere.ini -o x
stderr_has "cannot open 'nowhere.ini'"

campaign norec.ini "" '[test gone]\nrecording = bench/gone.h5\nworm_speed_rpm = 1800\ngear_torque_Nm = 4\n'
expect 66 "missing recording" -- "$G" validate norec.ini -o x
stderr_has "norec.ini:25: test 'gone': cannot open 'bench/gone.h5'"
no_output x

campaign nochan.ini
sed -i 's/^bearing_gear_z = bearing_gear_z/acc_gear_z = bearing_gear_z/' nochan.ini
expect 78 "a channel that is not there" -- "$G" validate nochan.ini -o x
stderr_has "nochan.ini:11: test '2100rpm_4Nm': channel 'acc_gear_z' ([pairs]) is not in the recording"
no_output x

campaign nospeed.ini "" '[test nospeed]\nrecording = bench/2100rpm_4Nm.h5\ngear_torque_Nm = 4\n'
expect 78 "a test without speed" -- "$G" validate nospeed.ini -o x
stderr_has "nospeed.ini:24: test 'nospeed' has no worm_speed_rpm"
no_output x

echo plain > afile
expect 73 "unwritable output folder" -- "$G" validate good.ini -o afile/out
stderr_has "afile"
[ -f afile ] && [ "$(cat afile)" = plain ] || fail "the file in the way was touched"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all validate CLI checks passed"
