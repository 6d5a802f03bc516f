#!/bin/bash
# The peak resident memory (GNU time's "Maximum resident set size") and wall time of
# every chain command on recordings of every reader, for docs/io.md "Memory":
#     bench/memory_table.sh GEARBENCH DATA_DIR [FILE...]
# DATA_DIR holds the recordings bench/gen_recording.py writes (w30.wav, h30.h5, ...);
# FILE... defaults to every recording there; COMMANDS="info tsa ..." (default: info tsa
# ias orders resample te) chooses the commands. Prints one markdown row per file and
# command: file, command, peak MB, wall s, exit code.
set -u
gb=$1
dir=$2
shift 2
files=("$@")
if [ ${#files[@]} -eq 0 ]; then
    files=()
    for f in "$dir"/*.wav "$dir"/*.h5 "$dir"/*.mat "$dir"/*.tdms "$dir"/*.csv; do
        [ -f "$f" ] && files+=("$(basename "$f")")
    done
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
run() {   # label args...
    local label=$1
    shift
    /usr/bin/time -f "%M %e" -o "$out/time" "$gb" "$@" >/dev/null 2>"$out/err"
    local rc=$?
    read -r kb wall < <(tail -1 "$out/time")
    printf '| %s | %s | %.0f | %s | %s |\n' "$f" "$label" "$(echo "$kb / 1024" | bc -l)" "$wall" "$rc"
}
echo "| recording | command | peak MB | wall s | exit |"
echo "|---|---|---|---|---|"
for f in "${files[@]}"; do
    p="$dir/$f"
    for c in ${COMMANDS:-info tsa ias orders resample te}; do
        case $c in
        info) run info info "$p" ;;
        tsa) run tsa tsa "$p" --tach tach_worm ;;
        ias) run ias ias "$p" --tach tach_worm ;;
        orders) run orders orders "$p" --tach tach_worm ;;
        resample) run resample resample "$p" --tach tach_worm -o "$out/rs.h5" ;;
        te) run te te "$p" --worm-tach tach_worm --gear-tach tach_gear --gear-teeth 30 ;;
        esac
    done
done
