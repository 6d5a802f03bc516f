#!/usr/bin/env bash
# `gearbench campbell --recording` (docs/campbell.md "The bench map underneath"): a
# synthesised 15000 -> 30000 rpm run-up (tests/cli/campbell_make_data.py) whose mesh order
# 3 (the third harmonic of the default model's Z_w = 1) passes through a one-degree-of-
# freedom resonance at the model's first mode F_N (zeta 0.02): the bench's resonance speed
# along the order line sits at the model's crossing 60 F_N / 3 within half a speed bin
# (plus the resonance's own shift 60 F_N (1 - sqrt(1 - 2 zeta^2)) / 3, 9 rpm), its amplitude
# 1 / (2 zeta sqrt(1 - zeta^2)) within 3 % (the frames' speed change flattens the top); a
# channel without a resonance has no peak; the JSON keys, the CSV rows, the page with its
# PNG map of the documented size; the refusals (a steady recording, a --rpm range outside
# the recording's, --recording without --tach, the bench options without --recording).
source "$(dirname "$0")/lib.sh"

expect 0 "campbell --rpm --json (the model alone)" -- "$G" campbell --rpm 15000:30000 --json
FN=$("$PY" -c "import json; d=json.load(open('out')); print(repr(d['modes'][0]['frequency_hz'][0]))")
"$PY" "$HERE/campbell_make_data.py" . "$FN" 0.02 || { echo "FAIL: cannot make the inputs" >&2; exit 1; }

expect 0 "campbell --recording --json" -- "$G" campbell --recording runup.h5 --tach tach_worm \
    --map-resolution 8 --rpm-step 100 --json
cp out fine.json
check "the bench map's keys and the resonance at the crossing" "
fn, zeta = $FN, 0.02
b = d['bench']
for k in ('source', 'tach', 'kind', 'channels', 'rpm', 'rpm_step', 'resolution_hz', 'sample_rate_hz', 'frames',
          'min_rpm', 'max_rpm', 'peak_window'):
    assert k in b, k
assert b['source'] == 'runup.h5' and b['tach'] == 'tach_worm' and b['kind'] == 'frequency', b['source']
assert [c['name'] for c in b['channels']] == ['acc', 'acc_flat'] and b['channels'][0]['unit'] == 'm/s2'
assert b['rpm_step'] == 100 and b['resolution_hz'] == 8 and b['sample_rate_hz'] == 16384
assert 14900 < b['rpm'][0] <= 15100 and 29900 <= b['rpm'][-1] < 30100, (b['rpm'][0], b['rpm'][-1])
# the diagram's range is the map's
assert d['rpm'][0] == b['rpm'][0] and d['rpm'][-1] == b['rpm'][-1]
xs = [x for x in d['crossings'] if x['harmonic'] == 3 and x['mode'] == 1]
assert len(xs) == 1, d['crossings']
x = xs[0]
assert abs(x['rpm'] - 60 * fn / 3) < 1e-6 * x['rpm'], x['rpm']
acc, flat = x['bench']
assert acc['channel'] == 'acc' and flat['channel'] == 'acc_flat'
for k in ('found', 'local_maximum', 'prominence_db', 'rpm', 'frequency_hz', 'amplitude', 'unit', 'rpm_difference',
          'window_rpm'):
    assert k in acc, k
shift = x['rpm'] * (1 - math.sqrt(1 - 2 * zeta * zeta))
assert acc['found'] and acc['local_maximum'], acc
assert abs(acc['rpm'] - x['rpm']) <= 0.5 * b['rpm_step'] + shift, (acc['rpm'], x['rpm'])
assert abs(acc['rpm_difference'] - (acc['rpm'] - x['rpm'])) < 1e-9
assert abs(acc['frequency_hz'] - 3 * acc['rpm'] / 60) < 1e-9
top = 1 / (2 * zeta * math.sqrt(1 - zeta * zeta))
assert abs(acc['amplitude'] / top - 1) < 0.03, (acc['amplitude'], top)
assert acc['prominence_db'] > 10, acc['prominence_db']
lo, hi = acc['window_rpm']
assert abs(lo - 0.85 * x['rpm']) <= 100 and abs(hi - 1.15 * x['rpm']) <= 100, (lo, hi)
# no resonance: a flat 0.5 along the line, no peak (under 3 dB above the window's ends)
assert flat['found'] and not flat['local_maximum'] and abs(flat['prominence_db']) < 0.5, flat
assert abs(flat['amplitude'] / 0.5 - 1) < 0.02, flat['amplitude']
"

