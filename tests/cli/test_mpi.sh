#!/usr/bin/env bash
# `gearbench sweep` and `gearbench fit` under MPI (docs/mpi.md), with Open MPI's mpirun on
# this machine (3 ranks oversubscribed on its cores): the outputs of the serial run
# (--jobs 1), of OpenMP (--jobs 2) and of `mpirun -np 3` are the same byte for byte: a
# 6-point sweep's sweep.json, sweep.csv and sweep.html; a fit's params.ini and fit.json
# without its times (the keys "seconds", "jobs" and each evaluation's "seconds" are taken
# out: wall times and the thread count, nothing computed). Also: MPI with --jobs 2 per
# rank; --shard under MPI merging into the whole grid; only rank 0 prints (one summary
# line, one JSON document); a sweep stopped under MPI and resumed; a failing point kept
# (65) as in the serial run; the failure paths end the whole job with the right code and
# rank 0's message, no hang (a bad value 78 before any work, an output folder rank 0
# cannot create 73, a fit's bad --free 64, a rank failing alone 66 after the 10 s wait).
# Skipped (exit 0, saying so) when the build has no MPI.
source "$(dirname "$0")/lib.sh"
export GB_NO_PROGRESS=1
if [ "${GB_HAVE_MPI:-0}" != 1 ]; then
    # what a build without MPI does under a launcher: it refuses rather than run the job
    # once per rank (the launcher's environment, as mpirun -np 3 sets it for rank 0)
    OMPI_COMM_WORLD_SIZE=3 OMPI_COMM_WORLD_RANK=0 expect 64 "a build without MPI under mpirun" -- \
        env OMPI_COMM_WORLD_SIZE=3 OMPI_COMM_WORLD_RANK=0 "$G" sweep --vary friction.mu=0,0.1 -o x
    stderr_has "built without MPI"
    [ -e x ] && fail "the refused sweep created its folder"
    echo "skip: this build has no MPI (install libopenmpi-dev and openmpi-bin, re-run cmake): the MPI runs are not tested"
    exit $((failures > 0))
fi
MPIRUN=${GB_MPIEXEC:-mpirun}
[ -n "$MPIRUN" ] || MPIRUN=mpirun
# CI runs as root: Open MPI refuses root unless told twice
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# no network but loopback in CI: keep Open MPI to this host's shared memory
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none
mpi() { local n=$1; shift; timeout 300 "$MPIRUN" --oversubscribe -np "$n" "$@"; }
same_sweep() {
    for f in sweep.json sweep.csv sweep.html; do
        cmp -s "$1/$f" "$2/$f" || { fail "$3: $f differs"; return 1; }
    done
    pass "$3: sweep.json, sweep.csv, sweep.html identical"
}

# ---- sweep: 6 points ------------------------------------------------------------------
GRID=(--duration 0.1 --vary friction.mu=0,0.02,0.04 --vary operation.gear_torque_Nm=4,8)
expect 0 "sweep, serial" -- "$G" sweep "${GRID[@]}" --jobs 1 -o s1
expect 0 "sweep, OpenMP 2 threads" -- "$G" sweep "${GRID[@]}" --jobs 2 -o s2
same_sweep s1 s2 "serial = OpenMP"
expect 0 "sweep, mpirun -np 3" -- mpi 3 "$G" sweep "${GRID[@]}" --jobs 1 -o s3 --json
same_sweep s1 s3 "serial = MPI 3 ranks"
stderr_has "6 of 6 points (shard 1/1, 3 ranks x 1 thread)"
[ "$(grep -c 'gearbench sweep: ' err)" = 1 ] && pass "one summary line (rank 0's)" \
    || fail "summary lines: $(cat err)"
"$PY" -c "import json; d = json.load(open('out')); assert len(d['points']) == 6" \
    && pass "one JSON document on stdout" || fail "stdout is not one sweep document: $(head -c 300 out)"
expect 0 "sweep, mpirun -np 2 x --jobs 2" -- mpi 2 "$G" sweep "${GRID[@]}" --jobs 2 -o s4
same_sweep s1 s4 "serial = MPI 2 ranks x 2 threads"
# --shard stays: a shard spread over ranks, merged with one run serially
expect 0 "shard 1/2 over 3 ranks" -- mpi 3 "$G" sweep "${GRID[@]}" --jobs 1 --shard 1/2 -o p1
expect 0 "shard 2/2 serial" -- "$G" sweep "${GRID[@]}" --jobs 1 --shard 2/2 -o p2
expect 0 "merge" -- "$G" sweep --merge p1 p2 -o pm
same_sweep s1 pm "shards under MPI merged = serial"
ls -a | grep -q '\.checkpoint\.json' && fail "a checkpoint was left behind" || pass "no checkpoint left"

