#!/usr/bin/env bash
# HDF5 recordings and their checksums (docs/io.md "Checksums and corruption"): files
# written by h5py with fletcher32=True (shuffle + gzip float32, plain float64, chunks
# whose stored size is odd) read with exactly h5py's samples through the direct chunk
# path, whose Fletcher-32 must agree with HDF5's byte for byte; a flipped bit in a
# chunk of such a file or of ours is exit 65 naming the channel and samples; our own
# file's layout (HDF5 1.10 format, fixed-length strings, fletcher32 on every chunk,
# uncompressed channels chunked too); an old-style file of ours (v0 superblock,
# variable-length strings) still reads; the range checks on rate, ppr, unit, names.
source "$(dirname "$0")/lib.sh"

# --- h5py writes, gearbench reads: the same samples, bit for bit
"$PY" - <<'EOF' || fail "h5py could not write the inputs"
import h5py, numpy as np
rng = np.random.default_rng(5)
def rec(name, **kw):
    with h5py.File(name, 'w') as f:
        f.attrs['format'] = 'gearbench-recording'
        f.attrs['version'] = np.int32(1)
        x = np.cumsum(rng.standard_normal(30011))
        d = f.create_dataset('channels/a', data=x, **kw)
        d.attrs['sample_rate'] = 1000.0
        d.attrs['unit'] = 'V'
        np.save(name + '.npy', d[()].astype('f8'))
rec('f32.h5', dtype='f4', chunks=(4096,), shuffle=True, compression='gzip', fletcher32=True)
rec('f64.h5', dtype='f8', chunks=(5000,), fletcher32=True)
rec('gz64.h5', dtype='f8', chunks=(3000,), compression='gzip', compression_opts=1, fletcher32=True)
# the stored sizes: some odd (the checksum's trailing byte), each chunk's last 4 bytes
# HDF5's Fletcher-32 of the rest, little-endian
odd = 0
for name in ('f32.h5', 'gz64.h5'):
    with h5py.File(name, 'r') as f:
        d = f['channels/a']
        for i in range(d.id.get_num_chunks()):
            odd += d.id.get_chunk_info(i).size % 2
assert odd > 0, 'no chunk of odd stored size'
EOF
for f in f32 f64 gz64; do
    expect 0 "h5py fletcher32 $f: info -o" -- "$G" info $f.h5 -o $f.copy.h5 --deflate 0
    "$PY" - $f <<'EOF' && pass "$f: h5py's samples" || fail "$f: other samples than h5py"
import sys, h5py, numpy as np
x = np.load(sys.argv[1] + '.h5.npy')
y = h5py.File(sys.argv[1] + '.copy.h5', 'r')['channels/a'][()]
assert len(x) == len(y) and np.array_equal(x, y), (len(x), len(y), np.abs(x - y).max())
EOF
done

