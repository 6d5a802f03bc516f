#!/usr/bin/env bash
# End-to-end UFF dataset 58/58b: a recording of known worm orders (angle_make_data.py)
# converted with `info -o x.uff` (ASCII) and `-o x.unv --uff-binary` (58b), listed, run
# through `tsa` (the binary file gives the HDF5 original's numbers exactly, the ASCII one
# within float precision), converted back to HDF5; files from the independent numpy writer
# (tests/support/write_uff58_fixtures.py) listed and refused with their exit codes.
source "$(dirname "$0")/lib.sh"

"$PY" "$HERE/angle_make_data.py" . || { echo "FAIL: cannot make the inputs" >&2; exit 1; }
"$PY" "$HERE/../support/write_uff58_fixtures.py" fx || { echo "FAIL: cannot write the UFF fixtures" >&2; exit 1; }

expect 0 "info -o x.uff (ASCII)" -- "$G" info rec.h5 -o rec.uff
expect 0 "info -o x.unv --uff-binary" -- "$G" info rec.h5 -o rec_b.unv --uff-binary
# the checksum's directive (a dataset 151) first, then the datasets 58
sed -n 2p rec.uff | grep -q '^   151$' && sed -n 4p rec.uff | grep -q '^gearbench-checksum: crc32' &&
    pass "the checksum's dataset 151 first" || fail "rec.uff does not start with the checksum's dataset 151"
sed -n 12p rec.uff | grep -q '^    58 *$' && pass "ASCII dataset 58" || fail "rec.uff is not ASCII 58"
sed -n 12p rec_b.unv | grep -q '^    58b     1     2          11' && pass "binary 58b header" ||
    fail "rec_b.unv header: $(sed -n 12p rec_b.unv)"

expect 0 "info --json on the h5 original" -- "$G" info rec.h5 --json
cp out orig.json
for f in rec.uff rec_b.unv; do
    expect 0 "info --json $f" -- "$G" info "$f" --json
    check "$f: format, names, rates, lengths, statistics" "
o = json.load(open('orig.json'))
assert d['format'] == 'uff58', d['format']
assert [c['name'] for c in d['channels']] == [c['name'] for c in o['channels']]
for a, b in zip(d['channels'], o['channels']):
    assert a['sample_rate'] == b['sample_rate'] and a['length'] == b['length'], (a, b)
    assert a['unit'] == b['unit'] and a['ppr'] == 0
    tol = 0 if '$f' == 'rec_b.unv' else 5e-13
    for k in ('min', 'max', 'mean', 'rms'):
        assert abs(a[k] - b[k]) <= tol * max(abs(b['max']), abs(b['min'])), (k, a[k], b[k])
assert d['meta']['acc_worm_x.node'] == 1 and d['meta']['acc_worm_x.direction'] == 0, d['meta']"
done

# the chain from each file: UFF carries no ppr, so --ppr and the channels are named
TSA=(tsa --tach tach_worm --ppr 25 --channels acc_worm_x,acc_worm_y --json)
expect 0 "tsa on the h5 original" -- "$G" "${TSA[0]}" rec.h5 "${TSA[@]:1}"
cp out tsa_h5.json
expect 0 "tsa on the 58b file" -- "$G" "${TSA[0]}" rec_b.unv "${TSA[@]:1}"
check "58b: the same numbers as HDF5 (TSAs, orders, indices, speed)" "
o = json.load(open('tsa_h5.json'))
assert d['channels'] == o['channels'] and d['mean_rpm'] == o['mean_rpm'], 'differs'
assert d['revolutions'] == o['revolutions']"
expect 0 "tsa on the ASCII file" -- "$G" "${TSA[0]}" rec.uff "${TSA[@]:1}"
# the resampler filters in float32: samples 13 digits apart can round to neighbouring
# floats, so the indices agree to float precision (6e-8), not to 13 digits
check "ASCII: within float precision of the HDF5 indices" "
o = json.load(open('tsa_h5.json'))
assert d['channels'].keys() == o['channels'].keys()
for k in o['channels']:
    a, b = d['channels'][k]['index'], o['channels'][k]['index']
    assert abs(a - b) <= 1.2e-7 * abs(b), (k, a, b)
assert abs(d['channels']['acc_worm_x']['index'] - 1.5) < 5e-3 * 1.5"

expect 0 "58b back to HDF5" -- "$G" info rec_b.unv -o back.h5
"$PY" - <<'EOF' && pass "back.h5 holds the original's samples, bit for bit" || fail "back.h5 differs"
import h5py, numpy as np
a, b = h5py.File('rec.h5'), h5py.File('back.h5')
for name in a['channels']:
    x, y = a['channels'][name][()].astype('f8'), b['channels'][name][()]
    assert np.array_equal(x, y), name
    assert a['channels'][name].attrs['sample_rate'] == b['channels'][name].attrs['sample_rate']
EOF

# files from the independent writer
expect 0 "info on several datasets mixed with 151/164/2411 and FRFs" -- "$G" info fx/mixed.uff --json
check "time records only, unique names" "
assert [c['name'] for c in d['channels']] == ['7:+Z', 'acc_x', 'acc_x#2'], d['channels']
assert all(c['sample_rate'] == 2048 and c['length'] == 1000 for c in d['channels'])"
expect 0 "info --channels on a UFF file" -- "$G" info fx/bin_be.uff --channels acc_x
grep -q "^acc_x  *m/s^2" out && ! grep -q "^force" out && pass "only acc_x listed" || fail "selection: $(cat out)"
expect 65 "a file of FRFs only" -- "$G" info fx/frf_only.uff
stderr_has "its datasets 58 are 2 of type 4 (frequency response function)"
expect 65 "geometry without dataset 58" -- "$G" info fx/geometry_only.unv
stderr_has "it has no dataset 58 (datasets found: 151, 164, 2411)"
expect 65 "58b header claiming more bytes than the file has" -- "$G" info fx/bad_bytes.uff
stderr_has "its header announces 1000000000 bytes of data"
expect 65 "uneven abscissa" -- "$G" info fx/bad_uneven.uff
stderr_has "abscissa spacing is uneven"
expect 65 "a non-numeric field" -- "$G" info fx/bad_nonnumeric.uff
stderr_has "is not a number (record 12, line 16)"
expect 65 "tsa on a truncated file" -- "$G" tsa fx/bad_truncated.uff --tach acc_x --ppr 1
stderr_has "is truncated: record 12 holds"

# options
expect 64 "--uff-binary without -o" -- "$G" info rec.h5 --uff-binary
stderr_has "--uff-binary needs -o OUT.uff"
expect 64 "--uff-binary with -o x.h5" -- "$G" info rec.h5 -o x.h5 --uff-binary
expect 73 "-o into a missing folder" -- "$G" info rec.h5 -o nodir/x.uff
[ ! -e x.h5 ] && pass "nothing written on a usage error" || fail "x.h5 written"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
