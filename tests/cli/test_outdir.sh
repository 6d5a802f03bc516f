#!/usr/bin/env bash
# Output folders end to end (docs/robustness.md, "Outputs and faults"): validate,
# sweep and synth publish their folder in one step; a second writer gets exit 75 while
# the lock is held; a file, FIFO, device or a link elsewhere is refused (73) and left
# alone; the user's own files survive a rewrite; SIGTERM/SIGINT remove the temporary
# folder; a killed run's leftovers are removed by the next run; the fallback without
# RENAME_EXCHANGE (forced) leaves a link to a complete version folder.
source "$(dirname "$0")/lib.sh"
SRC="${GB_SOURCE_DIR:-$(cd "$HERE/../.." && pwd)}"
C="$SRC/datasets/campaign/campaign.ini"
export GB_NO_PROGRESS=1
unset GEARBENCH_NO_RENAME_EXCHANGE
SW=(sweep --vary operation.worm_speed_rpm=1200,1800 --duration 0.2 --jobs 1)
only() { # only DIR NAME...: DIR's parent holds exactly these of DIR's names
    local got; got=$(cd "$(dirname "$1")" && ls -A | grep -F "$(basename "$1")" | sort | tr '\n' ' ')
    [ "$got" = "$2" ] || fail "beside $1: '$got', expected '$2'"
}

expect 0 "sweep into a new folder" -- "$G" "${SW[@]}" -o sw
echo mine > sw/notes.txt
expect 0 "sweep again: one exchange" -- "$G" "${SW[@]}" -o sw
[ "$(cat sw/notes.txt)" = mine ] && pass "the user's file survives" || fail "notes.txt lost"
only sw ".sw.lock sw "

# the lock: held by another process, the second writer fails at once with 75
# flock holds the lock until it is killed below (not for a fixed time: a slow machine
# must not see the lock released before both writers have tried)
flock -o .sw.lock sh -c 'echo $$ > holder.pid; exec sleep 300' > /dev/null 2>&1 &
holder=$!
for _ in $(seq 100); do [ -s holder.pid ] && break; sleep 0.1; done
expect 75 "sweep while another writer holds the lock" -- "$G" "${SW[@]}" -o sw
stderr_has "another gearbench is writing 'sw' (it holds './.sw.lock')"
expect 75 "validate while the lock is held" -- "$G" validate "$C" --tests 1200rpm_4Nm -o sw
kill "$holder" 2>/dev/null
kill "$(cat holder.pid)" 2>/dev/null
wait "$holder" 2>/dev/null
rm -f holder.pid
expect 0 "sweep after the lock is released" -- "$G" "${SW[@]}" -o sw

# refusals, the target left as it was
echo data > plain
expect 73 "validate -o a file" -- "$G" validate "$C" --tests 1200rpm_4Nm -o plain
stderr_has "cannot write to 'plain': it exists and is a file, not a folder"
[ "$(cat plain)" = data ] || fail "the file was changed"
mkfifo fifo
expect 73 "sweep -o a FIFO" -- "$G" "${SW[@]}" -o fifo
stderr_has "it exists and is a FIFO, not a folder"
expect 73 "sweep -o a device" -- "$G" "${SW[@]}" -o /dev/null
stderr_has "'/dev/null': it exists and is a device"
mkdir elsewhere; ln -s elsewhere link
expect 73 "synth -o a link elsewhere" -- "$G" synth --duration 0.5 --tests 1200rpm_4Nm -o link
stderr_has "refusing to replace 'link': it is a symbolic link to 'elsewhere'"
[ -z "$(ls -A elsewhere)" ] || fail "something was written through the link"
mkdir -p here/inner
(cd here/inner && "$G" "${SW[@]}" -o .. >../../out 2>../../err); rc=$?
[ "$rc" = 73 ] && pass "sweep -o the folder holding the current one (exit 73)" || fail "-o ..: exit $rc"
stderr_has "it holds the current folder"

