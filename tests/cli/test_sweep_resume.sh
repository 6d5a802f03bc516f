#!/usr/bin/env bash
# `gearbench sweep --resume`: a sweep stopped after some points (the injected limit
# GEARBENCH_SWEEP_STOP_AFTER, and a real kill -9) and resumed gives the uninterrupted
# sweep's sweep.json / sweep.csv / sweep.html byte for byte, serial and parallel; the
# checkpoint .DIR.checkpoint.json beside DIR holds the points done and goes when the sweep
# is done; a resume with other settings is refused (exit 65 naming the setting).
source "$(dirname "$0")/lib.sh"
export GB_NO_PROGRESS=1
same_dirs() {
    for f in sweep.json sweep.csv sweep.html; do
        cmp -s "$1/$f" "$2/$f" || { fail "$3: $f differs"; return 1; }
    done
    pass "$3: sweep.json, sweep.csv, sweep.html identical"
}
GRID=(--duration 0.2 --vary friction.mu=0,0.05 --vary operation.gear_torque_Nm=4,8)

expect 0 "uninterrupted sweep" -- "$G" sweep "${GRID[@]}" --jobs 1 -o full
[ -e .full.checkpoint.json ] && fail "a finished sweep left its checkpoint"

GEARBENCH_SWEEP_STOP_AFTER=2 expect 64 "stopped after 2 points" -- "$G" sweep "${GRID[@]}" --jobs 1 -o part
stderr_has "stopped after 2 points"
[ -e part/sweep.json ] && fail "a stopped sweep wrote sweep.json"
"$PY" - <<'PY' && pass "the checkpoint holds the 2 points done" || fail "checkpoint content"
import json
d = json.load(open('.part.checkpoint.json'))
assert d['format'] == 'gearbench-sweep' and [p['index'] for p in d['points']] == [0, 1], d['points']
full = json.load(open('full/sweep.json'))
assert d['points'] == full['points'][:2]
PY
expect 65 "resume with another value list" -- "$G" sweep --duration 0.2 --vary friction.mu=0,0.07 \
    --vary operation.gear_torque_Nm=4,8 --jobs 1 --resume -o part
stderr_has "value 2 of 'friction.mu' is '0.05', not '0.07'"
expect 65 "resume with another duration" -- "$G" sweep --duration 0.3 --vary friction.mu=0,0.05 \
    --vary operation.gear_torque_Nm=4,8 --jobs 1 --resume -o part
stderr_has "simulation.duration_s"
expect 65 "resume with another analysis" -- "$G" sweep "${GRID[@]}" --samples-per-rev 512 --resume -o part
stderr_has "analysed differently"
expect 65 "resume as another shard" -- "$G" sweep "${GRID[@]}" --shard 1/2 --resume -o part
stderr_has "shard 1/1, not 1/2"
[ -e .part.checkpoint.json ] || fail "a refused resume removed the checkpoint"

expect 0 "resume" -- "$G" sweep "${GRID[@]}" --jobs 1 --resume -o part
stderr_has "resumed: 2 points from the checkpoint"
same_dirs full part "stopped + resumed = uninterrupted"
[ -e .part.checkpoint.json ] && fail "the resumed sweep left its checkpoint"

GEARBENCH_SWEEP_STOP_AFTER=1 expect 64 "parallel, stopped" -- "$G" sweep "${GRID[@]}" --jobs 2 -o par
expect 0 "parallel resume" -- "$G" sweep "${GRID[@]}" --jobs 2 --resume -o par
same_dirs full par "parallel stopped + resumed = uninterrupted"

expect 0 "resume of a finished sweep" -- "$G" sweep "${GRID[@]}" --resume -o full
stderr_has "resumed: 4 points"
expect 0 "resume with nothing to resume" -- "$G" sweep "${GRID[@]}" --resume -o fresh
stderr_has "every point runs"
same_dirs full fresh "a resume from nothing = a plain run"

ls -aR | grep -q '\.tmp\.' && fail "a temporary file was left behind"

# a real kill -9 once the first point is checkpointed (a kill inside a write may leave
# a temporary file beside the checkpoint, never a torn checkpoint)
"$G" sweep "${GRID[@]}" --jobs 1 -o killed >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 600); do
    [ -e .killed.checkpoint.json ] || [ -e killed/sweep.json ] && break
    sleep 0.05
done
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
if [ -e .killed.checkpoint.json ]; then
    "$PY" -c "import json; json.load(open('.killed.checkpoint.json'))" ||
        fail "the checkpoint left by kill -9 is not whole"
fi
expect 0 "resume after kill -9" -- "$G" sweep "${GRID[@]}" --jobs 1 --resume -o killed
same_dirs full killed "killed + resumed = uninterrupted"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all passed"
