#!/usr/bin/env bash
# End-to-end `gearbench resample`: angle-domain recording of the known-order inputs
# (tests/cli/angle_make_data.py): R * S samples per channel, rate = samples per
# revolution, time_at_angle_s ascending, its TSA `gearbench tsa`'s to rounding (tsa
# low-passes the TSA in orders, resample the whole signal: the same orders kept, FFTs
# of different lengths, docs/angle.md), CSV output, and the exit codes of bad input
# (64, 65, 66, 73).
source "$(dirname "$0")/lib.sh"

"$PY" "$HERE/angle_make_data.py" . || { echo "FAIL: cannot make the inputs" >&2; exit 1; }

expect 0 "tsa for reference" -- "$G" tsa rec.h5 --tach tach_worm --samples-per-rev 256 --json
cp out tsa.json
expect 0 "resample -o HDF5 --json" -- "$G" resample rec.h5 --tach tach_worm --samples-per-rev 256 -o angle.h5 --json
check "summary JSON" "
t = json.load(open('tsa.json'))
assert d['output'] == 'angle.h5' and d['samples_per_rev'] == 256
assert d['revolutions'] == t['revolutions'] and d['channels'] == ['acc_worm_x', 'acc_worm_y'], d"
"$PY" - <<'PYEOF' && pass "angle-domain recording: lengths, rates, times, TSA's orders below S/2 - 1 are tsa's within 1e-7" || fail "angle recording content"
import h5py, json
import numpy as np
t = json.load(open('tsa.json'))
f = h5py.File('angle.h5', 'r')
R, S = t['revolutions'], 256
assert sorted(f['channels']) == ['acc_worm_x', 'acc_worm_y', 'time_at_angle_s'], list(f['channels'])
for name in f['channels']:
    ds = f['channels'][name]
    assert ds.shape == (R * S,), (name, ds.shape)
    assert ds.attrs['sample_rate'] == 256.0
