#!/usr/bin/env bash
# The fault-injection tier (docs/robustness.md, "Outputs and faults"): validate,
# simulate and sweep each rewrite an existing output while the shim fails their k-th
# write (EIO or ENOSPC), fsync, rename, mkdir, open for writing (k = 1..N, N counted
# by a clean run) and a sample of their own allocations. After every run: the exit
# code is the class's (74 write/fsync, 73 rename/mkdir/open, 71 allocation) or 0,
# never a signal; the output is byte for byte the old one or the complete new one
# (exit 0: the new one); nothing temporary is left beside it. "write-full" fails every
# write from the k-th on with ENOSPC (a disk that stays full, k = 1, N/2, N). Then the same for the
# renames and writes of the fallback without RENAME_EXCHANGE (the linked layout, and
# the conversion of a plain folder to it), and the renames without links either.
source "$(dirname "$0")/../cli/lib.sh"
source "$HERE/fault_lib.sh"

declare -A WANT=([write]=74 [fsync]=74 [rename]=73 [mkdir]=73 [open]=73 [malloc]=71)
declare -A SEEN
runs=0 mixed=0
RANDOM=13
CAP=${FAULT_CAP:-12}                     # at most so many k per class (every k below)
MALLOC_SAMPLE=${FAULT_MALLOC_SAMPLE:-8}  # allocations: a seeded sample of so many k

# tier CMD OPS [env...]: every fault of OPS into CMD's existing output
tier() {
    local cmd=$1 ops=$2; shift 2
    case " ${FAULT_ONLY:-$cmd} " in *" $cmd "*) ;; *) return ;; esac   # FAULT_ONLY="sweep ..."
    local t; t=$(target_for "$cmd")
    local W="$T/w-$cmd-$#" P="$T/p-$cmd-$#"
    rm -rf "$W" "$P"; mkdir -p "$W" "$P"; cd "$W" || return
    # twice: without RENAME_EXCHANGE the second run makes the linked layout
    run_cmd "$cmd" old "$t" "$@" && run_cmd "$cmd" old "$t" "$@" || { fail "$cmd: the old run failed: $(cat cmd.err)"; return; }
    [ -d "$t" ] && echo "the user's own file" > "$t/notes.txt"
    cp -a "$t" "$P/old"; [ -L "$t" ] && cp -a "$(readlink "$t")" "$P/"
    snap "$t" > "$P/old.snap"
    run_cmd "$cmd" new "$t" GB_FAULT_COUNTS="$P/counts" LD_PRELOAD="$SHIM" "$@" \
        || { fail "$cmd: the new run failed: $(cat cmd.err)"; return; }
    snap "$t" > "$P/new.snap"
    cp -aL "$t" "$P/new"
    for op in $ops; do
        local n; n=$(awk -v op="${op%-full}" '$1 == op { print $2 }' "$P/counts")
        [ "${n:-0}" -gt 0 ] || { fail "$cmd: no $op call counted"; continue; }
        local ks; ks=$(seq 1 "$n") sticky=0
        if [ "$op" = write-full ]; then   # a disk that stays full from the k-th write on
            op=write sticky=1; n=$(awk '$1 == "write" { print $2 }' "$P/counts"); ks="1 $(( (n + 1) / 2 )) $n"
        fi
        if [ "$op" = malloc ]; then   # a seeded sample of the allocations
            ks=$(for i in $(seq 1 "$MALLOC_SAMPLE"); do echo $(( (RANDOM * 32768 + RANDOM) % n + 1 )); done | sort -n -u)
        elif [ "$n" -gt "$CAP" ] && [ "$sticky" = 0 ]; then    # the first, the last and a seeded sample between
            ks=$( (echo 1; echo "$n"; for i in $(seq 1 $((CAP - 2))); do echo $(( RANDOM % n + 1 )); done) | sort -n -u)
        fi
        for k in $ks; do
            rm -rf "$t" ".$t".v.* ; cp -a "$P/old" "$t"
            [ -L "$t" ] && cp -a "$P/$(readlink "$t")" .
            local e=EIO; [ $((k % 2)) = 0 ] || [ "$sticky" = 1 ] && e=ENOSPC
            : > cmd.err
            run_cmd "$cmd" new "$t" LD_PRELOAD="$SHIM" GB_FAULT_OP="$op" GB_FAULT_K="$k" GB_FAULT_ERRNO="$e" GB_FAULT_STICKY=$sticky "$@"
            local rc=$? s; s=$(state "$t" "$P/old.snap" "$P/new.snap" "$P/new")
            # a sweep whose point failed is written whole, with that point's error
            [ "$s" = mixed ] && [ "$cmd" = sweep ] && [ "$rc" != 0 ] && sweep_whole "$t" "$P/new" && s=new-failed-points
            runs=$((runs + 1))
            SEEN[$op:$rc]=$(( ${SEEN[$op:$rc]:-0} + 1 ))
            local what="$cmd ${*:-} $op k=$k/$n $e"; [ "$sticky" = 1 ] && what="$what, sticky"
            [ "$s" = mixed ] && mixed=$((mixed + 1))
            if [ "$rc" -ge 128 ]; then fail "$what: killed by signal $((rc - 128)): $(cat cmd.err)"
            elif [ "$rc" = 0 ] && [ "$s" != new ]; then fail "$what: exit 0 but the output is $s"
            elif [ "$rc" != 0 ] && [ "$rc" != "${WANT[$op]}" ]; then fail "$what: exit $rc, expected ${WANT[$op]}: $(cat cmd.err)"
            elif [ "$s" != old ] && [ "$s" != new ] && [ "$s" != new-failed-points ]; then fail "$what: exit $rc, the output is $s"
            fi
            local left; left=$(leftovers . "$t")
            [ -z "$left" ] || fail "$what: left behind: $left"
        done
    done
    cd "$T" || return
}

