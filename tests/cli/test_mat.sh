#!/usr/bin/env bash
# End-to-end MATLAB MAT files (docs/io.md, "MAT files"): `info` on MAT files written by
# scipy and h5py (tests/support/write_mat_fixtures.py) lists their channels with rate,
# unit and ppr; a MAT file is never read as audio; `tsa` runs straight from MAT v5 and
# v7.3 and gives the HDF5 original's indices; `info -o x.mat` in each version then back
# to HDF5 gives the same samples; and the refusals (no rate, no channels, truncated,
# bad --mat-version) exit with their codes and messages.
source "$(dirname "$0")/lib.sh"

"$PY" "$HERE/angle_make_data.py" . || { echo "FAIL: cannot make the inputs" >&2; exit 1; }
"$PY" "$GB_SOURCE_DIR/tests/support/write_mat_fixtures.py" rec.h5 . 2>err \
    || { echo "FAIL: cannot write the MAT fixtures: $(cat err)" >&2; exit 1; }
expect 0 "info on the HDF5 original" -- "$G" info rec.h5 --json
cp out orig.json

for f in sp_plain_z sp_plain sp_struct_z sp_struct h5_v73 h5_struct_v73; do
    expect 0 "info $f.mat" -- "$G" info "$f.mat" --json
    check "$f.mat: format mat, the original's channels, rates, units, ppr, statistics" "
o = json.load(open('orig.json'))
assert d['format'] == 'mat', d['format']
a = {c['name']: c for c in o['channels']}
b = {c['name']: c for c in d['channels']}
assert sorted(a) == sorted(b), (sorted(a), sorted(b))
for k in a:
    for key in ('length', 'unit', 'ppr', 'min', 'max', 'mean', 'rms'):
        assert a[k][key] == b[k][key], (k, key, a[k][key], b[k][key])
    assert abs(b[k]['sample_rate'] / a[k]['sample_rate'] - 1) < 1e-15, (k, b[k]['sample_rate'])"
done

# the bug this driver fixed: a MAT v5 file went to libsndfile as 1 channel at 44100 Hz
expect 0 "MAT v5 is not audio" -- "$G" info sp_plain_z.mat
grep -q "(mat)" out && ! grep -q "44100" out && pass "listed as mat" || fail "read as: $(cat out)"

expect 0 "tsa on the HDF5 original" -- "$G" tsa rec.h5 --tach tach_worm --json
cp out tsa_orig.json
for f in sp_plain_z.mat h5_v73.mat sp_struct.mat; do
    expect 0 "tsa $f" -- "$G" tsa "$f" --tach tach_worm --json
    check "tsa $f: the original's indices" "
o = json.load(open('tsa_orig.json'))
assert sorted(o['channels']) == sorted(d['channels'])
assert o['revolutions'] == d['revolutions']
for k in o['channels']:
    a, b = o['channels'][k]['index'], d['channels'][k]['index']
    assert abs(a - b) <= 1e-9 * abs(a), (k, a, b)"
done

for v in 4 5 7.3; do
    expect 0 "info -o MAT v$v" -- "$G" info rec.h5 -o "v$v.mat" --mat-version "$v"
    expect 0 "v$v back to HDF5" -- "$G" info "v$v.mat" -o "back$v.h5"
    "$PY" - "back$v.h5" <<'PYEOF' && pass "v$v: the same samples, rates, units, ppr" || fail "v$v round trip"
import sys, h5py, numpy as np
a, b = h5py.File('rec.h5', 'r')['channels'], h5py.File(sys.argv[1], 'r')['channels']
assert sorted(a) == sorted(b), (sorted(a), sorted(b))
for k in a:
    assert np.array_equal(a[k][()].astype(np.float64), b[k][()]), k
    assert a[k].attrs['sample_rate'] == b[k].attrs['sample_rate'], k
    assert a[k].attrs.get('ppr', 0) == b[k].attrs.get('ppr', 0), k
    ua, ub = a[k].attrs.get('unit', ''), b[k].attrs.get('unit', '')
    assert (ua.decode() if isinstance(ua, bytes) else ua) == (ub.decode() if isinstance(ub, bytes) else ub), k
PYEOF
done
"$PY" - <<'PYEOF' && pass "scipy reads our v5: vectors, fs, units, channel list" || fail "scipy on our MAT v5"
import scipy.io as sio, h5py, numpy as np
d = sio.loadmat('v5.mat')
a = h5py.File('rec.h5', 'r')['channels']
names = [s.strip() for s in d['channels']]
assert sorted(names) == sorted(a), names
for k in a:
    assert d[k].shape == (len(a[k]), 1), d[k].shape
    assert np.array_equal(d[k][:, 0], a[k][()].astype(np.float64)), k
