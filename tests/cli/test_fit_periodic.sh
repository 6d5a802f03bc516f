#!/usr/bin/env bash
# The fit's periodic records (docs/fit.md "Periodic records", docs/model.md "The periodic
# record") on radau5, where they apply: a fit of a campaign whose bench is the model
# itself (fit_campaign.sh; beta x 2) gives the same fit.json and params.ini byte for byte
# (times and jobs aside) serially (--jobs 1), with OpenMP (--jobs 2) and, when the build
# has MPI, under `mpirun --oversubscribe -np 3`; and its one iteration lowers the cost and
# moves beta from the shipped 5e-4 towards its truth, 1e-3. (tests/cli/test_mpi.sh fits on
# CVODE, where the whole record is integrated.)
source "$(dirname "$0")/lib.sh"
export GB_NO_PROGRESS=1
source "$(dirname "$0")/fit_campaign.sh"
make_fit_campaign c 1e-8 1e-14 radau5 damping.beta_s=1e-3 || fail "building the campaign"
FIT=(fit c/campaign.ini --free damping.beta_s=2e-4:2e-3 --free inertia.gear_mass_kg --max-iter 1 --quiet)
expect 0 "fit, serial" -- "$G" "${FIT[@]}" --jobs 1 -o f1
expect 0 "fit, OpenMP 2 threads" -- "$G" "${FIT[@]}" --jobs 2 -o f2
dirs="f1 f2"
if [ "${GB_HAVE_MPI:-0}" = 1 ]; then
    MPIRUN=${GB_MPIEXEC:-mpirun}
    [ -n "$MPIRUN" ] || MPIRUN=mpirun
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none
    expect 0 "fit, mpirun -np 3" -- timeout 300 "$MPIRUN" --oversubscribe -np 3 "$G" "${FIT[@]}" --jobs 1 -o f3
    dirs="f1 f2 f3"
else
    echo "skip: this build has no MPI: the MPI run is not tested"
fi
"$PY" - $dirs <<'PYEOF' && pass "fit.json identical ($dirs; times and jobs aside)" || fail "fit.json differs"
import json, sys
def strip(d):
    for e in d['evaluations']:
        e.pop('seconds')
    d.pop('seconds'); d.pop('jobs')
    return d
runs = [strip(json.load(open(f + '/fit.json'))) for f in sys.argv[1:]]
assert len(runs[0]['evaluations']) >= 4, len(runs[0]['evaluations'])
for r in runs[1:]:
    assert r == runs[0]
PYEOF
for d in $dirs; do
    cmp -s f1/params.ini "$d/params.ini" || fail "params.ini of $d differs"
done
pass "params.ini identical"
"$PY" - <<'PYEOF' && pass "the iteration lowers the cost and moves beta towards its truth" || fail "the step: $(head -c 600 f1/fit.json)"
import json
d = json.load(open('f1/fit.json'))
p = d['parameters']['damping.beta_s']
h = d['cost_history']
assert len(h) == 2 and h[1] < h[0], h
assert p['start'] == 5e-4 and 5e-4 < p['value'] < 1e-3, p
PYEOF
exit $((failures > 0))
