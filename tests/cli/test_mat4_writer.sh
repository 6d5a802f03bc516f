#!/usr/bin/env bash
# The MAT v4 files gearbench writes (docs/io.md "MAT files", the v4 writer and its
# checksum) against readers written elsewhere: scipy.io.loadmat (every variable's name,
# class and value against the HDF5 original read with h5py; the variables in the order
# libmatio wrote them, the checksum's two around them) and a walk of the level-4 headers
# here with zlib.crc32 of every byte before the trailer; then our reader lists the
# original's channels and statistics and no checksum variable as metadata; a flipped bit
# (a sample, a channel's name, a unit, the checksum's value) and a cut are refused with
# exit 65; the trailer cut off is refused as missing. (The writer fed block by block, and
# every flip and cut: tests/test_recording_checksum.c, mat4_checksums.)
source "$(dirname "$0")/lib.sh"

"$PY" "$HERE/angle_make_data.py" . || { echo "FAIL: cannot make the inputs" >&2; exit 1; }
expect 0 "info -o x4.mat --mat-version 4" -- "$G" info rec.h5 -o x4.mat --mat-version 4
expect 0 "info -o s4.mat --mat-version 4 --float32" -- "$G" info rec.h5 -o s4.mat --mat-version 4 --float32

"$PY" - <<'PYEOF' 2>err && pass "scipy.io.loadmat and a header walk: every sample, name, unit, rate, CRC" || fail "independent readers: $(tail -5 err)"
import struct, zlib
import h5py, numpy as np, scipy.io as sio

orig, meta = {}, {}
with h5py.File('rec.h5') as f:
    for name, d in f['channels'].items():
        unit = d.attrs.get('unit', b'')
        unit = unit.decode() if isinstance(unit, bytes) else str(unit)
        orig[name] = (np.asarray(d[()], dtype=np.float64), float(d.attrs['sample_rate']), unit,
                      int(d.attrs.get('ppr', 0)))

for path, single in (('x4.mat', False), ('s4.mat', True)):
    raw = open(path, 'rb').read()
    # the level-4 headers: type MOPT, mrows, ncols, imagf, namlen; name; data
    o, names = 0, []
    while o < len(raw):
        t, m, n, imagf, nl = struct.unpack_from('<5I', raw, o)
        assert t in (0, 10, 51) and imagf == 0, (path, o, t)
        names.append(raw[o + 20:o + 20 + nl - 1].decode())
        o += 20 + nl + m * n * {0: 8, 10: 4, 51: 1}[t]
    assert o == len(raw), path
    assert names[0] == 'gearbench_checksum' and names[-1] == 'gearbench_crc32', names
    assert names[1:3] == ['channels', 'fs'], names
    assert names.count('gearbench_crc32') == 1
    d = sio.loadmat(path)
    assert str(d['gearbench_checksum'][0]) == 'crc32 of every byte before the last variable, gearbench_crc32'
    crc = d['gearbench_crc32']
    assert crc.shape == (1, 1) and crc.dtype == np.float64
    assert int(crc[0, 0]) == zlib.crc32(raw[:-44]) and crc[0, 0] == int(crc[0, 0]), path
    listed = [s.strip() for s in d['channels']]
    assert listed == list(orig), (listed, list(orig))
    # each channel, then its _fs/_unit/_ppr, as the layout says
    chan_at = [names.index(c) for c in listed]
    assert chan_at == sorted(chan_at), names
    for name, (x, fs, unit, ppr) in orig.items():
        y = d[name]
        assert y.shape == (len(x), 1), (name, y.shape)
        if single:
            assert y.dtype == np.float32 and np.array_equal(y.ravel(), x.astype(np.float32)), name
        else:
            assert y.dtype == np.float64 and np.array_equal(x.view(np.uint64), y.ravel().view(np.uint64)), name
        assert float(d['fs'][0, 0]) == fs, name
        if unit:
            assert str(d[name + '_unit'][0]) == unit, (name, d[name + '_unit'])
        if ppr:
            assert int(d[name + '_ppr'][0, 0]) == ppr, name
PYEOF

# our reader: the original's channels and statistics, its metadata, no checksum variable
expect 0 "info on the original" -- "$G" info rec.h5 --json
cp out orig.json
expect 0 "info x4.mat" -- "$G" info x4.mat --json
check "x4.mat: the original's channels, statistics and metadata" "
o = json.load(open('orig.json'))
a = {c['name']: c for c in o['channels']}
b = {c['name']: c for c in d['channels']}
assert list(a) == list(b), (list(a), list(b))
for k in a:
    for key in ('unit', 'sample_rate_hz', 'ppr', 'length', 'min', 'max', 'mean', 'rms'):
        assert a[k].get(key) == b[k].get(key), (k, key, a[k].get(key), b[k].get(key))
assert not any(k.startswith('gearbench_c') for k in d.get('meta', {})), d.get('meta')
assert o.get('meta', {}) == {k: v for k, v in d.get('meta', {}).items()}, (o.get('meta'), d.get('meta'))"

flip() {   # flip FILE OFFSET-EXPRESSION OUT: one bit of the byte at the offset
    "$PY" - "$1" "$2" "$3" <<'PYEOF'
import sys
b = bytearray(open(sys.argv[1], 'rb').read())
at = eval(sys.argv[2], {'b': bytes(b), 'n': len(b)})
b[at] ^= 0x08
open(sys.argv[3], 'wb').write(b)
PYEOF
}
flip x4.mat "n // 2" bad.mat
expect 65 "x4.mat, a bit flipped in its middle" -- "$G" info bad.mat
stderr_has "checksum mismatch"
stderr_has "bad.mat"
flip x4.mat "b.rindex(b'acc_worm_y') + 3" bad.mat
expect 65 "x4.mat, a channel renamed by a flip" -- "$G" info bad.mat
stderr_has "checksum mismatch"
flip x4.mat "b.index(b'_unit') + 8" bad.mat
expect 65 "x4.mat, a unit changed by a flip" -- "$G" info bad.mat
flip x4.mat "n - 3" bad.mat
expect 65 "x4.mat, the checksum's value flipped" -- "$G" info bad.mat
head -c $(( $(stat -c %s x4.mat) * 2 / 3 )) x4.mat > cut.mat
expect 65 "x4.mat, cut at 2/3" -- "$G" info cut.mat
head -c $(( $(stat -c %s x4.mat) - 44 )) x4.mat > cut.mat
expect 65 "x4.mat without its checksum variable" -- "$G" info cut.mat
stderr_has "'gearbench_crc32' is missing"

exit $((failures > 0))
