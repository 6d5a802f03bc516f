#!/usr/bin/env bash
# End-to-end `gearbench sweep` on the shipped parameters (0.2 s per point): a 2 x 2
# grid in the documented order (last --vary fastest), --jobs 1 = --jobs 2 byte for
# byte, the shards 1/3..3/3 partition the grid and --merge restores the unsharded
# sweep.json / sweep.csv / sweep.html byte for byte; merge refusals; the exit codes
# of bad input (64 usage and bad shards, 65 parts that do not merge, 66 a missing
# folder, 73 cannot create DIR, 78 unknown key or bad value in --vary).
source "$(dirname "$0")/lib.sh"
export GB_NO_PROGRESS=1
same_dirs() {
    for f in sweep.json sweep.csv sweep.html; do
        cmp -s "$1/$f" "$2/$f" || { fail "$3: $f differs"; return 1; }
    done
    pass "$3: sweep.json, sweep.csv, sweep.html identical"
}

GRID=(--duration 0.2 --vary friction.mu=0,0.05 --vary operation.gear_torque_Nm=4,8)
expect 0 "sweep 2 x 2, 2 threads" -- "$G" sweep "${GRID[@]}" --jobs 2 -o whole
stderr_has "4 of 4 points"
"$PY" - <<'EOF' && pass "grid order, values, physics" || fail "grid order, values or physics"
import json, csv
d = json.load(open('whole/sweep.json'))
assert d['format'] == 'gearbench-sweep' and d['schema_version'] == 1
assert [a['key'] for a in d['grid']['axes']] == ['friction.mu', 'operation.gear_torque_Nm']
want = [(0, 4), (0, 8), (0.05, 4), (0.05, 8)]            # the last --vary fastest
got = [(p['values']['friction.mu'], p['values']['operation.gear_torque_Nm']) for p in d['points']]
assert got == want, got
assert [p['index'] for p in d['points']] == [0, 1, 2, 3]
for p in d['points']:
    assert p['status'] == 'ok'
    assert set(p['index_tsa']) == {'bearing_worm_x', 'bearing_worm_y', 'bearing_worm_z',
                                   'bearing_gear_x', 'bearing_gear_y', 'bearing_gear_z', 'te'}
    c = p['contributions']
    assert c['worm']['z']['friction']['mean'] == 0
    mu = p['values']['friction.mu']
    assert (c['worm']['x']['friction']['mean'] == 0) == (mu == 0)
    assert abs(p['mean_rpm'] - 1200) < 1e-6
    if mu == 0:
        assert abs(p['efficiency'] - 1) < 1e-4
    else:
        assert abs(p['efficiency'] - 0.6358) < 2e-4
rows = list(csv.DictReader(open('whole/sweep.csv')))
assert [r['index'] for r in rows] == ['0', '1', '2', '3']
assert [r['friction.mu'] for r in rows] == ['0', '0', '0.05', '0.05']
assert float(rows[3]['efficiency']) == d['points'][3]['efficiency']
html = open('whole/sweep.html').read()
assert '<svg' in html and 'Fig. 28' in html and 'Fig. 29' in html
assert 'src="http' not in html and 'href="http' not in html      # self-contained
EOF

expect 0 "sweep --jobs 1" -- "$G" sweep "${GRID[@]}" --jobs 1 -o serial
same_dirs whole serial "parallel = serial"

for i in 1 2 3; do
    expect 0 "shard $i/3" -- "$G" sweep "${GRID[@]}" --shard "$i/3" -o "part$i"
done
"$PY" - <<'EOF' && pass "shards partition the grid ((k mod 3) + 1)" || fail "shards do not partition"
import json
seen = []
for i in (1, 2, 3):
    d = json.load(open(f'part{i}/sweep.json'))
    assert d['shard'] == {'index': i, 'count': 3, 'rule': d['shard']['rule']}
    for p in d['points']:
        assert p['index'] % 3 + 1 == i
        seen.append(p['index'])
assert sorted(seen) == [0, 1, 2, 3]
EOF
expect 0 "--merge" -- "$G" sweep --merge part3 part1 part2 -o merged
same_dirs whole merged "merge of the shards = unsharded run"

expect 65 "--merge with a shard missing" -- "$G" sweep --merge part1 part2 -o m2
stderr_has "missing"
expect 65 "--merge with a shard twice" -- "$G" sweep --merge part1 part2 part3 part2 -o m3
stderr_has "overlap"
expect 0 "another grid's shard" -- "$G" sweep --duration 0.2 --vary friction.mu=0,0.07 \
    --vary operation.gear_torque_Nm=4,8 --shard 2/3 -o foreign
expect 65 "--merge across grids" -- "$G" sweep --merge part1 foreign part3 -o m4
stderr_has "another grid"
expect 66 "--merge of a missing folder" -- "$G" sweep --merge part1 nothere -o m5
expect 64 "--merge with model options" -- "$G" sweep --merge part1 --speed-rpm 1800 -o m6
expect 64 "--merge without folders" -- "$G" sweep --merge -o m7

expect 78 "unknown key in --vary" -- "$G" sweep --vary friction.nope=1,2 -o bad
stderr_has "friction.nope"
expect 78 "bad value in --vary" -- "$G" sweep --vary friction.mu=0,abc -o bad
stderr_has "abc"
expect 78 "out-of-range value in --vary" -- "$G" sweep --vary friction.mu=0,-1 -o bad
expect 64 "empty item in --vary" -- "$G" sweep --vary friction.mu=0,,1 -o bad
expect 64 "--shard 0/2" -- "$G" sweep --vary friction.mu=0 --shard 0/2 -o bad
expect 64 "--shard 3/2" -- "$G" sweep --vary friction.mu=0 --shard 3/2 -o bad
expect 64 "--shard x" -- "$G" sweep --vary friction.mu=0 --shard x -o bad
expect 64 "--jobs 0" -- "$G" sweep --vary friction.mu=0 --jobs 0 -o bad
expect 64 "no --vary" -- "$G" sweep -o bad
expect 64 "no -o" -- "$G" sweep --vary friction.mu=0
[ -e bad ] && fail "a refused sweep created its folder"
touch afile
expect 73 "unwritable -o" -- "$G" sweep --duration 0.2 --vary friction.mu=0 -o afile/sub
expect 0 "--help" -- "$G" sweep --help
grep -q "(k mod N) + 1" out || fail "--help does not document the shard rule"
ls -aR | grep -q '\.tmp\.' && fail "a temporary file was left behind"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all passed"