# SIGTERM and SIGINT: the temporary folder goes, the old output stays
for sig in TERM INT; do
    # (a background job of a script starts with SIGINT ignored: give it back its default)
    env --default-signal=INT "$G" sweep --vary operation.worm_speed_rpm=1200,1500,1800,2100 --duration 2 \
        --jobs 1 -o sw >/dev/null 2>&1 &
    pid=$!
    for i in $(seq 1 50); do ls -d sw.tmp.* >/dev/null 2>&1 && break; sleep 0.05; done
    kill -s $sig "$pid"; wait "$pid"; rc=$?
    want=$(( 128 + $(kill -l $sig) ))
    [ "$rc" = "$want" ] && pass "SIG$sig: the run ends by its signal ($rc)" || fail "SIG$sig: exit $rc, expected $want"
    only sw ".sw.lock sw "
    [ "$(cat sw/notes.txt)" = mine ] || fail "SIG$sig: the old output changed"
done

# a killed run's leftovers (its temporary folder, a half-removed old set) are removed
mkdir sw.tmp.Kill9x && echo '{' > sw.tmp.Kill9x/sweep.json
mkdir .sw.v.Kill9y
mkdir sw.tmp.user            # not our name pattern: kept
expect 0 "sweep after a killed run" -- "$G" "${SW[@]}" -o sw
only sw ".sw.lock sw sw.tmp.user "

# the fallback: a link to a complete version folder, replaced by one rename
expect 0 "sweep without RENAME_EXCHANGE" -- env GEARBENCH_NO_RENAME_EXCHANGE=1 "$G" "${SW[@]}" -o sw
[ -L sw ] && case "$(readlink sw)" in .sw.v.??????) true ;; *) false ;; esac \
    && pass "sw is a link to .sw.v.XXXXXX" || fail "sw: $(ls -la sw)"
v1=$(readlink sw)
expect 0 "sweep without RENAME_EXCHANGE again" -- env GEARBENCH_NO_RENAME_EXCHANGE=1 "$G" "${SW[@]}" -o sw
[ "$(readlink sw)" != "$v1" ] && [ ! -e "$v1" ] && pass "a new version, the old one removed" || fail "versions: $(ls -A)"
[ "$(cat sw/notes.txt)" = mine ] || fail "notes.txt lost in the fallback"
expect 0 "sweep --merge reads through the link" -- "$G" sweep --merge sw -o merged
expect 0 "sweep with RENAME_EXCHANGE again: a folder" -- "$G" "${SW[@]}" -o sw
[ -d sw ] && [ ! -L sw ] && pass "sw is a folder again" || fail "sw: $(ls -la sw)"
only sw ".sw.lock sw sw.tmp.user "

# neither RENAME_EXCHANGE nor symbolic links (exFAT; forced): two renames, the old set
# moved aside first; a run killed between them (DIR absent) is rolled back next time
ino=$(stat -c %i sw)
expect 0 "sweep without exchange or links" -- env GEARBENCH_NO_RENAME_EXCHANGE=1 GEARBENCH_NO_SYMLINK=1 "$G" "${SW[@]}" -o sw
[ -d sw ] && [ ! -L sw ] && [ "$(stat -c %i sw)" != "$ino" ] && [ "$(cat sw/notes.txt)" = mine ] \
    && pass "a new folder in place, notes.txt carried" || fail "two renames: $(ls -la)"
only sw ".sw.lock sw sw.tmp.user "
mv sw .sw.v.Half00           # as if killed between the two renames
expect 0 "the next run restores DIR first" -- env GEARBENCH_NO_RENAME_EXCHANGE=1 GEARBENCH_NO_SYMLINK=1 "$G" "${SW[@]}" -o sw
[ "$(cat sw/notes.txt 2>/dev/null)" = mine ] && pass "rolled back, then rewritten" || fail "roll back: $(ls -la)"
only sw ".sw.lock sw sw.tmp.user "

# synth and validate through the same folder protocol
expect 0 "synth a one-test campaign" -- "$G" synth --duration 0.5 --tests 1200rpm_4Nm --quiet -o camp
expect 0 "synth another test into it (the first kept)" -- "$G" synth --duration 0.5 --tests 1800rpm_4Nm --quiet -o camp
[ -f camp/bench/1200rpm_4Nm.h5 ] && [ -f camp/bench/1800rpm_4Nm.h5 ] && pass "both recordings in camp/bench" \
    || fail "camp/bench: $(ls camp/bench)"
only camp ".camp.lock camp "
[ "$failures" -eq 0 ] || { echo "$failures failure(s)" >&2; exit 1; }
echo "all outdir checks passed"
