#!/usr/bin/env bash
# End-to-end `gearbench synth`: regenerate one test of the shipped campaign and compare
# its channel data with datasets/campaign/ (through `gearbench info --json` and, sample
# by sample, with h5py), the campaign folder's content and --json summary, another seed
# giving other data, and every bad input with its exit code (64 usage or unknown test,
# 66 missing parameter file, 73 unwritable output, 78 bad --set), never leaving a
# partial file.
source "$(dirname "$0")/lib.sh"
SRC="${GB_SOURCE_DIR:-$(cd "$HERE/../.." && pwd)}"
SHIPPED="$SRC/datasets/campaign"
# the unwritable-output cases leave read-only folders behind
trap 'chmod -R u+w "$T" 2>/dev/null; rm -rf "$T"' EXIT
export GB_NO_PROGRESS=1

# --- regenerate the first test of the shipped campaign, seed 1
expect 0 "regenerate 1200rpm_4Nm" -- "$G" synth --seed 1 --tests 1200rpm_4Nm --json -o one
"$PY" - <<'EOF' || fail "--json summary"
import json
d = json.load(open('out'))
assert d['dir'] == 'one' and d['seed'] == 1 and d['recordings'] == ['1200rpm_4Nm'], d
assert d['revolutions'] == 68 and 500000 < d['bytes'] < 2000000, d
EOF
stderr_has "1 recording (seed 1, 68 worm revolutions each) -> one"
[ -f one/bench/1200rpm_4Nm.h5 ] && [ -f one/campaign.ini ] || fail "one/: $(ls -R one)"
[ ! -e one/calibration.h5 ] && [ ! -e one/bench/1200rpm_8Nm.h5 ] || fail "unselected recordings written"
[ -z "$(find one -name '.*tmp*')" ] || fail "temporary files left: $(find one -name '.*tmp*')"

if [ -f "$SHIPPED/bench/1200rpm_4Nm.h5" ]; then
    # the same channel statistics and metadata, bit for bit in the JSON (path aside)
    "$G" info "$SHIPPED/bench/1200rpm_4Nm.h5" --json > shipped.json 2>err || fail "info shipped: $(cat err)"
    "$G" info one/bench/1200rpm_4Nm.h5 --json > regen.json 2>err || fail "info regen: $(cat err)"
    "$PY" - <<'EOF' || fail "info --json of the shipped and regenerated files differ"
import json
a, b = json.load(open('shipped.json')), json.load(open('regen.json'))
a.pop('path'); b.pop('path')
assert a == b, [(x['name'], x, y) for x, y in zip(a['channels'], b['channels']) if x != y][:2]
names = [c['name'] for c in a['channels']]
assert names == ['tach_worm', 'tach_gear', 'acc_worm_x', 'acc_worm_y', 'acc_worm_z',
                 'acc_gear_x', 'acc_gear_y', 'acc_gear_z'], names
assert a['meta']['seed'] == 1 and a['meta']['speed_rpm'] == 1200 and a['meta']['torque_Nm'] == 4
EOF
    # and every sample, with h5py: float32 datasets, compressed
    SHIPPED="$SHIPPED" "$PY" - <<'EOF' || fail "channel data differ from the shipped file"
import h5py, numpy as np, os
with h5py.File(os.environ['SHIPPED'] + '/bench/1200rpm_4Nm.h5', 'r') as a, \
     h5py.File('one/bench/1200rpm_4Nm.h5', 'r') as b:
    assert list(a['channels']) == list(b['channels'])
    for k in a['channels']:
        x, y = a['channels'][k], b['channels'][k]
        assert x.dtype == np.float32 and x.compression == 'gzip', (k, x.dtype, x.compression)
        assert np.array_equal(x[:], y[:]), k
        assert dict(x.attrs) == dict(y.attrs), k
EOF
    pass "regenerated 1200rpm_4Nm equals the shipped file sample by sample"
    # the campaign file is the shipped one but for the params path
    diff <(grep -v '^params' "$SHIPPED/campaign.ini") <(grep -v '^params' one/campaign.ini) >/dev/null ||
        fail "campaign.ini differs from the shipped one"
    grep -q '^params = \.\./worm-gear.ini$' "$SHIPPED/campaign.ini" || fail "shipped params path"
else
    fail "no shipped campaign at $SHIPPED"
fi

# --- another seed: another tape and noise
expect 0 "seed 2" -- "$G" synth --seed 2 --tests 1200rpm_4Nm --quiet -o two
"$PY" - <<'EOF' || fail "seed 2 gives the same data"
import h5py, numpy as np
with h5py.File('one/bench/1200rpm_4Nm.h5', 'r') as a, h5py.File('two/bench/1200rpm_4Nm.h5', 'r') as b:
    for k in ('tach_worm', 'acc_worm_y'):
        x, y = a['channels'][k][:], b['channels'][k][:]
        assert np.mean(x != y) > 0.5, k
    assert b['meta'].attrs['seed'] == 2
EOF
[ -s err ] && fail "--quiet printed: $(cat err)"

# --- a short fixed duration
expect 0 "--duration" -- "$G" synth --duration 0.5 --tests 2100rpm_8Nm --quiet -o short
"$PY" -c "
import h5py
with h5py.File('short/bench/2100rpm_8Nm.h5', 'r') as f:
    assert f['channels/acc_gear_z'].shape == (12800,)
" || fail "--duration 0.5 length"

# --- bad input
expect 64 "no -o" -- "$G" synth --tests 1200rpm_4Nm
stderr_has "no output"
expect 64 "unknown option" -- "$G" synth --frobnicate -o x
expect 64 "bad seed" -- "$G" synth --seed -3 -o x
stderr_has "--seed"
expect 64 "bad duration" -- "$G" synth --duration 0.1 -o x
expect 64 "unknown test" -- "$G" synth --tests 1500rpm_4Nm -o x
stderr_has "unknown test '1500rpm_4Nm'"
expect 64 "repeated test" -- "$G" synth --tests calibration,calibration -o x
expect 64 "empty test item" -- "$G" synth --tests 1200rpm_4Nm, -o x
expect 64 "extra argument" -- "$G" synth -o x extra
expect 78 "bad --set" -- "$G" synth --set friction.mu=-1 --tests calibration -o x
stderr_has "friction.mu"
expect 78 "unknown --set key" -- "$G" synth --set friction.nu=1 --tests calibration -o x
expect 66 "missing parameter file" -- "$G" synth --params nowhere.ini --tests calibration -o x
[ ! -e x ] || fail "a failed run created x/"
touch afile
expect 73 "output under a file" -- "$G" synth --tests calibration -o afile/sub
mkdir ro && chmod a-w ro
if [ "$(id -u)" -ne 0 ]; then
    expect 73 "unwritable output folder" -- "$G" synth --tests calibration -o ro/camp
fi
expect 73 "output folder is a file" -- "$G" synth --tests calibration -o afile
[ -z "$(find . -name '.*tmp*')" ] || fail "temporary files left: $(find . -name '.*tmp*')"

# --- help
expect 0 "--help" -- "$G" synth --help
grep -q "usage: gearbench synth" out || fail "help text"
grep -q "Example" out || fail "help example"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all synth CLI tests passed"
