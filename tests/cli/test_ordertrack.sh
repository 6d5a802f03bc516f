#!/usr/bin/env bash
# End-to-end `gearbench ordertrack` on a synthesised 600 -> 3000 rpm run-up of known
# orders (tests/cli/ordertrack_make_data.py): the fixed JSON form with the orders' keys
# as given, COT amplitudes and phases against the closed form (1, 2 and the fractional
# 3.57), an order through an SDOF resonance against an independent numpy computation
# (least squares of cos/sin k theta(t) over each window's time span, theta known
# exactly) and against the closed form away from the resonance, the Vold-Kalman filter
# on two close orders, its waveforms in the HDF5 output, CSV and JSON files, and the
# refusals with their messages and exit codes.
source "$(dirname "$0")/lib.sh"

"$PY" "$HERE/ordertrack_make_data.py" . || { echo "FAIL: cannot make the inputs" >&2; exit 1; }

# the closed forms of ordertrack_make_data.py, shared by the checks below
cat > truth.py <<'EOF'
import math
import numpy as np
F0, F1, DUR, FN, Z = 10.0, 50.0, 8.0, 120.0, 0.05
def theta(t):
    return 2 * np.pi * (F0 * t + 0.5 * (F1 - F0) / DUR * t * t)
def shaft_hz(t):
    return F0 + (F1 - F0) / DUR * t
def sdof(f):
    r = f / FN
    return 1.0 / (1.0 - r * r + 2j * Z * r)
def wrap(a):
    return (a + 180.0) % 360.0 - 180.0
EOF
export PYTHONPATH="$T"

expect 0 "cot, three orders, one fractional" -- "$G" ordertrack runup.h5 --tach tach --orders 1,2,3.57 --channels acc --json
check "fixed form; amplitudes within 1 %, phases within 0.5 deg of the closed form" "
from truth import *
assert d['orders'] == [1, 2, 3.57], d['orders']
c = d['channels']['acc']
assert sorted(c) >= ['amplitude', 'phase_deg', 'rpm', 'time_s'], sorted(c)
assert sorted(c['amplitude']) == ['1', '2', '3.57'] and sorted(c['phase_deg']) == ['1', '2', '3.57']
n = len(c['time_s'])
assert n > 40 and len(c['rpm']) == n and all(len(c['amplitude'][k]) == n for k in c['amplitude'])
t0 = d['first_edge_s']
th0 = float(theta(np.array(t0)))
for k, a, phi in (('1', 1.0, 0.3), ('2', 0.5, -0.4), ('3.57', 0.25, 1.0)):
    kk = float(k)
    err = max(abs(x / a - 1) for x in c['amplitude'][k])
    assert err < 0.01, (k, err)
    want = math.degrees(phi + kk * th0)
    perr = max(abs(wrap(p - want)) for p in c['phase_deg'][k])
    assert perr < 0.5, (k, perr)
# the window's speed: within 0.5 % of the law at its centre time
for t, r in zip(c['time_s'], c['rpm']):
    assert abs(r / (60 * shaft_hz(t)) - 1) < 5e-3, (t, r)"

expect 0 "cot through a resonance" -- "$G" ordertrack runup.h5 --tach tach --orders 1,4 --channels res --json
cp out res.json
check "order 4 against an independent numpy least-squares fit, and the closed form away from the resonance" "
from truth import *
import h5py
c = d['channels']['res']
with h5py.File('runup.h5') as f:
    y = f['channels/res'][:]
fs = 25600.0
tt = np.arange(len(y)) / fs
th = theta(tt)
th0 = float(theta(np.array(d['first_edge_s'])))
# each window: 8 revolutions (hop 4) from the first analysed edge; its time span from
# the exact law, its samples fitted by least squares (not resampled, not windowed)
t_of = lambda ang: (-F0 + np.sqrt(F0 * F0 + 2 * (F1 - F0) / DUR * ang / (2 * np.pi))) / ((F1 - F0) / DUR)
worst_np, worst_true, n_true = 0.0, 0.0, 0
for w, (t, a4) in enumerate(zip(c['time_s'], c['amplitude']['4'])):
    a0 = th0 + 2 * np.pi * 4 * w
    i0, i1 = int(math.ceil(t_of(a0) * fs)), int(t_of(a0 + 2 * np.pi * 8) * fs)
    s = slice(i0, i1 + 1)
    A = np.column_stack([np.cos(th[s]), np.sin(th[s]), np.cos(4 * th[s]), np.sin(4 * th[s])])
    coef = np.linalg.lstsq(A, y[s], rcond=None)[0]
    amp_np = math.hypot(coef[2], coef[3])
    # the LS fit of a constant amplitude and the Hann-weighted DFT agree where the
    # amplitude changes little over the window: compare away from the resonance
    h = abs(sdof(4 * shaft_hz(t)))
    f4 = 4 * shaft_hz(t)
    if abs(f4 - FN) > 4 * 2 * Z * FN:
        worst_np = max(worst_np, abs(a4 / amp_np - 1))
        worst_true = max(worst_true, abs(a4 / h - 1))
        n_true += 1