tier validate "write write-full fsync rename mkdir open malloc"
tier simulate "write write-full fsync rename open malloc"
tier sweep "write write-full fsync rename mkdir open malloc"
# the fallback (no RENAME_EXCHANGE): the linked layout, then a plain folder converted
tier sweep "write rename" GEARBENCH_NO_RENAME_EXCHANGE=1
tier sweep "rename" GEARBENCH_NO_RENAME_EXCHANGE=1 GEARBENCH_NO_SYMLINK=1   # two renames (exFAT)
fallback_convert() {
    local W="$T/w-convert" t=swp; rm -rf "$W"; mkdir -p "$W"; cd "$W" || return
    run_cmd sweep old $t; snap $t > ../old.snap; cp -a $t ../convert-old
    run_cmd sweep new $t GEARBENCH_NO_RENAME_EXCHANGE=1; snap $t > ../new.snap
    [ -L $t ] || fail "fallback: '$t' is not a link after the conversion"
    for k in 1 2 3 4 5 6; do
        rm -rf $t .$t.v.*; cp -a ../convert-old $t
        run_cmd sweep new $t LD_PRELOAD="$SHIM" GB_FAULT_OP=rename GB_FAULT_K=$k GEARBENCH_NO_RENAME_EXCHANGE=1
        local rc=$? s; s=$(state $t ../old.snap ../new.snap -)
        runs=$((runs + 1)); SEEN[convert-rename:$rc]=$(( ${SEEN[convert-rename:$rc]:-0} + 1 ))
        [ "$s" = mixed ] && mixed=$((mixed + 1))
        { [ "$rc" = 0 ] && [ "$s" = new ]; } || { [ "$rc" = 73 ] && [ "$s" = old ]; } \
            || fail "fallback conversion, rename k=$k: exit $rc, output $s: $(cat cmd.err)"
        local left; left=$(leftovers . $t)
        [ -z "$left" ] || fail "fallback conversion, rename k=$k: left behind: $left"
    done
    cd "$T" || return
}
case " ${FAULT_ONLY:-sweep} " in *" sweep "*) fallback_convert ;; esac

summary=$(for key in "${!SEEN[@]}"; do echo "$key x${SEEN[$key]}"; done | sort | tr '\n' ' ')
echo "fault tier: $runs runs, $mixed mixed outputs; op:exit counts: $summary"
[ "$mixed" = 0 ] && pass "no mixed output in $runs faulted runs" || fail "$mixed mixed outputs"
[ "$failures" -eq 0 ] || { echo "$failures failure(s)" >&2; exit 1; }
echo "all fault-tier checks passed"
