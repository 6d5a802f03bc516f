#!/usr/bin/env bash
# End-to-end `gearbench ordermap` (docs/orders.md) on a synthesised 600 -> 3000 rpm run-up
# (tests/cli/ordermap_make_data.py: orders 1 and 2.5 of amplitude 1 and 0.4 in acc_a,
# 6 and 17 of 0.6 and 0.2 in acc_b): the fixed JSON form, the known amplitudes within
# 1 %, the map of an independent numpy/scipy twin (bench/ordermap_numpy.py: its own
# edges, spline, resampling and map over the revolutions the C run chose) within 5e-4
# of the largest amplitude with the same speed bins, one job and two giving the same
# bytes, the frequency map's order lines, every output format (JSON = --json, CSV and
# HDF5 the same numbers, the HTML page well-formed with PNGs that decode to the map's
# size), and the refusals with their messages and exit codes (64, 65, 66, 73).
source "$(dirname "$0")/lib.sh"
SRC=$(cd "$HERE/../.." && pwd)

"$PY" "$HERE/ordermap_make_data.py" . || { echo "FAIL: cannot make the inputs" >&2; exit 1; }

expect 0 "ordermap --json" -- "$G" ordermap runup.h5 --tach tach --json
cp out map.json
check "the fixed form and the known amplitudes" "
import numpy as np
assert set(['rpm', 'orders', 'channels']) <= set(d), list(d)
assert d['amplitude'] == 'peak' and d['averaging'] == 'power' and d['window'] == 'hann'
S = d['samples_per_rev']          # the fine grid: > 0.55 fs / (0.95 f_min) + 50 + 1, 5-smooth
k = S
for p in (2, 3, 5):
    while k % p == 0:
        k //= p
assert k == 1 and S % 2 == 0 and 0.55 * 25600 / (0.95 * 10.0) + 51 < S < 1700, S
assert d['window_revolutions'] == 4 and d['resolution_orders'] == 0.25
assert d['frame_samples'] == 4 * S and d['hop_samples'] == 2 * S
o = d['orders']
assert len(o) == 201 and o[0] == 0 and o[4] == 1.0 and o[-1] == 50.0, o[:5]
rpm = d['rpm']
assert all(b > a for a, b in zip(rpm, rpm[1:])) and rpm[0] < 700 and rpm[-1] > 2950, rpm
assert sorted(d['channels']) == ['acc_a', 'acc_b']
for name, want in (('acc_a', {1.0: 1.0, 2.5: 0.4}), ('acc_b', {6.0: 0.6, 17.0: 0.2})):
    c = d['channels'][name]
    assert c['unit'] == 'm/s2'
    a = np.array(c['amplitude'])
    assert a.shape == (len(rpm), len(o)), a.shape
    for k, A in want.items():
        err = np.max(np.abs(a[:, o.index(k)] / A - 1))
        assert err < 0.01, (name, k, err)
"
FE=$("$PY" -c "import json; print(json.load(open('map.json'))['first_edge_s'])")
R=$("$PY" -c "import json; print(json.load(open('map.json'))['revolutions'])")
if "$PY" "$SRC/bench/ordermap_numpy.py" runup.h5 tach 50 0.25 twin.json --first-edge "$FE" --revolutions "$R" 2>/dev/null; then
    "$PY" - <<'PYEOF' && pass "the numpy twin's map: the same bins, amplitudes within 5e-4" || fail "numpy twin"
import json
import numpy as np
a, b = json.load(open('map.json')), json.load(open('twin.json'))
assert a['rpm'] == b['rpm'] and a['frames_per_bin'] == b['frames_per_bin'] and a['rpm_step'] == b['rpm_step']
assert a['orders'] == b['orders']
for n in a['channels']:
    x, y = np.array(a['channels'][n]['amplitude']), np.array(b['channels'][n]['amplitude'])
    e = np.max(np.abs(x - y)) / np.max(x)
    print(n, 'twin difference', e)
    assert e < 5e-4, (n, e)
PYEOF
else
    fail "the numpy twin did not run"
fi

