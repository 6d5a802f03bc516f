#!/usr/bin/env bash
# End-to-end `gearbench indicators` and the indicators in `tsa --json` (docs/indicators.md):
# a gear of 20 teeth at 600 rpm (2 % speed fluctuation) whose vibration is known orders,
# 3 cos(20 th) + 0.5 cos(40 th) + 0.2 cos(19 th) + 0.2 cos(21 th) + 0.3 cos(11 th) (+ a
# little noise in acc_noisy): the fixed JSON form, every indicator against its value computed
# here by numpy from the known TSA (closed forms where there is one: FM4 1.5, M6A 2.5,
# M8A 4.375, SER 0.4/3), the same object in `tsa --json`, --blocks, --jobs, and the
# refusals (a mesh order below 3, too many blocks, exit 64).
source "$(dirname "$0")/lib.sh"

"$PY" - <<'PYEOF' || { echo "FAIL: cannot make the input" >&2; exit 1; }
import h5py, numpy as np
FS, DUR = 25600.0, 8.0
t = np.arange(int(FS * DUR)) / FS
th = 0.2 + 2 * np.pi * 10.0 * (t + 0.02 / (2 * np.pi * 0.9) * np.sin(2 * np.pi * 0.9 * t))
tach = 2.5 + 2.5 * np.tanh(8.0 * np.sin(36 * th))
x = (3 * np.cos(20 * th) + 0.5 * np.cos(40 * th + 0.3) + 0.2 * np.cos(19 * th) + 0.2 * np.cos(21 * th - 0.4)
     + 0.3 * np.cos(11 * th + 1.0))
noisy = x + 0.01 * np.random.default_rng(3).standard_normal(len(t))
with h5py.File("gear.h5", "w") as f:
    f.attrs["format"] = "gearbench-recording"
    f.attrs["version"] = np.int32(1)
    g = f.create_group("channels")
    for name, data, ppr in (("tach_gear", tach, 36), ("acc", x, 0), ("acc_noisy", noisy, 0)):
        d = g.create_dataset(name, data=data)
        d.attrs["sample_rate"] = FS
        d.attrs["unit"] = "V" if ppr else "m/s2"
        if ppr:
            d.attrs["ppr"] = np.int32(ppr)
PYEOF

