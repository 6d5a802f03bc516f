#!/usr/bin/env bash
# The MAT v5, TDMS and UFF58 files gearbench writes (docs/io.md "MAT files", "NI TDMS",
# "UFF dataset 58 and 58b": their checksums and the streamed writers), against readers
# written here: scipy.io.loadmat for MAT, a TDMS segment walker and a UFF58 parser of a
# few lines of Python, each checking the CRC-32 (zlib.crc32) the file carries and every
# sample against the HDF5 original (h5py); then a flipped bit (in a sample, in a channel's
# name, in a unit) and a cut are refused with exit 65 and "checksum mismatch" or
# "truncated"; `simulate -o` to each format (written as it integrates) reads back as the
# same simulation written to HDF5.
source "$(dirname "$0")/lib.sh"

"$PY" "$HERE/angle_make_data.py" . || { echo "FAIL: cannot make the inputs" >&2; exit 1; }
expect 0 "info -o x.mat" -- "$G" info rec.h5 -o x.mat
expect 0 "info -o x.mat --deflate 0" -- "$G" info rec.h5 -o xu.mat --deflate 0
expect 0 "info -o x.tdms" -- "$G" info rec.h5 -o x.tdms
expect 0 "info -o x.uff" -- "$G" info rec.h5 -o x.uff
expect 0 "info -o x.unv --uff-binary" -- "$G" info rec.h5 -o xb.unv --uff-binary

"$PY" - <<'PYEOF' 2>err && pass "independent readers: every sample, name, unit, rate and CRC" || fail "independent readers: $(tail -5 err)"
import struct, zlib
import h5py, numpy as np, scipy.io as sio

orig = {}
with h5py.File('rec.h5') as f:
    for name, d in f['channels'].items():
        unit = d.attrs.get('unit', b'')
        unit = unit.decode() if isinstance(unit, bytes) else str(unit)
        orig[name] = (np.asarray(d[()], dtype=np.float64), float(d.attrs['sample_rate']), unit,
                      int(d.attrs.get('ppr', 0)))

# MAT v5: scipy's reader; the header's CRC-32 of bytes 116 onwards
for path in ('x.mat', 'xu.mat'):
    raw = open(path, 'rb').read()
    head = raw[:116].decode('ascii')
    prefix = 'MATLAB 5.0 MAT-file, written by gearbench, gearbench-crc32 '
    assert head.startswith(prefix), head
    assert int(head[len(prefix):len(prefix) + 8], 16) == zlib.crc32(raw[116:]), path
    m = sio.loadmat(path)
    names = [s.strip() for s in m['channels']]
    assert names == list(orig), (names, list(orig))
    for name, (x, fs, unit, ppr) in orig.items():
        y = m[name].ravel()
        assert y.dtype == np.float64 and np.array_equal(x.view(np.uint64), y.view(np.uint64)), name
        rate = m['fs'] if 'fs' in m else m[name + '_fs']
        assert float(rate.ravel()[0]) == fs, name
        if unit:
            assert str(m[name + '_unit'][0]) == unit, (name, m[name + '_unit'])
        if ppr:
            assert int(m[name + '_ppr'].ravel()[0]) == ppr, name

# TDMS: every segment walked; the last one is the checksum over every byte before it
raw = open('x.tdms', 'rb').read()
tail = raw[-80:]
assert tail[:4] == b'TDSm' and struct.unpack('<IIQQ', tail[4:28]) == (2, 4713, 52, 52), tail[:28]
assert tail[28 + 4 + 5 + 8 + 4:28 + 4 + 5 + 8 + 4 + 15] == b'gearbench_crc32', tail
assert int(tail[-8:], 16) == zlib.crc32(raw[:-80]), 'TDMS crc'
pos, props, data, order, listed = 0, {}, {}, [], []
def s(b, o):
    n, = struct.unpack_from('<I', b, o)
    return b[o + 4:o + 4 + n].decode(), o + 4 + n