expect 0 "--jobs 1" -- "$G" ordermap runup.h5 --tach tach --json --jobs 1
cp out j1.json
expect 0 "--jobs 2" -- "$G" ordermap runup.h5 --tach tach --json --jobs 2
cmp -s j1.json out && cmp -s j1.json map.json && pass "one job and two: the same bytes" || fail "jobs change the map"

expect 0 "options: resolution, rpm step, overlap, orders" -- "$G" ordermap runup.h5 --tach tach --channels acc_b \
    --resolution 0.1 --rpm-step 25 --overlap 75 --orders-max 20 --json
check "resolution 0.1, 25 rpm bins, 75 % overlap" "
assert list(d['channels']) == ['acc_b'] and d['window_revolutions'] == 10 and d['rpm_step'] == 25
S = d['samples_per_rev']
assert d['hop_samples'] == round(10 * S * 0.25) and d['frame_samples'] == 10 * S
assert len(d['orders']) == 201 and d['orders'][-1] == 20.0
assert all(abs(r / 25 - round(r / 25)) < 1e-12 for r in d['rpm'])
"

expect 0 "--frequency --json" -- "$G" ordermap runup.h5 --tach tach --frequency --resolution 10 --max-frequency 1000 --json
check "the frequency map: axis in Hz, order 6 of acc_b at 6 rpm / 60" "
import numpy as np
assert 'frequency_hz' in d and 'orders' not in d and d['kind'] == 'frequency'
f = np.array(d['frequency_hz'])
assert f[1] == 10.0 and f[-1] == 1000.0 and d['frame_samples'] == 2560
a = np.array(d['channels']['acc_b']['amplitude'])
for i, r in enumerate(d['rpm']):
    f6 = 6 * r / 60
    near = np.abs(f - f6) < 60
    j = np.argmax(np.where(near, a[i], -1))
    assert abs(f[j] - f6) <= 10 + 6 * d['rpm_step'] / 120 + 5, (r, f[j], f6)
"

expect 0 "-o map.json" -- "$G" ordermap runup.h5 --tach tach -o map_o.json
check_files() { "$PY" - "$@" <<'PYEOF'
import csv, json, sys
import h5py
import numpy as np
d = json.load(open('map.json'))
o = json.load(open('map_o.json'))
assert o['rpm'] == d['rpm'] and o['orders'] == d['orders']
for n in d['channels']:
    assert o['channels'][n]['amplitude'] == d['channels'][n]['amplitude']
rows = list(csv.reader(l for l in open('map.csv') if not l.startswith('#')))
assert rows[0] == ['rpm', 'orders', 'frames', 'acc_a', 'acc_b'], rows[0]
vals = np.array(rows[1:], dtype=float)
nr, no = len(d['rpm']), len(d['orders'])
assert vals.shape == (nr * no, 5)
assert np.array_equal(vals[:, 3].reshape(nr, no), np.array(d['channels']['acc_a']['amplitude']))
f = h5py.File('map.h5', 'r')
assert f['meta'].attrs['domain'] in (b'ordermap', 'ordermap')
assert int(f['meta'].attrs['n_rpm']) == nr and int(f['meta'].attrs['n_axis']) == no
assert np.array_equal(f['channels']['acc_b'][()].reshape(nr, no), np.array(d['channels']['acc_b']['amplitude']))
assert np.array_equal(f['channels']['rpm'][()], np.array(d['rpm']))
assert np.array_equal(f['channels']['orders'][()], np.array(d['orders']))
PYEOF
}
expect 0 "-o map.csv" -- "$G" ordermap runup.h5 --tach tach -o map.csv
expect 0 "-o map.h5" -- "$G" ordermap runup.h5 --tach tach -o map.h5
check_files && pass "JSON, CSV and HDF5 files hold the --json numbers" || fail "output files"