# a flipped bit in the second chunk's stored bytes: the checksum refuses it, naming
# the samples that chunk holds
"$PY" - <<'EOF' || fail "cannot flip"
import h5py
for name, k, n in (('f32.h5', 1, 4096), ('f64.h5', 1, 5000)):
    with h5py.File(name, 'r') as f:
        ci = f['channels/a'].id.get_chunk_info(k)
    b = bytearray(open(name, 'rb').read())
    b[ci.byte_offset + ci.size // 3] ^= 0x10
    open('bad_' + name, 'wb').write(b)
EOF
expect 65 "flipped chunk of an h5py shuffle+gzip+fletcher32 file" -- "$G" info bad_f32.h5
stderr_has "channel 'a', samples 4096-8191: checksum mismatch: the file is corrupt"
expect 65 "flipped chunk of an h5py uncompressed fletcher32 file" -- "$G" info bad_f64.h5
stderr_has "channel 'a', samples 5000-9999: checksum mismatch: the file is corrupt"
expect 65 "tsa of it too" -- "$G" tsa bad_f64.h5 --tach a --ppr 1
stderr_has "checksum mismatch: the file is corrupt"

# --- our layout, read by h5py
expect 0 "write ours, deflated" -- "$G" info f64.h5 -o ours.h5 --float32
expect 0 "write ours, uncompressed" -- "$G" info f64.h5 -o ours_raw.h5 --deflate 0
"$PY" - <<'EOF' && pass "our layout: v110, fixed-length strings, fletcher32 last, raw chunked" || fail "our layout"
import h5py
for name, deflated in (('ours.h5', True), ('ours_raw.h5', False)):
    with h5py.File(name, 'r') as f:
        assert f.id.get_create_plist().get_version()[0] >= 2   # superblock 2/3: checksummed
        for obj, key in ((f, 'format'), (f['channels/a'], 'unit')):
            t = h5py.h5a.open(obj.id, key.encode()).get_type()
            assert not t.is_variable_str(), (name, key)
        d = f['channels/a']
        assert d.chunks is not None and d.fletcher32, name
        pl = d.id.get_create_plist()
        filters = [pl.get_filter(i)[0] for i in range(pl.get_nfilters())]
        want = [h5py.h5z.FILTER_SHUFFLE, h5py.h5z.FILTER_DEFLATE] if deflated else []
        assert filters == want + [h5py.h5z.FILTER_FLETCHER32], (name, filters)
        assert f.attrs['format'] == b'gearbench-recording' and d.attrs['unit'] == b'V'
EOF
"$PY" - <<'EOF' || fail "cannot flip ours"
import h5py
with h5py.File('ours_raw.h5', 'r') as f:
    ci = f['channels/a'].id.get_chunk_info(0)
b = bytearray(open('ours_raw.h5', 'rb').read())
b[ci.byte_offset + 1000] ^= 0x01
open('bad_ours.h5', 'wb').write(b)
# the unit's bytes patched: the object header's checksum no longer matches
b = bytearray(open('ours.h5', 'rb').read())
i = b.index(b'sample_rate')
b[i] ^= 0x20
open('bad_ours_meta.h5', 'wb').write(b)
EOF
expect 65 "a flipped bit in our uncompressed chunk" -- "$G" info bad_ours.h5
stderr_has "channel 'a', samples 0-"
stderr_has "checksum mismatch: the file is corrupt"
expect 65 "a flipped bit in our metadata" -- "$G" info bad_ours_meta.h5
stderr_has "checksum mismatch in its metadata: the file is corrupt"

# --- an old file of ours: v0 superblock, variable-length strings, no fletcher32
"$PY" - <<'EOF' || fail "cannot write the old-style file"
import h5py, numpy as np
with h5py.File('old.h5', 'w', libver='earliest') as f:
    f.attrs['format'] = 'gearbench-recording'
    f.attrs['version'] = np.int32(1)
    d = f.create_dataset('channels/tach_worm', data=np.arange(1000) % 4 * 1.5, chunks=(300,),
                         shuffle=True, compression='gzip')
    d.attrs['sample_rate'] = 25600.0
    d.attrs['unit'] = 'V'
    d.attrs['ppr'] = np.int32(25)
    f.create_group('meta').attrs['note'] = 'written before the checksums'
EOF
expect 0 "an old-style file reads" -- "$G" info old.h5 --json
check "old-style file: unit, ppr, note" "c = d['channels'][0]
assert c['unit'] == 'V' and c['ppr'] == 25 and c['length'] == 1000 and c['max'] == 4.5, c
assert d['meta']['note'] == 'written before the checksums', d['meta']"

# --- range checks: each value a file may claim, refused with exit 65 and why
"$PY" - <<'EOF' || fail "cannot write the out-of-range files"
import h5py, numpy as np
def rec(name, rate=1000.0, unit='V', ppr=None, cname='x'):
    with h5py.File(name, 'w') as f:
        f.attrs['format'] = 'gearbench-recording'
        f.attrs['version'] = np.int32(1)
        d = f.create_dataset('channels/' + cname, data=np.zeros(100))
        d.attrs['sample_rate'] = rate
        d.attrs['unit'] = unit
        if ppr is not None:
            d.attrs['ppr'] = ppr
rec('subnormal.h5', rate=2.7e-319)
rec('ghz.h5', rate=2e9)
rec('slow.h5', rate=1e-7)
rec('ppr0.h5', ppr=np.int32(0))
rec('pprbig.h5', ppr=np.int64(2000000))
rec('pprfrac.h5', ppr=12.5)
rec('unitctl.h5', unit='m/s\x01')
rec('unitlong.h5', unit='u' * 65)
rec('unitbad.h5', unit=np.bytes_(b'\xff\xfe'))
rec('nameesc.h5', cname='a\x1b[31m')
rec('unicode.h5', unit='\u00b0C', cname='temp_\u00e9')
EOF
expect 65 "a subnormal sample rate" -- "$G" info subnormal.h5
stderr_has "channel 'x' has sample_rate 2.70002e-319 Hz (outside 1e-06 to 1e+09 Hz)"
expect 65 "a 2 GHz sample rate" -- "$G" info ghz.h5
stderr_has "has sample_rate 2e+09 Hz (outside"
expect 65 "a sample rate below 1e-6 Hz" -- "$G" info slow.h5
stderr_has "has sample_rate 1e-07 Hz"
expect 65 "ppr 0" -- "$G" info ppr0.h5
stderr_has "has ppr 0 (must be an integer from 1 to 1000000; a channel that is not a tach has no ppr)"
expect 65 "ppr 2e6" -- "$G" info pprbig.h5
stderr_has "has ppr 2e+06"
expect 65 "ppr 12.5" -- "$G" info pprfrac.h5
stderr_has "has ppr 12.5"
for f in unitctl unitlong unitbad; do
    expect 65 "unit $f" -- "$G" info $f.h5
    stderr_has "channel 'x' has a unit that is not a printable string of at most 64 bytes"
done
expect 65 "a channel name with an escape sequence" -- "$G" info nameesc.h5
stderr_has "the name of channel 0 is not printable UTF-8"
expect 0 "UTF-8 units and names read" -- "$G" info unicode.h5 --json
check "UTF-8 unit and name" "c = d['channels'][0]; assert c['unit'] == '\u00b0C' and c['name'] == 'temp_\u00e9', c"

# what the reader refuses is not written either
"$PY" - <<'EOF' || fail "cannot write the CSV"
open('long_unit.csv', 'w').write('time_s,x\n0,1\n0.001,2\n')
EOF
expect 64 "a unit the reader would refuse is not written" -- "$G" info long_unit.csv --unit "x=$(printf 'u%.0s' $(seq 65))" -o refused.h5
stderr_has "the unit of channel 'x' is not printable UTF-8 of at most 64 bytes"
[ ! -e refused.h5 ] || fail "refused.h5 written"

[ "$failures" -eq 0 ]
