#!/usr/bin/env bash
# End-to-end: the housing path of a campaign ([housing], docs/validate.md). `gearbench
# synth` writes the synthetic bench's housing FRFs (the shipped ones, byte for byte; at
# low frequencies the analogue accelerance of datasets/campaign/README.md item 5); a
# validation through them reports each pair's magnitude ratio and judges it against
# channel_magnitude_ratio_max; and the refusals, exit 78 with the file and line: a bad
# FRF file, an FRF that does not cover the orders a test compares, a [housing] key that
# is not a bench channel of [pairs].
source "$(dirname "$0")/lib.sh"
SRC="${GB_SOURCE_DIR:-$(cd "$HERE/../.." && pwd)}"
SHIPPED="$SRC/datasets/campaign"
export GB_NO_PROGRESS=1

# --- synth writes the FRFs and lists them
expect 0 "synth writes the housing FRFs" -- "$G" synth --seed 1 --tests calibration --quiet -o syn
for b in worm gear; do
    for d in x y z; do
        cmp -s "syn/housing/acc_${b}_$d.csv" "$SHIPPED/housing/acc_${b}_$d.csv" ||
            fail "syn/housing/acc_${b}_$d.csv differs from the shipped one"
        grep -q "^acc_${b}_$d = housing/acc_${b}_$d.csv$" syn/campaign.ini || fail "[housing] acc_${b}_$d"
    done
done
SHIPPED="$SHIPPED" "$PY" - <<'EOF' || fail "shipped FRFs against the README's accelerance"
import numpy as np, os
# README item 5: m_eff, (f1, m1, zeta 0.03), (f2, m2, zeta 0.02), 1 Hz AC coupling
H = {'worm_x': (0.9, 1850, 0.6, 4300, 0.9), 'worm_y': (0.75, 2200, 0.5, 5100, 0.8),
     'worm_z': (0.8, 1600, 0.7, 3900, 1.0), 'gear_x': (1.1, 1450, 0.8, 3600, 1.1),
     'gear_y': (0.95, 2500, 0.6, 4800, 0.9), 'gear_z': (1.0, 1750, 0.7, 4100, 1.0)}
for name, (me, f1, m1, f2, m2) in H.items():
    a = np.loadtxt(os.environ['SHIPPED'] + '/housing/acc_%s.csv' % name, delimiter=',', skiprows=3)
    f, h = a[:, 0], a[:, 1] + 1j * a[:, 2]
    assert f[0] == 4 and f[-1] == 12800 and np.all(np.diff(f) == 4), name
    fs = 25600.0
    # the recordings' filters are the bilinear transform of A (each mode, and the AC
    # coupling, pre-warped at its own frequency): s = j K tan(pi f / fs), K = w0 / tan(w0 / 2 fs)
    def s_of(f0):
        w0 = 2 * np.pi * f0
        return 1j * w0 / np.tan(w0 / (2 * fs)) * np.tan(np.pi * f / fs)
    A = 1 / me + 0j
    for fr, m, z in ((f1, m1, 0.03), (f2, m2, 0.02)):
        s, wr = s_of(fr), 2 * np.pi * fr
        A = A - s**2 / m / (s**2 + 2 * z * wr * s + wr**2)
    s, wc = s_of(1.0), 2 * np.pi
    A = A * s / (s + wc)
    ok = f < fs / 2   # tan blows up at the Nyquist frequency itself
    err = np.max(np.abs(h[ok] - A[ok]) / np.abs(A[ok]))
    assert err < 1e-7, (name, err)   # the file's 10 significant digits
    # and the resonances are where the table puts them
    k = np.argmax(np.abs(h[f < 0.5 * (f1 + f2)]))
    assert abs(f[k] - f1) <= 0.03 * f1, (name, f[k], f1)
EOF
pass "synth's FRFs"