# the expected values from the TSA's known orders (phases from the tach's stripe 0 do not
# change any indicator: each is invariant to a shift of the revolution)
EXPECT='
import numpy as np
from scipy.signal import hilbert
S = 512
th = 2 * np.pi * np.arange(S) / S
mesh = 3 * np.cos(20 * th) + 0.5 * np.cos(40 * th + 0.3)
side = 0.2 * np.cos(19 * th) + 0.2 * np.cos(21 * th - 0.4)
other = 0.3 * np.cos(11 * th + 1.0)
x = mesh + side + other
res = side + other
band = 0.3 * np.cos(11 * th + 1.0) + side + 3 * np.cos(20 * th)   # orders 11..29
env = np.abs(hilbert(band))
k = lambda s, p: np.mean((s - s.mean()) ** p) / np.mean((s - s.mean()) ** 2) ** (p // 2)
fine = 2 * np.pi * np.arange(64 * S) / (64 * S)
xf = 3 * np.cos(20 * fine) + 0.5 * np.cos(40 * fine + 0.3) + 0.2 * np.cos(19 * fine) + \
    0.2 * np.cos(21 * fine - 0.4) + 0.3 * np.cos(11 * fine + 1.0)
want = {"fm0": (xf.max() - xf.min()) / 3.5, "fm4": 1.5, "m6a": 2.5, "m8a": 4.375, "na4": k(res, 4),
        "nb4": k(env, 4), "energy_ratio": 0.3 / np.sqrt(9.25), "sideband_level_factor": 0.4 / np.std(x),
        "ser": 0.4 / 3, "kurtosis": k(x, 4), "rms": np.sqrt(np.mean(x ** 2))}
def close(c, tol):
    assert set(c) >= set(want), sorted(set(want) - set(c))
    for key, w in want.items():
        # FM0: the peak-to-peak of the samples, within (40 pi / S)^2 / 8 of the continuous one
        t = max(tol, 8e-3) if key == "fm0" else tol
        assert abs(c[key] - w) <= t * abs(w), (key, c[key], w)
'

expect 0 "indicators --json" -- "$G" indicators gear.h5 --tach tach_gear --mesh-order 20 --samples-per-rev 512 --json
check "fixed form; every indicator within 1e-4 of its known value (FM0 8e-3)" "
$EXPECT
assert sorted(d['channels']) == ['acc', 'acc_noisy'], sorted(d['channels'])
assert d['mesh_order'] == 20 and d['samples_per_rev'] == 512 and d['blocks'] == 1
close(d['channels']['acc'], 1e-4)
c = d['channels']['acc']
assert c['run_length'] == 1 and c['mesh_harmonics'] == 12 and c['ser_sidebands'] == 6 and c['nb4_halfwidth'] == 9
close(d['channels']['acc_noisy'], 2e-2)"
cp out one.json

expect 0 "tsa --json carries the same indicators" -- \
    "$G" tsa gear.h5 --tach tach_gear --mesh-order 20 --samples-per-rev 512 --json
check "tsa: indicators per channel, the existing keys kept" "
one = json.load(open('one.json'))
for name in ('acc', 'acc_noisy'):
    c = d['channels'][name]
    assert set(c) >= {'tsa', 'orders', 'index', 'indicators'}
    assert c['indicators'] == one['channels'][name], name"

expect 0 "tsa --json at mesh order 1: indicators null, with a note" -- \
    "$G" tsa gear.h5 --tach tach_gear --samples-per-rev 512 --json
check "null and the reason" "
assert d['channels']['acc']['indicators'] is None
assert 'mesh order 1' in d['indicators_note'], d['indicators_note']"

expect 0 "--jobs 1 and --jobs 2 give the same bits" -- \
    "$G" indicators gear.h5 --tach tach_gear --mesh-order 20 --samples-per-rev 512 --json --jobs 2
check "jobs 2 = jobs default" "
assert d == json.load(open('one.json'))"
expect 0 "--jobs 1" -- "$G" indicators gear.h5 --tach tach_gear --mesh-order 20 --samples-per-rev 512 --json -j 1
check "jobs 1 = jobs default" "
assert d == json.load(open('one.json'))"

expect 0 "--blocks 4: a run of four TSAs" -- \
    "$G" indicators gear.h5 --tach tach_gear --mesh-order 20 --samples-per-rev 512 --blocks 4 --json
check "four blocks, run lengths 1..4, the last block's values at the top, each block within 1e-3 of the known values (a quarter of the revolutions averaged)" "
$EXPECT
c = d['channels']['acc']
assert d['blocks'] == 4 and len(c['blocks']) == 4
assert [b['run_length'] for b in c['blocks']] == [1, 2, 3, 4]
assert c['na4'] == c['blocks'][-1]['na4'] and c['run_length'] == 4
for b in c['blocks']:
    close(b, 1e-3)"

expect 0 "text output" -- "$G" indicators gear.h5 --tach tach_gear --mesh-order 20 --samples-per-rev 512
grep -q "^channel .*fm0 .*fm4 .*na4" out && grep -q "^acc " out && pass "text table" || fail "text table: $(cat out)"

expect 64 "mesh order below 3" -- "$G" indicators gear.h5 --tach tach_gear --samples-per-rev 512
stderr_has "mesh order 1 leaves nothing"
expect 64 "mesh order not below S/2" -- "$G" indicators gear.h5 --tach tach_gear --mesh-order 40 --samples-per-rev 64
stderr_has "is not below S/2"
expect 64 "more blocks than revolutions" -- "$G" indicators gear.h5 --tach tach_gear --mesh-order 20 --samples-per-rev 512 --blocks 5000
stderr_has "more than the"
expect 64 "no tach" -- "$G" indicators gear.h5 --mesh-order 20
expect 66 "missing input" -- "$G" indicators nothere.h5 --tach tach_gear --mesh-order 20
expect 64 "bad --jobs" -- "$G" indicators gear.h5 --tach tach_gear --mesh-order 20 --jobs 0

exit $((failures > 0))