assert n_true >= 15, n_true
assert worst_np < 0.01, worst_np
assert worst_true < 0.01, worst_true
# the resonance: the largest order-4 amplitude within 2 % of 1 / (2 zeta) = 10 at 1800 rpm
i = max(range(len(c['time_s'])), key=lambda j: c['amplitude']['4'][j])
assert abs(c['rpm'][i] / 1800.0 - 1) < 0.02, c['rpm'][i]
assert c['amplitude']['4'][i] > 8.5, c['amplitude']['4'][i]
# order 1 (0.3) unaffected by the resonance
assert max(abs(x / 0.3 - 1) for x in c['amplitude']['1']) < 0.01"

expect 0 "vk, two close orders, 1 Hz" -- "$G" ordertrack runup.h5 --tach tach --orders 3.57,3.75 --channels close --method vk --bandwidth 1Hz --json
check "vk amplitudes within 1 % over the middle, phases within 0.5 deg" "
from truth import *
assert d['method'] == 'vk' and d['orders'] == [3.57, 3.75]
c = d['channels']['close']
th0 = float(theta(np.array(d['first_edge_s'])))
t = np.array(c['time_s'])
mid = (t > 1.0) & (t < 7.0)
assert mid.sum() > 500
for k, a, phi in (('3.57', 1.0, 0.0), ('3.75', 0.5, 0.5)):
    amp = np.array(c['amplitude'][k])[mid]
    assert np.max(np.abs(amp / a - 1)) < 0.01, (k, np.max(np.abs(amp / a - 1)))
    ph = np.array(c['phase_deg'][k])[mid]
    want = math.degrees(phi + float(k) * th0)
    assert np.max(np.abs(wrap(ph - want))) < 0.5
# points every 10 ms
assert abs(t[1] - t[0] - 0.01) < 1e-9"

