#!/usr/bin/env bash
# The corruption sweep's quick subset (bench/corruption_sweep.py --quick): 100 seeded
# bit flips (for HDF5, half of them in the metadata) and truncations of the HDF5 files our
# writer makes (deflated float64, float32, uncompressed), of a shipped campaign recording
# and of the MAT v5, MAT v4, TDMS and UFF58 files we write (each with its CRC-32), each through
# `gearbench info` and `gearbench tsa`: no crash, no hang, and every mutant refused (exit
# 65/66) or read with exactly the original's samples and TSA. The full sweep (1,000
# mutants, CSV/WAV/FLAC/MAT v7.3 and campaign.ini too) and its numbers:
# docs/robustness.md. Under ASan (slower by about 5) 30 mutants.
source "$(dirname "$0")/lib.sh"
SRC="${GB_SOURCE_DIR:-$(cd "$HERE/../.." && pwd)}"
count=100
if ldd "$G" 2>/dev/null | grep -q libasan; then
    count=30
fi
"$PY" "$SRC/bench/corruption_sweep.py" --gearbench "$G" --quick --count $count --seed 11 --jobs 2 \
    --timeout 120 --json sweep.json >out 2>err
rc=$?
cat out
[ $rc -eq 0 ] && pass "corruption sweep, $count mutants: no crash, hang or silent change" ||
    fail "corruption sweep (exit $rc): $(cat err)"
"$PY" - $count <<'PYEOF' || fail "sweep.json: $(cat sweep.json | head -c 2000)"
import json, sys
d = json.load(open('sweep.json'))
t = d['targets']
assert d['count'] == int(sys.argv[1]), d['count']
assert sum(v['mutants'] for v in t.values()) == int(sys.argv[1])
for k, v in t.items():
    assert v.get('crash', 0) == 0 and v.get('hang', 0) == 0 and v.get('SILENT', 0) == 0, (k, v)
    assert v['mutants'] == v.get('detected', 0) + v.get('harmless', 0), (k, v)
# the checksums do the work: most mutants are refused
assert sum(v.get('detected', 0) for v in t.values()) >= 0.6 * int(sys.argv[1]), t
PYEOF
[ "$failures" -eq 0 ]
