#!/usr/bin/env bash
# `gearbench info` in one streaming pass (docs/io.md "Memory"): min/max/NaN count exact
# and mean/rms within 1e-12 of the exact sums (math.fsum) and of numpy, on a channel whose
# offset is a million times its noise, on NaN/Inf, on values near 1e300 (the rescaled
# pass), on a span; `-o OUT.h5` streamed gives the samples, attributes and metadata back
# to the bit (cropped and float32 too); the whole-recording writers (CSV) still convert;
# a 16-bit WAV read in ranges gives numpy's statistics of its samples.
source "$(dirname "$0")/lib.sh"
"$PY" - <<'PY' || fail "writing the fixtures"
import h5py, numpy as np, struct
rng = np.random.default_rng(5)
n = 300007
with h5py.File('r.h5', 'w') as f:
    f.attrs['format'] = 'gearbench-recording'
    f.attrs['version'] = 1
    g = f.create_group('channels', track_order=True)
    chans = {
        'offset': 1000.0 + 1e-3 * rng.standard_normal(n),
        'holes': np.sin(np.arange(n) * 0.01),
        'huge': 1e300 * (1.0 + 0.5 * np.sin(np.arange(n) * 0.003)),
        'short': np.array([3.0, -1.0, 2.5, 7.0, 0.125]),
    }
    chans['holes'][[5, 70000, 299999]] = [np.nan, np.inf, -np.inf]
    for k, x in chans.items():
        d = g.create_dataset(k, data=x, chunks=(min(len(x), 65536),), compression='gzip')
        d.attrs['sample_rate'] = 25600.0 if k != 'short' else 10.0
        d.attrs['unit'] = 'V'
    g['holes'].attrs['ppr'] = np.int32(25)
    m = f.create_group('meta')
    m.attrs['speed_rpm'] = 1200.0
    m.attrs['rig'] = 'worm'
    np.save('offset.npy', chans['offset'])
# a 16-bit WAV, 2 channels, with its sidecar
x = np.clip(np.round(rng.standard_normal((100003, 2)) * 6000), -32768, 32767).astype('<i2')
data = x.tobytes()
with open('w.wav', 'wb') as f:
    f.write(b'RIFF' + struct.pack('<I', 36 + len(data)) + b'WAVE')
    f.write(b'fmt ' + struct.pack('<IHHIIHH', 16, 1, 2, 25600, 25600 * 4, 4, 16))
    f.write(b'data' + struct.pack('<I', len(data)) + data)
open('w.wav.channels', 'w').write('a V 5\nb m/s^2 98.1\n')
np.save('wav.npy', x)
PY

truth='
import h5py, numpy as np, math
def exact(x):
    y = x[np.isfinite(x)]
    if y.size == 0:
        return None
    s = max(abs(y.min()), abs(y.max()))
    return (y.min(), y.max(), math.fsum(y / s) / y.size * s, math.sqrt(math.fsum((y / s) ** 2) / y.size) * s,
            int(x.size - y.size))
def close(a, b, what):
    assert abs(a - b) <= 1e-12 * abs(b), (what, a, b, (a - b) / b)
'
expect 0 "info --json" -- "$G" info r.h5 --json
check "statistics against math.fsum and numpy" "$truth
f = h5py.File('r.h5')
for c in d['channels']:
    x = f['channels'][c['name']][()]
    mn, mx, mean, rms, bad = exact(x)
    assert c['min'] == mn and c['max'] == mx and c['non_finite'] == bad, c
    close(c['mean'], mean, c['name'] + ' mean')
    close(c['rms'], rms, c['name'] + ' rms')
    y = x[np.isfinite(x)]
    if c['name'] != 'huge':
        close(c['mean'], float(np.mean(y)), 'numpy mean')
assert d['meta'] == {'speed_rpm': 1200.0, 'rig': 'worm'}
assert [c['name'] for c in d['channels']] == ['offset', 'holes', 'huge', 'short']
assert d['channels'][1]['ppr'] == 25 and d['channels'][3]['sample_rate'] == 10.0"

