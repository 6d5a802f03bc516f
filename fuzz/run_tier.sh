#!/usr/bin/env bash
# The bounded fuzz tier of `make test` (docs/fuzzing.md): every libFuzzer harness built
# in BUILD_DIR (clang, -DGB_FUZZ=ON) runs for SECONDS from its seeds (fuzz/corpus/NAME)
# and crash files (fuzz/regressions/NAME), in fork mode so that one slow or
# memory-hungry input (HDF5's own, docs/fuzzing.md) is logged without ending the run.
# A crash (an ASan/UBSan report, an abort of a harness check, a leak: libFuzzer's exit
# status) fails the tier; its input is kept in BUILD_DIR/fuzz-tier/NAME/artifacts/ to be
# fixed and then copied into fuzz/regressions/NAME/. Timeouts and out-of-memory inputs,
# and crash files written by the isolated HDF5 child (a crash it contains), are counted,
# not failed.
#   fuzz/run_tier.sh BUILD_DIR [SECONDS]
set -u
build=${1:?usage: run_tier.sh BUILD_DIR [SECONDS]}
secs=${2:-6}
src=$(cd "$(dirname "$0")/.." && pwd)
out="$build/fuzz-tier"
rm -rf "$out"
mkdir -p "$out"
failed=0
start=$(date +%s)
for bin in "$build"/fuzz_*; do
    [ -x "$bin" ] || continue
    name=$(basename "$bin")
    stem=${name#fuzz_}
    mkdir -p "$out/$stem/corpus" "$out/$stem/artifacts"
    seeds=()
    for d in "$src/fuzz/corpus/$stem" "$src/fuzz/regressions/$stem"; do
        [ -d "$d" ] && seeds+=("$d")
    done
    ASAN_OPTIONS=allocator_may_return_null=1:detect_leaks=1 \
    LSAN_OPTIONS=suppressions="$src/fuzz/lsan_libraries.supp" \
    UBSAN_OPTIONS=print_stacktrace=1 \
        "$bin" -fork=1 -ignore_ooms=1 -ignore_timeouts=1 -max_total_time="$secs" \
        -timeout=60 -rss_limit_mb=2560 -artifact_prefix="$out/$stem/artifacts/" \
        -print_final_stats=1 "$out/$stem/corpus" "${seeds[@]}" > "$out/$stem.log" 2>&1
    rc=$?
    last=$(grep -E '^#[0-9]+:? ' "$out/$stem.log" | tail -1)
    runs=$(echo "$last" | grep -Eo '^#[0-9]+' | tr -d '#')
    kept=$(ls "$out/$stem/artifacts" 2>/dev/null | wc -l)
    if [ "$rc" -ne 0 ]; then
        echo "FAIL: $name (exit $rc; input in $out/$stem/artifacts; log $out/$stem.log)"
        grep -m1 -A16 'ERROR:' "$out/$stem.log" | head -24
        failed=$((failed + 1))
    else
        # artifacts without a failure: slow or out-of-memory inputs (ignored in fork mode),
        # or crashes of HDF5 inside the isolated child of the HDF5 reader (contained:
        # the input reads as exit 65), see docs/fuzzing.md
        if [ "$kept" -gt 0 ]; then note=", $kept input(s) kept (slow, out of memory or contained)"; else note=""; fi
        echo "ok: $name ${secs} s, ${runs:-0} runs$note"
    fi
done
echo "fuzz tier: $(( $(date +%s) - start )) s"
[ "$failed" -eq 0 ]