expect 0 "-o map.html" -- "$G" ordermap runup.h5 --tach tach -o map.html
grep -qF -- "-> 'map.html'" out || fail "summary lacks the output: $(cat out)"
"$PY" - <<'PYEOF' && pass "the page: well-formed, self-contained, PNGs that decode to the map" || fail "HTML page"
import base64, json, re, struct, zlib
from html.parser import HTMLParser
d = json.load(open('map.json'))
html = open('map.html', encoding='utf-8').read()
assert html.startswith('<!DOCTYPE html>') and html.rstrip().endswith('</html>')
VOID = {'meta', 'link', 'br', 'img', 'hr', 'input', 'col', 'wbr', 'source'}
class P(HTMLParser):
    def __init__(self):
        super().__init__()
        self.stack = []
    def handle_starttag(self, tag, attrs):
        if tag not in VOID:
            self.stack.append(tag)
    def handle_startendtag(self, tag, attrs):
        pass
    def handle_endtag(self, tag):
        if tag in VOID:
            return
        assert self.stack and self.stack[-1] == tag, (tag, self.stack[-5:])
        self.stack.pop()
p = P()
p.feed(html)
p.close()
assert p.stack == [], p.stack
assert 'http://' not in html.replace('http://www.w3.org/2000/svg', '') and 'https://' not in html
uris = re.findall(r'href="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
assert len(uris) == 4, len(uris)          # two maps, two colour bars
nr, no = len(d['rpm']), len(d['orders'])
rows = round((d['rpm'][-1] - d['rpm'][0]) / d['rpm_step']) + 1
for k, u in enumerate(uris):
    png = base64.b64decode(u)
    assert png[:8] == b'\x89PNG\r\n\x1a\n'
    pos, idat, ihdr = 8, b'', None
    while pos < len(png):
        n, = struct.unpack('>I', png[pos:pos + 4])
        kind, body = png[pos + 4:pos + 8], png[pos + 8:pos + 8 + n]
        assert zlib.crc32(kind + body) == struct.unpack('>I', png[pos + 8 + n:pos + 12 + n])[0]
        if kind == b'IHDR':
            ihdr = struct.unpack('>IIBBBBB', body)
        elif kind == b'IDAT':
            idat += body
        pos += 12 + n
    w, h, depth, colour = ihdr[:4]
    assert depth == 8 and colour == 6
    want = (no, rows) if k % 2 == 0 else (1, 256)
    assert (w, h) == want, ((w, h), want)
    raw = zlib.decompress(idat)
    assert len(raw) == h * (1 + 4 * w)
for name in d['channels']:
    assert '>%s</h2>' % name in html or name in html
PYEOF

# refusals
expect 64 "no tach" -- "$G" ordermap runup.h5
stderr_has "no reference tach: give --tach CH"
expect 64 "resolution not 1/W" -- "$G" ordermap runup.h5 --tach tach --resolution 0.3
stderr_has "--resolution 0.3 is not 1/W orders"
expect 64 "orders-max at S/2" -- "$G" ordermap runup.h5 --tach tach --samples-per-rev 64 --orders-max 32
stderr_has "--orders-max 32 is not below S/2 = 32"
expect 0 "--samples-per-rev: at least S points per revolution" -- "$G" ordermap runup.h5 --tach tach --samples-per-rev 4000 --orders-max 5 --json
check "the grid at 4000 per revolution" "assert d['samples_per_rev'] == 4000, d['samples_per_rev']"
expect 64 "--max-frequency without --frequency" -- "$G" ordermap runup.h5 --tach tach --max-frequency 100
stderr_has "--max-frequency needs --frequency"
expect 64 "bad overlap" -- "$G" ordermap runup.h5 --tach tach --overlap 99
stderr_has "--overlap"
expect 64 "unknown option" -- "$G" ordermap runup.h5 --tach tach --orders-mx 5
stderr_has "did you mean --orders-max?"
expect 64 "unknown tach" -- "$G" ordermap runup.h5 --tach tachx
expect 64 "no ppr" -- "$G" ordermap noppr.h5 --tach tach
stderr_has "has no ppr attribute: give --ppr N"
expect 65 "fewer revolutions than one frame" -- "$G" ordermap short.h5 --tach tach --resolution 0.01
stderr_has "fewer than one frame of 100"
expect 66 "missing input" -- "$G" ordermap nothere.h5 --tach tach
expect 73 "output folder missing" -- "$G" ordermap runup.h5 --tach tach -o nodir/map.json
[ ! -e nodir ] || fail "a folder was created"
expect 64 "-o names the input" -- "$G" ordermap runup.h5 --tach tach -o runup.h5

[ "$failures" -eq 0 ] || { echo "$failures failure(s)" >&2; exit 1; }
echo "all passed"