# a stopped sweep resumed under MPI (its checkpoint is rank 0's, after each round of
# 3 ranks x 1 point): the same outputs as the uninterrupted serial run
GEARBENCH_SWEEP_STOP_AFTER=2 expect 64 "sweep stopped after a round" -- \
    mpi 3 env GEARBENCH_SWEEP_STOP_AFTER=2 "$G" sweep "${GRID[@]}" --jobs 1 -o r3
[ -s .r3.checkpoint.json ] && pass "the checkpoint is there" || fail "no checkpoint after the stop"
"$PY" -c "import json; d = json.load(open('.r3.checkpoint.json')); assert len(d['points']) == 3, len(d['points'])" \
    && pass "the checkpoint holds the first round's 3 points" || fail "checkpoint content"
expect 0 "resumed under MPI" -- mpi 3 "$G" sweep "${GRID[@]}" --jobs 1 --resume -o r3
stderr_has "resumed: 3 points from the checkpoint"
same_sweep s1 r3 "stopped and resumed under MPI = serial"

# a point that fails (too short for a tach edge) is kept with its error, exit 65, on any
# number of ranks
BAD=(--vary simulation.duration_s=0.1,0.002,0.11)
expect 65 "a failing point, serial" -- "$G" sweep "${BAD[@]}" --jobs 1 -o b1
expect 65 "a failing point, MPI" -- mpi 3 "$G" sweep "${BAD[@]}" --jobs 1 -o b3
[ "$(grep -c 'point 1 (simulation.duration_s=0.002)' err)" = 1 ] && pass "its message once" \
    || fail "messages: $(cat err)"
same_sweep b1 b3 "with a failed point: serial = MPI"

# failures: the whole job ends with rank 0's code and message, once
expect 78 "a bad value under MPI" -- mpi 3 "$G" sweep --duration 0.1 --vary friction.mu=0,x -o bad
[ "$(grep -c 'friction.mu' err)" -ge 1 ] && pass "the bad value named" || fail "no message: $(cat err)"
[ -e bad ] && fail "a refused sweep created its folder"
touch afile
expect 73 "an output folder rank 0 cannot create" -- mpi 3 "$G" sweep "${GRID[@]}" -o afile/sub
stderr_has "afile"

# ---- fit: 2 free parameters, 1 iteration ------------------------------------------------
source "$(dirname "$0")/fit_campaign.sh"
make_fit_campaign c 1e-6 1e-12 cvode damping.beta_s=1e-3 || fail "building the campaign"
FIT=(fit c/campaign.ini --free damping.beta_s=4e-4:5.5e-4 --free gearbox.module_mm --max-iter 1 --quiet)
expect 0 "fit, serial" -- "$G" "${FIT[@]}" --jobs 1 -o f1
expect 0 "fit, OpenMP 2 threads" -- "$G" "${FIT[@]}" --jobs 2 -o f2
expect 0 "fit, mpirun -np 3" -- mpi 3 "$G" "${FIT[@]}" --jobs 1 -o f3
"$PY" - <<'PYEOF' && pass "fit.json: serial = OpenMP = MPI (times and jobs aside)" || fail "fit.json differs"
import json
def strip(d):
    for e in d['evaluations']:
        e.pop('seconds')
    d.pop('seconds'); d.pop('jobs')
    return d
a, b, c = (strip(json.load(open(f + '/fit.json'))) for f in ('f1', 'f2', 'f3'))
assert len(a['evaluations']) >= 5, len(a['evaluations'])
assert a == b, 'OpenMP'
assert a == c, 'MPI'
PYEOF
cmp -s f1/params.ini f2/params.ini && cmp -s f1/params.ini f3/params.ini \
    && pass "params.ini identical" || fail "params.ini differs"
expect 64 "a fit's unknown key under MPI" -- mpi 3 "$G" fit c/campaign.ini --free inertia.worm_mas_kg -o x
[ "$(grep -c 'inertia.worm_mas_kg' err)" = 1 ] && pass "the message once (rank 0's)" \
    || fail "messages: $(cat err)"
# a rank that fails alone (rank 1 cannot open its campaign) while the others go on: it
# ends the job after its wait with its own code and message
cat > alone.sh <<EOS
#!/bin/sh
if [ "\$OMPI_COMM_WORLD_RANK" = 1 ]; then exec "$G" fit nowhere.ini --free friction.mu -o fa; fi
exec "$G" fit c/campaign.ini --free friction.mu --max-iter 1 --quiet -o fa
EOS
chmod +x alone.sh
expect 66 "a rank failing alone" -- mpi 3 ./alone.sh
stderr_has "rank 1 of 3 failed while the others wait"
stderr_has "nowhere.ini"
[ -e fa ] && fail "the failed job published its folder"
exit $((failures > 0))