rates = {float(a[k].attrs['sample_rate']) for k in a}
if len(rates) == 1:
    assert float(d['fs'][0, 0]) == rates.pop()
PYEOF

expect 65 "no rate" -- "$G" info sp_norate.mat
stderr_has "carries no sample rate: give it with --rate HZ"
expect 65 "no numeric vectors" -- "$G" info sp_novector.mat
stderr_has "no numeric vector variable to read as a channel"
head -c 2000 sp_plain.mat > cut.mat
expect 65 "truncated MAT v5" -- "$G" info cut.mat
stderr_has "truncated"
expect 64 "bad --mat-version" -- "$G" info rec.h5 -o x.mat --mat-version 6
stderr_has "--mat-version '6' is not 4, 5 or 7.3"
expect 64 "--mat-version without a .mat output" -- "$G" info rec.h5 -o x.h5 --mat-version 5
[ ! -e x.mat ] && [ ! -e x.h5 ] && pass "nothing written on refusal" || fail "a file was left"

# a variable saved twice (a writer that appends every variable again, as a real file
# from a gear rig does): MATLAB's load keeps the last, and so does gearbench
"$PY" - <<'PYEOF' || fail "writing the repeated-variable files"
import numpy as np, scipy.io as sio
sio.savemat('dup_a.mat', {'x': np.zeros(500), 'fs': 1000.0})
sio.savemat('dup_b.mat', {'x': np.arange(500.0)})
a = open('dup_a.mat', 'rb').read(); b = open('dup_b.mat', 'rb').read()
open('dup.mat', 'wb').write(a + b[128:])        # v5: the header, then the elements
sio.savemat('tshort.mat', {'t': np.arange(100) / 1000.0, 'x': np.ones(1000)})
PYEOF
expect 0 "a repeated variable: the last one" -- "$G" info dup.mat --json
check "the last x (0..499), not the first (zeros)" 'c = d["channels"][0]; assert c["name"] == "x" and c["max"] == 499 and c["length"] == 500, c'
# the same with a long 1 x N single-precision row (several of the readers' 65536-sample
# windows), as penway/Gear0's real file holds: every window must come from the last
# copy and from its own place (libmatio's v5 range read started each one at sample 0,
# and re-reading a variable by name found the first copy)
"$PY" - <<'PYEOF' || fail "writing the long repeated-variable files"
import numpy as np, scipy.io as sio
n = 200003
y = (np.sin(np.arange(n) * 0.001) * 3 + np.arange(n) * 1e-5).astype(np.float32).reshape(1, n)
for z in (False, True):
    tag = 'z' if z else 'u'
    sio.savemat('lz_a.mat', {'Data1': np.zeros((1, n), np.float32), 'fs': 25600.0}, do_compression=z)
    sio.savemat('lz_b.mat', {'Data1': y}, do_compression=z)
    a = open('lz_a.mat', 'rb').read(); b = open('lz_b.mat', 'rb').read()
    open('long_%s.mat' % tag, 'wb').write(a + b[128:])
np.save('long.npy', y.ravel().astype(np.float64))
PYEOF
for tag in u z; do
    expect 0 "a long repeated row vector ($tag): info" -- "$G" info long_$tag.mat --json
    check "every window from the last copy, in place ($tag)" 'import numpy as np, math
y = np.load("long.npy"); c = d["channels"][0]
assert c["length"] == len(y) and c["min"] == y.min() and c["max"] == y.max(), c
assert abs(c["rms"] - math.sqrt(math.fsum(y * y) / len(y))) <= 1e-12 * c["rms"], (c["rms"],)'
    expect 0 "... and converted through the streamed writer ($tag)" -- "$G" info long_$tag.mat -o long_$tag.h5
    "$PY" -c "import h5py, numpy as np; x = h5py.File('long_$tag.h5')['channels/Data1'][()]; assert np.array_equal(x, np.load('long.npy'))" &&
        pass "the HDF5 copy is the last copy, sample for sample ($tag)" || fail "the HDF5 copy differs ($tag)"
done
expect 65 "a time vector of another length is not the channel's time base" -- "$G" info tshort.mat
stderr_has "has 1000 samples but the time vector 't' 100"
expect 0 "... and --rate gives it" -- "$G" info tshort.mat --rate 1000 --json
check "rate from --rate" 'assert d["channels"][0]["sample_rate"] == 1000'

[ "$failures" -eq 0 ] || { echo "$failures failure(s)" >&2; exit 1; }
echo "all passed"
