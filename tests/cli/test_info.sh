#!/usr/bin/env bash
# End-to-end `gearbench info`: recordings written by other tools (h5py with
# variable- and fixed-length strings, a WAV with a sidecar), the listing, --json
# checked against known statistics, conversion HDF5 -> CSV -> HDF5 float32, and the
# exit codes of bad input (64 usage, 65 data, 66 no input, 73 cannot create, 74 I/O).
source "$(dirname "$0")/lib.sh"

# --- recordings made by h5py: vlen strings (h5py's str) and fixed ones (np.bytes_).
# acc: 2.5 sin over 10 whole periods (mean 0, rms 2.5/sqrt 2) with one NaN;
# tach: a 0/5 V square wave, 25 ppr.
"$PY" - <<'EOF' || fail "h5py could not write the inputs"
import h5py, numpy as np
n, fs = 25600, 25600.0
acc = (2.5 * np.sin(2 * np.pi * 10 * np.arange(n) / n)).astype('f4')
acc[100] = np.nan
tach = np.where((np.arange(n) // 8) % 2, 5.0, 0.0)
for name, s in (('vlen.h5', str), ('fixed.h5', np.bytes_)):
    with h5py.File(name, 'w') as f:
        f.attrs['format'] = s('gearbench-recording')
        f.attrs['version'] = np.int32(1)
        g = f.create_group('channels')
        d = g.create_dataset('acc_worm_x', data=acc)
        d.attrs['sample_rate'] = fs
        d.attrs['unit'] = s('m/s^2')
        d = g.create_dataset('tach_worm', data=tach)
        d.attrs['sample_rate'] = np.int64(25600)
        d.attrs['ppr'] = np.int16(25)
        m = f.create_group('meta')
        m.attrs['speed_rpm'] = 1200.0
        m.attrs['description'] = s('run 1, "quoted"')
with h5py.File('noformat.h5', 'w') as f:
    f.create_dataset('x', data=[1.0, 2.0])
EOF

expect 0 "info lists an h5py file" -- "$G" info vlen.h5
grep -q "^acc_worm_x  m/s^2" out || fail "listing lacks acc_worm_x: $(cat out)"
grep -q "^tach_worm" out || fail "listing lacks tach_worm"
grep -q 'description = "run 1, \\"quoted\\""' out || grep -q 'description = "run 1, "quoted""' out ||
    fail "listing lacks the description: $(cat out)"

check_json() {  # file: the known statistics of vlen.h5 / fixed.h5
    "$PY" -c '
import json, math, sys
d = json.load(open(sys.argv[1]))
ch = {c["name"]: c for c in d["channels"]}
a, t = ch["acc_worm_x"], ch["tach_worm"]
assert d["format"] == sys.argv[2], d["format"]
assert [c["name"] for c in d["channels"]] == ["acc_worm_x", "tach_worm"]
assert a["unit"] == "m/s^2" and a["sample_rate"] == 25600 and a["length"] == 25600
assert a["duration_s"] == 1.0 and a["ppr"] == 0 and a["non_finite"] == 1
# float32 sine, one sample (|x| <= 2.5) left out of the sums: mean within 1e-4,
# rms within 1e-4 of 2.5/sqrt(2).
assert abs(a["mean"]) < 1e-4, a["mean"]
assert abs(a["rms"] - 2.5 / math.sqrt(2)) < 1e-4, a["rms"]
assert abs(a["max"] - 2.5) < 1e-6 and abs(a["min"] + 2.5) < 1e-6
assert t["ppr"] == 25 and t["min"] == 0 and t["max"] == 5 and t["mean"] == 2.5
assert abs(t["rms"] - math.sqrt(12.5)) < 1e-12 and t["non_finite"] == 0 and t["unit"] == ""
assert d["meta"] == {"speed_rpm": 1200.0, "description": "run 1, \"quoted\""}, d["meta"]
' "$1" "$2"
}
for f in vlen.h5 fixed.h5; do
    expect 0 "info --json $f" -- "$G" info "$f" --json
    cp out "$f.json"
    check_json "$f.json" hdf5 && pass "JSON of $f matches the known statistics" || fail "JSON of $f: $(cat out)"
done

# --- conversion: HDF5 -> CSV -> HDF5 float32; the values survive exactly (float32
# source), and the last file is a proper gearbench-recording.
expect 0 "convert to CSV" -- "$G" info vlen.h5 -o copy.csv
expect 0 "convert CSV to HDF5 float32" -- "$G" info copy.csv -o copy.h5 --float32 --deflate 6
expect 0 "info --json copy.csv" -- "$G" info copy.csv --json
check_json out csv && pass "CSV copy keeps every statistic" || fail "CSV copy: $(cat out)"
expect 0 "info --json copy.h5" -- "$G" info copy.h5 --json
check_json out hdf5 && pass "HDF5 copy keeps every statistic" || fail "HDF5 copy: $(cat out)"
"$PY" - <<'EOF' && pass "copy.h5 has the documented layout: HDF5 1.10 format, fixed-length strings, chunks shuffled, deflated, fletcher32" || fail "copy.h5 layout"
import h5py, numpy as np
with h5py.File('copy.h5', 'r') as f, h5py.File('vlen.h5', 'r') as g:
    # fixed-length strings: h5py gives bytes
    assert f.attrs['format'] == b'gearbench-recording' and f.attrs['version'] == 1
    assert h5py.h5a.open(f.id, b'format').get_type().is_variable_str() is False
    assert f.id.get_access_plist().get_libver_bounds() == (h5py.h5f.LIBVER_V110, h5py.h5f.LIBVER_V110) or \
        f.libver == ('v110', 'v110'), f.libver
    assert list(f['channels']) == ['acc_worm_x', 'tach_worm']
    for name in f['channels']:
        d, s = f['channels'][name], g['channels'][name]
        assert d.dtype == np.float32 and d.ndim == 1
        assert d.compression == 'gzip' and d.compression_opts == 6 and d.shuffle and d.chunks
        assert d.fletcher32 and d.id.get_create_plist().get_filter(2)[0] == h5py.h5z.FILTER_FLETCHER32
        assert np.array_equal(d[()], s[()].astype('f4'), equal_nan=True)
        assert d.attrs['sample_rate'] == 25600.0
    assert f['channels/tach_worm'].attrs['ppr'] == 25
    assert f['channels/acc_worm_x'].attrs['unit'] == b'm/s^2'
    assert f['meta'].attrs['speed_rpm'] == 1200.0
EOF

# --- a WAV written by scipy, named by its sidecar, or by --names.
"$PY" - <<'EOF' || fail "scipy could not write the WAV"
import numpy as np
from scipy.io import wavfile
x = np.zeros((1000, 2), dtype=np.int16)
x[:, 0] = 16384
x[:, 1] = -8192
wavfile.write('run.wav', 25600, x)
open('run.wav.channels', 'w').write('# name unit scale ppr\nacc_gear_z m/s^2 2.0\ntach_gear V 10 215\n')
EOF
expect 0 "info of a WAV with a sidecar" -- "$G" info run.wav --json
"$PY" -c '
import json, sys
d = json.load(sys.stdin)
a, t = d["channels"]
assert d["format"] == "sndfile"
assert (a["name"], a["unit"], a["max"], a["length"]) == ("acc_gear_z", "m/s^2", 1.0, 1000), a
assert (t["name"], t["ppr"], t["min"]) == ("tach_gear", 215, -2.5), t
' <out && pass "sidecar names, units, scales, ppr" || fail "WAV JSON: $(cat out)"
expect 0 "--names overrides the sidecar" -- "$G" info run.wav --names x,y
grep -q "^x " out && grep -q "^y " out || fail "--names not used: $(cat out)"
expect 64 "--names with the wrong count" -- "$G" info run.wav --names x,y,z
stderr_has "3 channel names given for 'run.wav', which has 2 channels"
printf 'a\n' > run.wav.channels
expect 65 "a sidecar with the wrong number of lines" -- "$G" info run.wav
stderr_has "describes 1 channel but 'run.wav' has 2"

# --- bad input and its exit codes
expect 64 "no argument" -- "$G" info
expect 64 "unknown option" -- "$G" info vlen.h5 --bogus
stderr_has "unknown option '--bogus'"
expect 64 "two recordings" -- "$G" info vlen.h5 fixed.h5
expect 64 "--deflate out of range" -- "$G" info vlen.h5 -o x.h5 --deflate 11
expect 64 "--float32 without -o" -- "$G" info vlen.h5 --float32
expect 64 "--deflate to a UFF file" -- "$G" info vlen.h5 -o x.uff --deflate 4
stderr_has "--deflate applies to HDF5 and MAT output, not uff58"
expect 64 "--float32 to CSV" -- "$G" info vlen.h5 -o x.csv --float32
stderr_has "--float32 applies to HDF5, MAT and WAV/W64/RF64 output, not csv"
expect 64 "-o without a value" -- "$G" info vlen.h5 -o
expect 64 "an absent channel" -- "$G" info vlen.h5 --channels tach_worm,nope
stderr_has "no channel 'nope' in 'vlen.h5' (available: acc_worm_x, tach_worm)"
expect 66 "a missing file" -- "$G" info missing.h5
stderr_has "cannot open 'missing.h5': No such file or directory"
: > empty.h5
expect 66 "an empty file" -- "$G" info empty.h5
printf '\211PNG\r\n\032\n\0\0\0\rIHDR' > image.png
expect 66 "a PNG" -- "$G" info image.png
stderr_has "'image.png': not a recording"
expect 65 "HDF5 that is not a gearbench-recording" -- "$G" info noformat.h5
stderr_has "not a gearbench-recording"
head -c 1500 vlen.h5 > cut.h5
expect 65 "a truncated HDF5 file" -- "$G" info cut.h5
printf 'time_s,a,b\n0,1,2\n0.1,1\n' > ragged.csv
expect 65 "a ragged CSV" -- "$G" info ragged.csv
stderr_has "'ragged.csv' line 3: 2 values, expected 3"
printf 'time_s,a\n0,1\n0.1,x\n' > text.csv
expect 65 "a non-numeric CSV value" -- "$G" info text.csv
stderr_has "line 3: 'x' in column 'a' is not a number"
printf 'time_s,a\n0,1\n0.1,2\n0.25,3\n' > jitter.csv
expect 65 "a non-uniform CSV time" -- "$G" info jitter.csv
stderr_has "time_s is not uniform"
expect 73 "an output folder that does not exist" -- "$G" info vlen.h5 -o no/such/dir/x.h5
[ -z "$(cat out)" ] || fail "stdout not empty after a failed conversion"
# A conversion that cannot work leaves the existing file alone, and no temporary.
"$PY" -c '
import h5py
with h5py.File("mixed.h5", "w") as f:
    f.attrs["format"] = "gearbench-recording"; f.attrs["version"] = 1
    g = f.create_group("channels")
    g.create_dataset("a", data=[1.0, 2.0]).attrs["sample_rate"] = 10.0
    g.create_dataset("b", data=[1.0]).attrs["sample_rate"] = 5.0
'
echo precious > keep.csv
expect 64 "CSV output of channels with different rates" -- "$G" info mixed.h5 -o keep.csv
stderr_has "needs one rate and length"
[ "$(cat keep.csv)" = precious ] || fail "keep.csv was clobbered"
ls -A | grep -q '\.tmp\.' && fail "a temporary file was left: $(ls -A)"
if [ -w /dev/full ]; then
    expect 74 "stdout that cannot be written" -- sh -c "\"$G\" info vlen.h5 > /dev/full"
fi

# --- a CSV exported in Latin-1 (Windows DAQ software): its names reach JSON as the
# characters written, each stray byte read as Latin-1 (docs/io.md "Text encodings")
printf 'time_s,acc_\xb0C,p_\xe9tage\n0,1,4\n0.001,2,5\n0.002,3,6\n' > latin1.csv
expect 0 "info --json of a Latin-1 CSV" -- "$G" info latin1.csv --json
"$PY" - <<'PYEOF' && pass "its channel names in the JSON: Latin-1 read" || fail "names: $(head -c 300 out)"
import json
d = json.loads(open('out', 'rb').read().decode('utf-8'))
want = [b'acc_\xb0C'.decode('latin-1'), b'p_\xe9tage'.decode('latin-1')]
assert [c['name'] for c in d['channels']] == want, d['channels']
PYEOF
rm -f latin1.csv

# --- help
expect 0 "info --help" -- "$G" info --help
grep -q "^examples:" out && grep -q "gearbench info" out || fail "--help lacks examples"
expect 0 "help info" -- "$G" help info

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all info tests passed"