while pos < len(raw):
    assert raw[pos:pos + 4] == b'TDSm'
    toc, ver, nxt, rawoff = struct.unpack_from('<IIQQ', raw, pos + 4)
    meta, o = raw[pos + 28:pos + 28 + rawoff], 0
    blocks = []
    if toc & 2:
        nobj, = struct.unpack_from('<I', meta, o); o += 4
        for _ in range(nobj):
            path, o = s(meta, o)
            idx, = struct.unpack_from('<I', meta, o); o += 4
            if idx == 20:
                t, dim, cnt = struct.unpack_from('<IIQ', meta, o); o += 16
                assert t == 10 and dim == 1
                blocks.append((path, cnt))
            else:
                assert idx == 0xFFFFFFFF
            np_, = struct.unpack_from('<I', meta, o); o += 4
            for _ in range(np_):
                k, o = s(meta, o)
                t, = struct.unpack_from('<I', meta, o); o += 4
                if t == 0x20:
                    v, o = s(meta, o)
                elif t == 10:
                    v, = struct.unpack_from('<d', meta, o); o += 8
                elif t == 3:
                    v, = struct.unpack_from('<i', meta, o); o += 4
                else:
                    raise AssertionError(t)
                props.setdefault(path, {})[k] = v
            if path.count('/') == 2 and path not in order:
                order.append(path)
    at = pos + 28 + rawoff
    for path, cnt in blocks:
        data.setdefault(path, []).append(np.frombuffer(raw, '<f8', cnt, at)); at += 8 * cnt
    assert at == pos + 28 + nxt
    pos = at
assert props['/']['gearbench_checksum'] == 'crc32 in the last segment'
names = [p.split("'/'")[1][:-1] for p in order]
assert names == list(orig), names
for p, name in zip(order, names):
    x, fs, unit, ppr = orig[name]
    y = np.concatenate(data[p])
    assert np.array_equal(x.view(np.uint64), y.view(np.uint64)), name
    assert props[p]['unit_string'] == unit and props[p]['ppr'] == ppr, (name, props[p])
    assert props[p]['gearbench_sample_rate_hz'] == fs and props[p]['wf_increment'] == 1 / fs

# UFF58: the directive dataset first, the checksum dataset last, a 58/58b per channel
for path, binary in (('x.uff', False), ('xb.unv', True)):
    raw = open(path, 'rb').read()
    head = b'    -1\n   151\ngearbench\ngearbench-crc32 '
    at = raw.rindex(head)
    assert raw[at + len(head) + 8:] == (b' of every byte before this dataset\ngearbench\nNONE\nNONE\n'
                                        b'gearbench\nNONE\n    -1\n'), raw[at:]
    assert int(raw[at + len(head):at + len(head) + 8], 16) == zlib.crc32(raw[:at]), path
    assert raw.startswith(b'    -1\n   151\ngearbench\ngearbench-checksum: crc32 of every byte before the last '
                          b'dataset (151)\n'), raw[:120]
    o, got = raw.index(b'    -1\n', 10) + 7, []   # past the directive's closing line
    while o < at:
        assert raw[o:o + 7] == b'    -1\n', raw[o:o + 20]
        o += 7
        lines = []
        for _ in range(12):
            e = raw.index(b'\n', o); lines.append(raw[o:e].decode()); o = e + 1
        assert lines[0].split()[0] == ('58b' if binary else '58'), lines[0]
        name, n, dx = lines[1], int(lines[7][10:20]), float(lines[7][43:56])
        unit = lines[9][42:].strip()
        if binary:
            nbytes = int(lines[0][36:48])
            y = np.frombuffer(raw, '<f8', n, o); o += nbytes
        else:
            vals = []
            while len(vals) < n:
                e = raw.index(b'\n', o)
                line = raw[o:e].decode(); o = e + 1
                vals += [float(line[k:k + 20]) for k in range(0, len(line), 20)]
            y = np.array(vals)
        assert raw[o:o + 7] == b'    -1\n', raw[o:o + 20]
        o += 7
        got.append(name)
        x, fs, u, ppr = orig[name]
        assert len(y) == len(x) and abs(dx * fs - 1) < 1e-5, (name, dx)
        assert unit == (u or 'NONE'), (name, unit)
        if binary:
            assert np.array_equal(x.view(np.uint64), y.view(np.uint64)), name
        else:
            assert np.allclose(x, y, rtol=6e-13, atol=0), (name, np.max(np.abs(x - y)))
    assert got == list(orig), got