# --- a campaign over the shipped recordings, its FRFs copied here
mkdir -p housing
cp "$SHIPPED"/housing/*.csv housing/
sed -e "s|^params = .*|params = $SRC/datasets/worm-gear.ini|" \
    -e "s|^recording = bench/|recording = $SHIPPED/bench/|" \
    -e "s|^tape_calibration = .*|tape_calibration = $SHIPPED/calibration.h5|" \
    "$SHIPPED/campaign.ini" > base.ini
grep -q '^\[housing\]' base.ini || fail "the shipped campaign has no [housing]"
HLINE=$(grep -n '^acc_worm_y = housing' base.ini | cut -d: -f1)

# through the FRFs: each pair's magnitude ratio, judged when a tolerance is given
# (1800rpm_4Nm without its declared speed ripple: the model lacks the bench's order 2)
sed -e 's/^channel_nrmse_max = none$/channel_nrmse_max = none\nchannel_magnitude_ratio_max = 1.3/' \
    -e '/^\[test 1800rpm_4Nm\]/,/^$/{/^speed_ripple/d}' base.ini > judged.ini
expect 1 "validate through the FRFs, magnitude ratio judged" -- "$G" validate judged.ini --tests 1800rpm_12Nm,1800rpm_4Nm --quiet -o v
"$PY" - <<'EOF' || fail "results.json through the FRFs"
import json
d = json.load(open('v/results.json'))
for t in d['tests']:
    for name, c in t['check1']['channels'].items():
        assert c['housing'].endswith('housing/%s.csv' % name), c
        # 1800 rpm: 30 Hz orders up to the 12.8 kHz Nyquist frequency, below S/2
        assert c['housing_orders'] == 426, c
        r = c['magnitude_ratio']
        assert 0.5 < r < 3, (t['name'], name, r)
        assert c['magnitude_pass'] == (max(r, 1 / r) <= 1.3), c
    # with its ripple the model's accelerations correlate with the bench's: what is left
    # is the bench's line pick-up (orders 5, 10 at 1800 rpm) and the start parameters
    if t['name'] == '1800rpm_12Nm':
        assert all(c['magnitude_pass'] for c in t['check1']['channels'].values()), t['check1']
        assert all(c['correlation'] > 0.9 for c in t['check1']['channels'].values()), t['check1']
# without it the bench's order 2 (0.02 % ripple) doubles the rms (README item 2)
t = [t for t in d['tests'] if t['name'] == '1800rpm_4Nm'][0]
assert not t['pass'], t['name']
assert not any(c['magnitude_pass'] for c in t['check1']['channels'].values())
assert all(c['correlation'] < 0.7 for c in t['check1']['channels'].values())
EOF
pass "magnitude ratios reported and judged"

# --- refusals: exit 78 with the file and line
sed -n 1,3p housing/acc_worm_y.csv > bad.csv
echo "8,1,0" >> bad.csv
echo "4,1,0" >> bad.csv
sed "s|^acc_worm_y = housing/acc_worm_y.csv|acc_worm_y = bad.csv|" base.ini > badcsv.ini
expect 78 "an FRF out of order" -- "$G" validate badcsv.ini --tests 1200rpm_4Nm --quiet -o x
stderr_has "badcsv.ini:$HLINE: [housing] 'acc_worm_y': bad.csv:5: frequency 4 Hz is not above the previous line's 8 Hz"
printf 'frequency_Hz,real,imag\n4,1,0\n8,nan,0\n' > nan.csv
sed "s|^acc_worm_y = housing/acc_worm_y.csv|acc_worm_y = nan.csv|" base.ini > nancsv.ini
expect 78 "a non-finite FRF value" -- "$G" validate nancsv.ini --tests 1200rpm_4Nm --quiet -o x
stderr_has "nan.csv:3: field 2 'nan' is not a finite number"
printf 'frequency_Hz,gain,imag\n4,1,0\n8,1,0\n' > hdr.csv
sed "s|^acc_worm_y = housing/acc_worm_y.csv|acc_worm_y = hdr.csv|" base.ini > hdr.ini
expect 78 "a wrong FRF header" -- "$G" validate hdr.ini --tests 1200rpm_4Nm --quiet -o x
stderr_has "hdr.csv:1: columns 'gain,imag'"
sed "s|^acc_worm_y = housing/acc_worm_y.csv|acc_worm_y = nowhere.csv|" base.ini > missing.ini
expect 66 "a missing FRF file" -- "$G" validate missing.ini --tests 1200rpm_4Nm --quiet -o x
stderr_has "[housing] 'acc_worm_y': cannot open"

# an FRF to 5 kHz: 1200 rpm compares orders 1..511 (to 10220 Hz, below the Nyquist frequency)
awk -F, 'NR <= 3 || $1 <= 5000' housing/acc_gear_z.csv > short.csv
sed "s|^acc_gear_z = housing/acc_gear_z.csv|acc_gear_z = short.csv|" base.ini > short.ini
GLINE=$(grep -n '^acc_gear_z = short' short.ini | cut -d: -f1)
expect 78 "an FRF short of the orders compared" -- "$G" validate short.ini --tests 1200rpm_4Nm --quiet -o x
stderr_has "short.ini:$GLINE: [housing] 'acc_gear_z': test '1200rpm_4Nm' compares orders 1..511 at 20 Hz worm speed (20 .. 10220 Hz"
stderr_has "covers 4 .. 5000 Hz only: 10220 Hz is outside it"
[ ! -e x ] || fail "a refused run created x/"

# a [housing] key that is not a paired bench channel
sed "s|^acc_worm_y = housing/acc_worm_y.csv|acc_worm_q = housing/acc_worm_y.csv|" base.ini > notpair.ini
expect 78 "a [housing] key not in [pairs]" -- "$G" validate notpair.ini --quiet -o x
stderr_has "notpair.ini:$HLINE: [housing] 'acc_worm_q' is not a bench channel of [pairs] (they are: acc_worm_x, acc_worm_y"
# twice, and an empty path
sed "s|^acc_worm_x = housing/acc_worm_x.csv|acc_worm_y = housing/acc_worm_x.csv|" base.ini > twice.ini
expect 78 "a [housing] key twice" -- "$G" validate twice.ini --quiet -o x
stderr_has "[housing] 'acc_worm_y' is given twice"
sed 's/^\(channel_nrmse_max = none\)$/\1\nchannel_magnitude_ratio_max = 0.5/' base.ini > badtol.ini
expect 78 "a magnitude tolerance below 1" -- "$G" validate badtol.ini --quiet -o x
stderr_has "channel_magnitude_ratio_max: '0.5' is not 'none' or a number in [1, 1e6]"

# a test's ripple needs both keys, each in range
sed '0,/^speed_ripple_order = 2$/{/^speed_ripple_order = 2$/d}' base.ini > halfripple.ini
RLINE=$(grep -n '^speed_ripple_pct' halfripple.ini | head -1 | cut -d: -f1)
expect 78 "speed_ripple_pct without its order" -- "$G" validate halfripple.ini --quiet -o x
stderr_has "halfripple.ini:$RLINE: test '1200rpm_4Nm': speed_ripple_pct without speed_ripple_order: give both"
sed '0,/^speed_ripple_pct = 0.01$/{s/^speed_ripple_pct = 0.01$/speed_ripple_pct = 60/}' base.ini > bigripple.ini
expect 78 "a ripple beyond 50 %" -- "$G" validate bigripple.ini --quiet -o x
stderr_has "test '1200rpm_4Nm': speed_ripple_pct: '60' is not a peak percentage of the speed in [0, 50]"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all housing CLI tests passed"