expect 0 "vk in percent, waveforms to HDF5" -- "$G" ordertrack runup.h5 --tach tach --orders 1,2,3.57 --channels acc --method vk --bandwidth 2% -o vk.h5
check_h5() {
    local r
    r=$("$PY" -c "
from truth import *
import h5py
with h5py.File('vk.h5') as f:
    ch = f['channels']
    names = sorted(ch)
    for k in ('1', '2', '3.57'):
        assert 'acc.order_' + k in names and 'acc.order_' + k + '.envelope' in names, names
        assert 'acc.amplitude.' + k in names and 'acc.phase_deg.' + k in names, names
    w = ch['acc.order_3.57'][:]
    fs = ch['acc.order_3.57'].attrs['sample_rate']
    t0 = f['meta'].attrs['vk_start_s']
t = t0 + np.arange(len(w)) / fs
s = (t > 1.0) & (t < 7.0)
want = 0.25 * np.cos(3.57 * theta(t[s]) + 1.0)
assert fs == 25600.0
assert np.max(np.abs(w[s] - want)) < 0.0025, np.max(np.abs(w[s] - want))
print('ok')" 2>&1)
    [ "$r" = ok ] && pass "$1" || fail "$1: $r"
}
check_h5 "vk waveform of order 3.57 within 1 % of its amplitude of the closed form over the middle"

expect 0 "cot to CSV" -- "$G" ordertrack runup.h5 --tach tach --orders 2 --channels acc -o t.csv
grep -q "acc.amplitude.2" t.csv && pass "CSV has the tracks" || fail "CSV header: $(head -1 t.csv)"
expect 0 "cot to JSON file" -- "$G" ordertrack runup.h5 --tach tach --orders 2,3.57 -o t.json
cp t.json out
check "JSON file in the fixed form, every channel but the tach" "
assert sorted(d['channels']) == ['acc', 'close', 'res'], sorted(d['channels'])
assert sorted(d['channels']['acc']['amplitude']) == ['2', '3.57']"

for ref in "--angle angle" "--edges edges"; do
    expect 0 "cot and vk with $ref as the reference" -- "$G" ordertrack refs.h5 $ref --orders 1,2,3.57 --channels acc --json
    check "$ref: amplitudes within 1 %, phases within 0.5 deg" "
from truth import *
c = d['channels']['acc']
th0 = float(theta(np.array(d['first_edge_s'])))
for k, a, phi in (('1', 1.0, 0.3), ('2', 0.5, -0.4), ('3.57', 0.25, 1.0)):
    assert max(abs(x / a - 1) for x in c['amplitude'][k]) < 0.01, k
    assert max(abs(wrap(p - math.degrees(phi + float(k) * th0))) for p in c['phase_deg'][k]) < 0.5, k"
    expect 0 "vk with $ref" -- "$G" ordertrack refs.h5 $ref --orders 1,2,3.57 --channels acc --method vk --json
    check "$ref, vk: amplitudes within 1 % over the middle" "
c = d['channels']['acc']
for k, a in (('1', 1.0), ('2', 0.5), ('3.57', 0.25)):
    m = [x for t, x in zip(c['time_s'], c['amplitude'][k]) if 1.0 < t < 7.0]
    assert len(m) > 500 and max(abs(x / a - 1) for x in m) < 0.01, k"
done

# ---- refusals ------------------------------------------------------------------------
expect 64 "order 0" -- "$G" ordertrack runup.h5 --tach tach --orders 1,0
stderr_has "order 0 is not positive"
expect 64 "negative order" -- "$G" ordertrack runup.h5 --tach tach --orders -2
stderr_has "is not positive"
expect 64 "order above S/2" -- "$G" ordertrack runup.h5 --tach tach --orders 40 --samples-per-rev 64
stderr_has "is not below S/2 = 32"
expect 64 "order beyond the recording's band" -- "$G" ordertrack runup.h5 --tach tach --orders 300
stderr_has "beyond the anti-alias limit 0.45 fs"
expect 64 "order given twice" -- "$G" ordertrack runup.h5 --tach tach --orders 2,2.0
stderr_has "given twice"
expect 64 "bandwidth unit" -- "$G" ordertrack runup.h5 --tach tach --orders 2 --method vk --bandwidth 2kHz
stderr_has "is not a bandwidth: give HZ, HZHz or PCT%"
expect 64 "bandwidth zero" -- "$G" ordertrack runup.h5 --tach tach --orders 2 --method vk --bandwidth 0Hz
stderr_has "is not a positive bandwidth"
expect 64 "bandwidth too narrow for the filter order" -- "$G" ordertrack runup.h5 --tach tach --orders 2 --channels acc --method vk --bandwidth 2Hz --filter-order 2
stderr_has "too narrow for filter order 2"
expect 64 "bandwidth for cot" -- "$G" ordertrack runup.h5 --tach tach --orders 2 --bandwidth 2Hz
stderr_has "are for --method vk"
expect 64 "no tach" -- "$G" ordertrack runup.h5 --orders 2
stderr_has "no reference tach"
expect 64 "no orders" -- "$G" ordertrack runup.h5 --tach tach
stderr_has "no orders: give --orders"
expect 64 "orders not numbers" -- "$G" ordertrack runup.h5 --tach tach --orders 1,two
stderr_has "'two' is not a number"
expect 64 "unknown method" -- "$G" ordertrack runup.h5 --tach tach --orders 2 --method fft
expect 65 "window longer than the record" -- "$G" ordertrack runup.h5 --tach tach --orders 2 --window-revs 500
stderr_has "do not hold one window of 500"
expect 65 "NaN in a channel" -- "$G" ordertrack nan.h5 --tach tach --orders 2
stderr_has "NaN"
expect 66 "missing recording" -- "$G" ordertrack nothere.h5 --tach tach --orders 2

[ "$failures" -eq 0 ] || { echo "$failures failure(s)" >&2; exit 1; }
echo "all ordertrack tests passed"