PYEOF

# our reader: the same channels as the original
expect 0 "info on the original" -- "$G" info rec.h5 --json
cp out orig.json
for f in x.mat xu.mat x.tdms xb.unv; do
    expect 0 "info $f" -- "$G" info "$f" --json
    check "$f: the original's channels and statistics" "
o = json.load(open('orig.json'))
a = {c['name']: c for c in o['channels']}
b = {c['name']: c for c in d['channels']}
assert sorted(a) == sorted(b), (sorted(a), sorted(b))
for k in a:
    for key in ('length', 'min', 'max', 'mean', 'rms'):
        assert a[k][key] == b[k][key], (k, key, a[k][key], b[k][key])"
done

# a flipped bit: in a sample (the middle of the file), in the first channel's name, in
# a unit; and a cut: exit 65 with what was found
flip() {   # flip FILE OFFSET-EXPRESSION OUT: one bit of the byte at the offset
    "$PY" - "$1" "$2" "$3" <<'PYEOF'
import sys
b = bytearray(open(sys.argv[1], 'rb').read())
at = eval(sys.argv[2], {'b': bytes(b), 'n': len(b)})
b[at] ^= 0x08
open(sys.argv[3], 'wb').write(b)
PYEOF
}
for f in x.mat xu.mat x.tdms x.uff xb.unv; do
    ext=${f##*.}
    flip "$f" "n // 2" "bad.$ext"
    expect 65 "$f, a bit flipped in its middle" -- "$G" info "bad.$ext"
    stderr_has "checksum mismatch"
    if [ "$f" != x.mat ]; then   # (x.mat holds its names in its zlib streams)
        flip "$f" "b.rindex(b'acc_worm_y') + 3" "bad.$ext"
        expect 65 "$f, a channel renamed by a flip" -- "$G" info "bad.$ext"
        stderr_has "checksum mismatch"
    fi
    head -c $(( $(stat -c %s "$f") * 2 / 3 )) "$f" > "cut.$ext"
    expect 65 "$f, cut at 2/3" -- "$G" info "cut.$ext"
done
# compressed MAT: the names are inside the zlib streams; a flip in the unit's element
flip x.tdms "b.index(b'unit_string') + 16" bad.tdms
expect 65 "x.tdms, a unit changed by a flip" -- "$G" info bad.tdms
stderr_has "checksum mismatch"
# the checksum segment cut off exactly: the directive says it is missing
head -c $(( $(stat -c %s x.tdms) - 80 )) x.tdms > cut.tdms
expect 65 "x.tdms without its checksum segment" -- "$G" info cut.tdms
stderr_has "its checksum segment is missing"

# simulate writes each format as it integrates: the HDF5 run's samples
expect 0 "simulate -o sim.h5" -- "$G" simulate --duration 0.2 --quiet -o sim.h5
for ext in mat tdms uff; do
    expect 0 "simulate -o sim.$ext" -- "$G" simulate --duration 0.2 --quiet -o "sim.$ext"
    expect 0 "info -o back_$ext.h5 from sim.$ext" -- "$G" info "sim.$ext" -o "back_$ext.h5" --deflate 0
done
"$PY" - <<'PYEOF' 2>err && pass "simulate -o MAT/TDMS/UFF: the HDF5 run's samples" || fail "simulate: $(tail -3 err)"
import h5py, numpy as np
with h5py.File('sim.h5') as a:
    names = list(a['channels'])
    for ext in ('mat', 'tdms', 'uff'):
        with h5py.File('back_%s.h5' % ext) as b:
            assert sorted(b['channels']) == sorted(names), (ext, sorted(b['channels']), names)
            for n in names:
                x, y = a['channels'][n][()], b['channels'][n][()]
                assert x.shape == y.shape and len(x) > 1000, (ext, n, x.shape, y.shape)
                # ASCII UFF: E20.12, 13 significant digits
                ok = np.allclose(x, y, rtol=6e-13, atol=0) if ext == 'uff' else np.array_equal(x, y)
                assert ok, (ext, n)
PYEOF

[ "$failures" -eq 0 ] || exit 1