tq = f['channels']['time_at_angle_s'][()]
assert np.all(np.diff(tq) > 0) and 0 < tq[0] < tq[-1] < 4.0
# 1200 rpm: 256 samples per 50 ms
assert abs((tq[-1] - tq[0]) / (R * S - 1) * 256 - 0.05) < 0.05 * 0.01
for name in ('acc_worm_x', 'acc_worm_y'):
    y = f['channels'][name][()].reshape(R, S)
    tsa = y[0].copy()
    for r in range(1, R):
        tsa += y[r]
    tsa *= 1.0 / R
    ref = np.array(t['channels'][name]['tsa'])
    # resample's streamed filter (docs/angle.md "The streamed filter") passes orders up
    # to S/2 - 1 with a gain of 1 within 1e-8 (160 dB Kaiser) and removes order S/2,
    # which tsa's ideal filter keeps: the orders below S/2 - 1 agree within the ripple
    # summed over the orders (1e-7 of the largest), order S/2 - 1 and S/2 are not compared
    A, B = np.fft.rfft(tsa) / S, np.fft.rfft(ref) / S
    d = np.max(np.abs(A[:S // 2 - 1] - B[:S // 2 - 1])) / np.max(np.abs(B))
    assert d <= 1e-7, (name, d)
m = f['meta'].attrs
assert m['samples_per_rev'] == 256 and m['revolutions'] == R
PYEOF
expect 0 "orders of the resampled recording" -- "$G" orders angle.h5 --json
check "orders of the angle recording equal tsa's within the streamed filter's ripple" "
t = json.load(open('tsa.json'))
assert sorted(d['channels']) == ['acc_worm_x', 'acc_worm_y'], sorted(d['channels'])
for n in d['channels']:
    assert abs(d['channels'][n]['index'] - t['channels'][n]['index']) <= 1e-7 * abs(t['channels'][n]['index']), n
    assert d['channels'][n]['revolutions'] == t['revolutions']"
expect 0 "resample -o CSV, one channel" -- "$G" resample rec.h5 --tach tach_worm --channels acc_worm_y --samples-per-rev 64 -o angle.csv
grep -v '^#' angle.csv > rows.csv
[ "$(head -1 rows.csv)" = "time_s,acc_worm_y,time_at_angle_s" ] && pass "CSV header" || fail "CSV header: $(head -1 rows.csv)"
grep -q "^resampled 1 channel over" out && pass "text summary" || fail "text summary: $(cat out)"
expect 0 "resample -o HDF5, the same channel" -- "$G" resample rec.h5 --tach tach_worm --channels acc_worm_y --samples-per-rev 64 -o angle64.h5
"$PY" - <<'PYEOF' && pass "CSV and HDF5 outputs hold the same values (both streamed)" || fail "CSV vs HDF5"
import h5py, numpy as np
c = np.loadtxt('rows.csv', delimiter=',', skiprows=1)
f = h5py.File('angle64.h5', 'r')
assert c.shape[0] == f['channels']['acc_worm_y'].shape[0], (c.shape, f['channels']['acc_worm_y'].shape)
assert np.array_equal(c[:, 1], f['channels']['acc_worm_y'][()])
assert np.array_equal(c[:, 2], f['channels']['time_at_angle_s'][()])
PYEOF

# --- failures
expect 64 "no -o" -- "$G" resample rec.h5 --tach tach_worm
stderr_has "-o"
expect 64 "no --tach" -- "$G" resample rec.h5 -o x.h5
expect 64 "odd --samples-per-rev" -- "$G" resample rec.h5 --tach tach_worm --samples-per-rev 7 -o x.h5
expect 64 "--mesh-order does not apply" -- "$G" resample rec.h5 --tach tach_worm --mesh-order 2 -o x.h5
expect 64 "unknown channel" -- "$G" resample rec.h5 --tach tach_worm --channels nope -o x.h5
stderr_has "nope"
expect 65 "NaN in a channel" -- "$G" resample nan.h5 --tach tach_worm -o x.h5
stderr_has "acc_worm_y"
expect 66 "missing file" -- "$G" resample nothere.h5 --tach tach_worm -o x.h5
expect 73 "unwritable -o" -- "$G" resample rec.h5 --tach tach_worm -o /proc/no/such/x.h5
[ ! -e x.h5 ] && pass "no output left by the failures" || fail "x.h5 left behind"
expect 0 "--help" -- "$G" resample --help
grep -q "^usage: gearbench resample" out && pass "usage text" || fail "usage text"

# a run-up: the angle-domain signals are valid over any speed law (the anti-aliasing is in
# orders), so resample takes it (a TSA would refuse it): a model run-up 600 -> 1800 rpm in
# 1 s, each revolution's speed from the grid's times against the law at its middle time
# (a linear law: its mean over the revolution), within 0.5 % (the worm's vibration about
# the law is micro-radians)
expect 0 "simulate a run-up" -- "$G" simulate --speed-profile ramp:600:1800:1 --duration 1 --quiet -o ru.h5
expect 0 "resample a run-up" -- "$G" resample ru.h5 --tach tach_worm --channels theta_worm -o ru_a.h5
"$PY" - <<'PYEOF' && pass "the run-up's revolutions at the law's speeds" || fail "run-up grid speeds"
import h5py, numpy as np
f = h5py.File('ru_a.h5', 'r')
names = [n for n in f['channels']] if 'channels' in f else list(f.keys())
grp = f['channels'] if 'channels' in f else f
t = np.asarray(grp['time_at_angle_s'][()]).ravel()
S = 1024
edges = t[::S]
rpm = 60.0 / np.diff(edges)
mid = 0.5 * (edges[1:] + edges[:-1])
law = 600.0 + 1200.0 * mid
assert len(rpm) > 10 and rpm[-1] > 1.8 * rpm[0], (rpm[0], rpm[-1])
err = np.max(np.abs(rpm / law - 1))
assert err < 5e-3, err
PYEOF

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
