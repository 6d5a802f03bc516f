#!/usr/bin/env bash
# A file output interrupted by SIGTERM or SIGINT (docs/robustness.md, "Outputs and
# faults"): the run ends by its signal, its temporary file (.NAME.tmp.PID.XXXXXX, which
# HDF5 writes as the model integrates) is removed at once rather than by the next run's
# leftover sweep, and a file that was there before is left as it was (a CSV killed
# while its rows are still in the unnamed scratch file: nothing left either).
source "$(dirname "$0")/lib.sh"
export GB_NO_PROGRESS=1
for out in sim.h5 sim.csv; do
    for sig in TERM INT; do
        echo old > "$out"
        # (a background job of a script starts with SIGINT ignored: give it back its default)
        env --default-signal=INT "$G" simulate --duration 30 -o "$out" >/dev/null 2>err &
        pid=$!
        if [ "$out" = sim.h5 ]; then
            # HDF5 is written under its temporary name as the model integrates
            for i in $(seq 1 200); do
                ls -A | grep -q "^\.$out\.tmp\." && break
                sleep 0.05
            done
            ls -A | grep -q "^\.$out\.tmp\." || fail "$out: no temporary file seen before the signal"
            sleep 0.3
        else
            # CSV's rows go to an unnamed scratch file first (its metadata comes first
            # in the file), its temporary name only at the end: killed while integrating
            sleep 1
        fi
        kill -s $sig "$pid"; wait "$pid"; rc=$?
        want=$(( 128 + $(kill -l $sig) ))
        [ "$rc" = "$want" ] && pass "$out, SIG$sig: the run ends by its signal ($rc)" \
            || fail "$out, SIG$sig: exit $rc, expected $want ($(cat err))"
        left=$(ls -A | grep "\.tmp\." || true)
        [ -z "$left" ] && pass "$out, SIG$sig: no temporary file left" || fail "$out, SIG$sig: left behind: $left"
        [ "$(cat "$out")" = old ] && pass "$out, SIG$sig: the old file as it was" || fail "$out, SIG$sig: the old file changed"
    done
done
if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all signal tests passed"