expect 0 "info --from --to --json" -- "$G" info r.h5 --from 1.5 --to 9.25 --json
check "statistics over the span" "$truth
f = h5py.File('r.h5')
for c in d['channels']:
    x = f['channels'][c['name']][()]
    fs = f['channels'][c['name']].attrs['sample_rate']
    a, b = math.ceil(1.5 * fs - 1e-9), min(len(x), math.floor(9.25 * fs + 1e-9) + 1)
    assert c['span_length'] == max(0, b - a), (c['name'], c['span_length'], a, b)
    if b <= a:
        assert c['mean'] is None
        continue
    mn, mx, mean, rms, bad = exact(x[a:b])
    assert c['min'] == mn and c['max'] == mx and c['non_finite'] == bad
    close(c['mean'], mean, 'mean')
    close(c['rms'], rms, 'rms')"

expect 0 "info -o OUT.h5 (streamed)" -- "$G" info r.h5 -o copy.h5
"$PY" - <<'PY' && pass "the streamed copy reads back to the bit" || fail "streamed copy differs"
import h5py, numpy as np
txt = lambda v: v.decode() if isinstance(v, bytes) else v   # our strings are fixed-length: bytes
a, b = h5py.File('r.h5'), h5py.File('copy.h5')
assert sorted(b['channels']) == sorted(['offset', 'holes', 'huge', 'short'])
for k in a['channels']:
    x, y = a['channels'][k], b['channels'][k]
    assert y.dtype == np.float64 and np.array_equal(x[()], y[()], equal_nan=True), k
    assert y.attrs['sample_rate'] == x.attrs['sample_rate'] and txt(y.attrs['unit']) == 'V'
    assert (k == 'holes') == ('ppr' in y.attrs)
assert b['meta'].attrs['speed_rpm'] == 1200.0 and txt(b['meta'].attrs['rig']) == 'worm'
PY
expect 0 "info of the copy" -- "$G" info copy.h5 --json
check "the copy keeps the channel order" "assert [c['name'] for c in d['channels']] == ['offset', 'holes', 'huge', 'short']"
expect 0 "info -o OUT.h5 --from --to --float32" -- "$G" info r.h5 --from 1 --channels offset,holes \
    -o crop.h5 --float32
"$PY" - <<'PY' && pass "cropped float32 copy" || fail "cropped copy differs"
import h5py, numpy as np
txt = lambda v: v.decode() if isinstance(v, bytes) else v
a, b = h5py.File('r.h5'), h5py.File('crop.h5')
assert sorted(b['channels']) == ['holes', 'offset']
for k in b['channels']:
    x, y = a['channels'][k][25600:], b['channels'][k]
    assert y.dtype == np.float32 and np.array_equal(x.astype(np.float32), y[()], equal_nan=True), k
assert b['meta'].attrs['cropped_from_s'] == 1.0 and txt(b['meta'].attrs['rig']) == 'worm'
PY
expect 65 "a span with no sample of a channel" -- "$G" info r.h5 --from 2 -o none.h5
stderr_has "channel 'short' has no sample from 2 s"
[ -e none.h5 ] && fail "a refused conversion left its file"
expect 0 "info -o OUT.csv (whole writer)" -- "$G" info r.h5 --channels offset -o o.csv
expect 0 "info of the CSV" -- "$G" info o.csv --json
check "CSV round trip: the same statistics" "$truth
x = np.load('offset.npy')
c = d['channels'][0]
mn, mx, mean, rms, bad = exact(x)
assert c['min'] == mn and c['max'] == mx
close(c['mean'], mean, 'mean')"

expect 0 "info of a 16-bit WAV (read in ranges)" -- "$G" info w.wav --json
check "WAV statistics against numpy" "$truth
x = np.load('wav.npy').astype(float) / 32768.0
for i, (c, s) in enumerate(zip(d['channels'], (5.0, 98.1))):
    y = x[:, i] * s
    mn, mx, mean, rms, bad = exact(y)
    assert c['length'] == 100003 and c['min'] == mn and c['max'] == mx, c
    close(c['mean'], mean, 'mean')
    close(c['rms'], rms, 'rms')"
expect 0 "info WAV -o OUT.h5 (streamed)" -- "$G" info w.wav -o w.h5
"$PY" - <<'PY' && pass "WAV -> HDF5 to the bit" || fail "WAV -> HDF5 differs"
import h5py, numpy as np
x = np.load('wav.npy').astype(float) / 32768.0
b = h5py.File('w.h5')
assert np.array_equal(b['channels/a'][()], x[:, 0] * 5.0) and np.array_equal(b['channels/b'][()], x[:, 1] * 98.1)
PY
ls -a | grep -q '\.tmp\.' && fail "a temporary file was left behind"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all passed"