expect 0 "campbell --recording, the default map (500 rpm bins, frames of 4096)" -- "$G" campbell \
    --recording runup.h5 --tach tach_worm --channel acc --json
check "the default bins: the resonance within half a bin of the crossing" "
x = [x for x in d['crossings'] if x['harmonic'] == 3][0]
step = d['bench']['rpm_step']
assert step == 500 and [c['name'] for c in d['bench']['channels']] == ['acc'], step
a = x['bench'][0]
assert len(x['bench']) == 1 and a['local_maximum'] and abs(a['rpm'] - x['rpm']) <= 0.5 * step + 10, (a, x['rpm'])
"

expect 0 "campbell --recording -o CSV" -- "$G" campbell --recording runup.h5 --tach tach_worm \
    --map-resolution 8 --rpm-step 100 -o cb.csv
"$PY" - <<'PYEOF' && pass "CSV: the map's source, one row per crossing and channel, the JSON's numbers" || fail "CSV"
import csv
import json
d = json.load(open('fine.json'))
lines = open('cb.csv').read().splitlines()
assert lines[0].startswith("# bench map: rpm-frequency map of 'runup.h5' against tach 'tach_worm'"), lines[0]
rows = list(csv.DictReader([l for l in lines if not l.startswith('#')]))
assert len(rows) == 2 * len(d['crossings']), len(rows)
for k in ('order', 'mode', 'rpm', 'channel', 'bench_found', 'bench_local_maximum', 'bench_rpm', 'bench_frequency_hz',
          'bench_amplitude', 'bench_prominence_db'):
    assert k in rows[0], k
i = 0
for x in d['crossings']:
    for b in x['bench']:
        r = rows[i]
        i += 1
        assert r['channel'] == b['channel'] and float(r['rpm']) == x['rpm'], r
        assert float(r['bench_rpm']) == b['rpm'] and float(r['bench_amplitude']) == b['amplitude'], r
        assert int(r['bench_local_maximum']) == int(b['local_maximum'])
PYEOF

expect 0 "campbell --recording -o HTML" -- "$G" campbell --recording runup.h5 --tach tach_worm \
    --map-resolution 8 --rpm-step 100 -o cb.html
"$PY" - <<'PYEOF' && pass "the page: one figure per channel, the map an embedded PNG of one column per bin and one row per line" || fail "HTML page"
import base64
import json
import re
import struct
import zlib
d = json.load(open('fine.json'))
page = open('cb.html').read()
assert page.count('<svg') >= 2 and 'Crossings' in page
maps = re.findall(r'<image[^>]*class="bench-map"[^>]*href="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
assert len(maps) == 2, len(maps)
png = base64.b64decode(maps[0])
assert png[:8] == b'\x89PNG\r\n\x1a\n'
w, h = struct.unpack('>II', png[16:24])
b = d['bench']
cols = round((d['rpm'][-1] - d['rpm'][0]) / b['rpm_step'])
top = 1.05 * max(l['order'] for l in d['lines']) * d['rpm'][-1] / 60
assert w == cols and h == int(top // b['resolution_hz']) + 1, (w, h, cols)
# the crossing's bench speed in the table
acc = [x for x in d['crossings'] if x['harmonic'] == 3][0]['bench'][0]
assert ('%g' % acc['rpm']) in page.replace('\u2009', ''), acc['rpm']
PYEOF

# refusals
expect 65 "a steady recording is refused" -- "$G" campbell --recording steady.h5 --tach tach_worm
stderr_has "is not a run-up"
stderr_has "20000"
expect 64 "a --rpm range outside the recording's" -- "$G" campbell --recording runup.h5 --tach tach_worm --rpm 5000:8000
stderr_has "is outside the speeds of 'runup.h5'"
expect 64 "--recording without --tach" -- "$G" campbell --recording runup.h5
stderr_has "--recording needs the reference"
expect 64 "--tach without --recording" -- "$G" campbell --rpm 15000:30000 --tach tach_worm
stderr_has "need --recording REC"
expect 64 "an unknown channel" -- "$G" campbell --recording runup.h5 --tach tach_worm --channel nope
expect 66 "a missing recording" -- "$G" campbell --recording missing.h5 --tach tach_worm

[ "$failures" -eq 0 ] || { echo "$failures failure(s)" >&2; exit 1; }
echo "all passed"
