#!/usr/bin/env bash
# The kill -9 tier (docs/robustness.md, "Outputs and faults"): KILL_RUNS (default 100)
# runs of validate, simulate and sweep (and sweep without RENAME_EXCHANGE, the linked
# layout), each rewriting an existing output with the other of two known contents while
# the shim slows every rename by KILL_RENAME_US (default 30 ms, as on a slow NFS
# server), killed with SIGKILL after a seeded random delay within the run's length.
# After each kill the output must be entirely the old set or entirely the new one;
# then a run to its end must leave the other set and no leftover of the killed run.
# (simulate writes CSV here: HDF5 files carry their write time, and the commit of one
# file is the same rename whatever its format; the fault tier covers HDF5.)
source "$(dirname "$0")/../cli/lib.sh"
source "$HERE/fault_lib.sh"
export SIM_TARGET=sim.csv
RUNS=${KILL_RUNS:-100}
SLOW=${KILL_RENAME_US:-30000}
RANDOM=${KILL_SEED:-9}
declare -A STATS
mixed=0 flipped=0 kept=0 finished=0 cleaned=0 leftover_runs=0

setup() { # setup KIND: the workspace of one kind, its two contents' snapshots
    local kind=$1 cmd=${1%-fallback} env=()
    [ "$kind" != "$cmd" ] && env=(GEARBENCH_NO_RENAME_EXCHANGE=1)
    local W="$T/$kind" t; t=$(target_for "$cmd")
    mkdir -p "$W"; cd "$W" || exit 1
    run_cmd "$cmd" new "$t" "${env[@]}" && run_cmd "$cmd" new "$t" "${env[@]}" \
        || { fail "$kind: the first run failed: $(cat cmd.err)"; exit 1; }
    [ -d "$t" ] && echo "the user's own file" > "$t/notes.txt"
    snap "$t" > ../$kind.new
    run_cmd "$cmd" old "$t" "${env[@]}" || { fail "$kind: the second run failed: $(cat cmd.err)"; exit 1; }
    snap "$t" > ../$kind.old
    [ "$kind" = sweep-fallback ] && { [ -L "$t" ] || fail "$kind: '$t' is not a link"; }
    # the length of a slowed run, for the kill delays (ms)
    local t0 t1; t0=$(date +%s%N)
    run_cmd "$cmd" new "$t" "${env[@]}" LD_PRELOAD="$SHIM" GB_FAULT_SLEEP_US="$SLOW"
    t1=$(date +%s%N); echo $(( (t1 - t0) / 1000000 )) > ../$kind.ms
    echo new > ../$kind.state
    cd "$T" || exit 1
}
KINDS=(validate simulate sweep sweep-fallback)
for k in "${KINDS[@]}"; do setup "$k"; done

for i in $(seq 1 "$RUNS"); do
    r=$((RANDOM % 10))
    kind=${KINDS[$(( r < 1 ? 0 : r < 5 ? 1 : r < 8 ? 2 : 3 ))]}
    cmd=${kind%-fallback} env=()
    [ "$kind" != "$cmd" ] && env=(GEARBENCH_NO_RENAME_EXCHANGE=1)
    cd "$T/$kind" || exit 1
    t=$(target_for "$cmd")
    now=$(cat ../$kind.state); other=old; [ "$now" = old ] && other=new
    # half the kills anywhere in the run, half in its second half (where the commit is)
    ms=$(cat ../$kind.ms)
    if [ $((RANDOM % 2)) = 0 ]; then delay=$(( RANDOM % (ms + 1) )); else delay=$(( ms / 2 + RANDOM % (ms * 6 / 10 + 1) )); fi
    mapfile -t a < <(args_for "$cmd" "$other" "$t")
    env "${env[@]}" LD_PRELOAD="$SHIM" GB_FAULT_SLEEP_US="$SLOW" "$G" "${a[@]}" >/dev/null 2>cmd.err &
    pid=$!
    sleep "$(printf '0.%03d' "$delay")" 2>/dev/null || sleep "$((delay / 1000))"
    kill -9 "$pid" 2>/dev/null
    { wait "$pid"; } 2>/dev/null; rc=$?
    s=$(state "$t" ../$kind.old ../$kind.new -)
    case "$s" in
    old | new) ;;
    *) mixed=$((mixed + 1)); fail "run $i ($kind, killed after $delay ms): the output is $s" ;;
    esac
    if [ "$rc" = 137 ]; then
        if [ "$s" = "$now" ]; then kept=$((kept + 1)); else flipped=$((flipped + 1)); fi
    else
        finished=$((finished + 1))
        [ "$rc" = 0 ] && [ "$s" = "$other" ] || fail "run $i ($kind) ended with exit $rc and output $s: $(cat cmd.err)"
    fi
    STATS[$kind]=$(( ${STATS[$kind]:-0} + 1 ))
    left=$(leftovers . "$t")
    if [ -n "$left" ]; then
        leftover_runs=$((leftover_runs + 1))
        # the next run into the same target removes them (and writes the other set)
        [ "$s" = old ] && next=new || next=old
        run_cmd "$cmd" "$next" "$t" "${env[@]}" || fail "run $i ($kind): the clean-up run failed: $(cat cmd.err)"
        s2=$(state "$t" ../$kind.old ../$kind.new -)
        [ "$s2" = "$next" ] || fail "run $i ($kind): after the clean-up run the output is $s2, not $next"
        left2=$(leftovers . "$t")
        [ -z "$left2" ] && cleaned=$((cleaned + 1)) || fail "run $i ($kind): the next run left: $left2"
        s=$s2
    fi
    echo "$s" > ../$kind.state
done
cd "$T" || exit 1
per=$(for k in "${KINDS[@]}"; do printf '%s %s, ' "$k" "${STATS[$k]:-0}"; done)
echo "kill tier: $RUNS runs (${per%, }); $mixed mixed; killed with the old set kept: $kept, with the new set in place: $flipped; finished before the kill: $finished; $leftover_runs left temporaries, $cleaned cleaned by the next run"
[ "$mixed" = 0 ] && pass "no mixed output in $RUNS kill -9 runs" || fail "$mixed mixed outputs"
[ "$failures" -eq 0 ] || { echo "$failures failure(s)" >&2; exit 1; }
echo "all kill-tier checks passed"
