#!/usr/bin/env bash
# The demo, end to end: `gearbench validate` on the shipped campaign (what `make demo`
# runs) passes its checks, calibrates both tapes, finds what the paper finds, and writes
# a report that headless Chromium renders with every chart (9 tests x (TE, IAS, TE
# orders, 6 pairs x (TSA, orders)) + 6 series x (6 bar charts, 3 normalised) + the
# run-up's 14 order cuts), and check 3 on the run-up test passes, its Campbell diagram
# in the screenshot of the check-3 section (GB_DEMO_SHOTS=DIR keeps that PNG there).
set -u
G="$1"
SRC="${GB_SOURCE_DIR:?}"
PY=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
fails=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

GB_NO_PROGRESS=1 "$G" validate "$SRC/datasets/campaign/campaign.ini" -o demo --quiet >out 2>err
rc=$?
[ $rc -eq 0 ] && pass "validate exits 0" || fail "validate exit $rc: $(cat err)"
for f in report.html results.json tests.csv check2.csv trends.csv te_tsa.csv; do
    [ -s "demo/$f" ] && pass "demo/$f written" || fail "demo/$f missing"
done
ls demo | grep -q tmp && fail "temporary files left in demo/"

"$PY" - demo/results.json <<'PYEOF' && pass "results.json: checks, tapes, findings" || fail "results.json content"
import json, sys
d = json.load(open(sys.argv[1]))
assert d['schema_version'] == 1
s = d['summary']
assert s['pass'] and s['tests'] == 9 and s['failed'] == 0, s
assert d['campaign']['worm_tape'] == 'calibrated' and d['campaign']['gear_tape'] == 'calibrated'
speeds = sorted({t['worm_speed_rpm'] for t in d['tests']}); torques = sorted({t['gear_torque_Nm'] for t in d['tests']})
assert speeds == [1200, 1800, 2100] and torques == [4, 8, 12], (speeds, torques)
for t in d['tests']:
    te = t['check1']['te']
    assert te['correlation'] > 0.8 and te['nrmse'] < 0.2, (t['name'], te)
    for ch in ('acc_worm_x', 'acc_worm_y', 'acc_worm_z', 'acc_gear_x', 'acc_gear_y', 'acc_gear_z'):
        c = t['check2'][ch]
        assert c['index_exp'] > 0 and c['index_num'] > 0, (t['name'], ch, c)
f = {x['id']: x for x in d['findings']}
assert f['index_rises_with_speed']['experiment']['verdict'] == 'holds'
assert f['index_rises_with_speed']['model']['verdict'] == 'holds'
assert f['y_largest']['experiment']['verdict'] == 'holds' and f['y_largest']['model']['verdict'] == 'holds'
assert f['friction_x_not_z']['model']['verdict'] == 'holds'
# check 3 on the run-up: the law fitted to the worm tach is the ramp synth ran
# (600 -> 3000 rpm in 6 s, within 0.1 rpm), every cut correlates, and the shipped model
# has no resonance in range (its modes are at 1149 Hz and above, overdamped)
assert s['runup_tests'] == 1 and s['runup_tests_failed'] == 0, s
(r,) = d['runup_tests']
assert r['name'] == 'runup_600_3000rpm_8Nm' and r['pass'] and r['speed_law_source'] == 'tach', r['name']
_, v0, v1, T = r['speed_law'].split(':')
assert abs(float(v0) - 600) < 0.1 and abs(float(v1) - 3000) < 0.1 and float(T) == 6, r['speed_law']
assert len(r['cuts']) == 14, len(r['cuts'])   # 6 pairs and the TE, 1x and 2x
for c in r['cuts']:
    if c['bench'] != 'te':
        assert c['correlation'] > 0.99 and c['correlation_pass'], c
    else:   # the TE below resonance: flat over speed, its correlation not judged
        assert c['correlation_pass'] is None and 'flat over speed' in c['peak_note'], c
        assert abs(c['exp_median'] / c['num_median'] - 1) < 0.05, c
    assert c['num_peak_rpm'] is None and c['peak_note'].startswith('no resonance in range'), c
    assert c['points_used'] >= 20, c
# its Campbell diagram: the bench map of the maps' channel over the run-up's speeds, the
# shipped model's modes (the lowest at 1149 Hz) above every mesh line (3 Z_w reaches
# 150 Hz at 3000 rpm): no crossing in range
cb = r['campbell']
assert cb['channel'] == r['map_channel'] and 600 <= cb['rpm'][0] < 700 and 2900 < cb['rpm'][1] <= 3000, cb['rpm']
assert abs(cb['modes_hz'][0] - 1149.0) < 1 and [l['order'] for l in cb['lines']] == [1, 2, 3], cb['modes_hz']
assert cb['crossings'] == [], cb['crossings']
PYEOF

charts=""
for i in 0 1 2 3 4 5 6 7 8; do charts="$charts te-$i te-phys-$i ias-$i orders-te-$i"; for k in 0 1 2 3 4 5; do charts="$charts tsa-$k-$i orders-$k-$i"; done; done
for s in 0 1 2 3 4 5; do for k in 0 1 2 3 4 5; do charts="$charts bars-$s-$k"; done; charts="$charts norm-$s-x norm-$s-y norm-$s-z"; done
cuts=""
for k in 0 1 2 3 4 5 6 7 8 9 10 11 12 13; do cuts="$cuts cut-0-$k"; done
charts="$charts $cuts"
"$PY" "$SRC/tests/support/check_report.py" --exact --screenshot shot.png demo/report.html $charts >out 2>err
rc=$?
if [ $rc -eq 0 ]; then
    pass "report.html in a browser: $(tail -1 out)"
elif [ $rc -eq 77 ]; then
    echo "SKIP: no browser for the report check ($(tail -1 out))"
else
    fail "report.html check: $(cat out err)"
fi

# the check-3 section alone (the page cut from its heading to the method's), so that
# the screenshot shows the order maps (bench, model, colour bar: three PNGs) and the
# Campbell diagram (its map and colour bar: two more) with its note: a real picture,
# every cut chart rendered
"$PY" - demo/report.html c3.html <<'PYEOF' || fail "cutting the check-3 section"
import sys
s = open(sys.argv[1]).read()
a, b = s.index('<h2 id="check3"'), s.index('<h2 id="method"')
body = s.index('<body')
body = s.index('>', body) + 1
open(sys.argv[2], 'w').write(s[:body] + s[a:b] + '</body></html>')
c3 = s[a:b]
assert s.count('id="runup-maps-0"') == 1 and s.count('id="runup-campbell-0"') == 1, 'figures'
assert c3.count('data:image/png;base64') == 5, c3.count('data:image/png;base64')
assert 'No order line crosses a mode of the model between 650 and 2950 rpm' in c3, 'the note'
assert c3.index('id="runup-maps-0"') < c3.index('id="runup-campbell-0"') < c3.index('id="cut-0-0"')
PYEOF
"$PY" "$SRC/tests/support/check_report.py" --exact --screenshot shot3.png --window 1100,3400 c3.html $cuts >out 2>err
rc=$?
if [ $rc -eq 0 ]; then
    pass "check-3 section with its order maps and Campbell diagram in a browser: $(tail -1 out)"
    [ -n "${GB_DEMO_SHOTS:-}" ] && cp shot3.png "$GB_DEMO_SHOTS/"
elif [ $rc -eq 77 ]; then
    echo "SKIP: no browser for the check-3 screenshot ($(tail -1 out))"
else
    fail "check-3 section: $(cat out err)"
fi

echo "$fails failures"
[ $fails -eq 0 ]
