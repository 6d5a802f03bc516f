#!/bin/bash
# Bounded memory (docs/io.md "Memory"): the peak resident memory of processing a 2-hour,
# 8-channel recording (25.6 kHz, generated block by block by bench/gen_recording.py,
# never held) through `info`, `tsa` and `te`, as WAV, FLAC and HDF5, and as MAT files
# holding one 8 x N int16 matrix (bench/gen_mat_rows.py: v5 compressed, MATLAB's default,
# and v4; the rows of a k x N matrix are read by range), of the streamed conversions
# (`info -o` HDF5, WAV and MAT v4), and of `simulate` writing its recording as it integrates
# (HDF5; CSV for 60 and 600 s: flat; MAT v5, TDMS and UFF58 for 600 s), against the
# 500 MB target; and `resample` streaming its angle-domain output through its own
# filter (docs/angle.md "The streamed filter") on 60 s, 600 s and 2 h of the same
# recording (flat in duration), to HDF5 and (60 s, 600 s) CSV.
#     bench/bench_memory.sh [GEARBENCH]        (make bench-memory)
# GB_BENCH_DATA=DIR keeps the recordings there (20 GB; made once, reused); else a
# temporary folder. The simulations run for 600, 1800 and 3600 s of recording (flat:
# the peak does not grow with the duration); GB_BENCH_SIM_FULL=1 adds the 2-hour one
# (about half an hour of integration on one core). Exit 1 when a peak passes 500 MB.
set -u
here=$(cd "$(dirname "$0")" && pwd)
gb=${1:-$here/../build/gearbench}
py=/usr/bin/python3
target_mb=500
data=${GB_BENCH_DATA:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ -n "$data" ] || data=$tmp
mkdir -p "$data"
for f in w120.wav f120.flac h120.h5; do
    if [ ! -s "$data/$f" ]; then
        echo "== generating $data/$f (2 h, 8 channels, 25.6 kHz, block by block)"
        nice "$py" "$here/gen_recording.py" "$data/$f" 7200 || exit 1
    fi
done
# a level-5 element holds under 4 GB: 2 hours of 8 int16 rows (2.9 GB) fit
if [ ! -s "$data/m120_5z.mat" ]; then
    echo "== generating $data/m120_5z.mat (2 h, an 8 x N int16 matrix, MAT v5 compressed)"
    nice "$py" "$here/gen_mat_rows.py" "$data/m120_5z.mat" 7200 --version 5 --compress || exit 1
fi
if [ ! -s "$data/m120_4.mat" ]; then
    echo "== generating $data/m120_4.mat (2 h, an 8 x N int16 matrix, MAT v4)"
    nice "$py" "$here/gen_mat_rows.py" "$data/m120_4.mat" 7200 --version 4 || exit 1
fi
for d in 60 600; do
    if [ ! -s "$data/w$d.wav" ]; then
        echo "== generating $data/w$d.wav ($d s, 8 channels, 25.6 kHz)"
        nice "$py" "$here/gen_recording.py" "$data/w$d.wav" "$d" || exit 1
    fi
done
over=0
row() {   # label args...
    local label=$1
    shift
    /usr/bin/time -f "%M %e" -o "$tmp/time" "$gb" "$@" >/dev/null 2>"$tmp/err"
    local rc=$?
    read -r kb wall < <(tail -1 "$tmp/time")
    local mb=$((kb / 1024)) verdict=ok
    if [ "$rc" -ne 0 ]; then
        verdict="FAILED (exit $rc: $(tail -1 "$tmp/err"))"
        over=1
    elif [ "$mb" -ge "$target_mb" ]; then
        verdict="OVER"
        over=1
    fi
    printf '%-44s %8d MB  (target %d MB)  %8.1f s  %s\n' "$label" "$mb" "$target_mb" "$wall" "$verdict"
}
echo "== peak resident memory, 2-hour 8-channel recording"
row "info 2 h WAV (16-bit, 2.9 GB)" info "$data/w120.wav"
row "info 2 h HDF5 (float64, 11.8 GB)" info "$data/h120.h5"
row "tsa 2 h WAV, all 6 channels" tsa "$data/w120.wav" --tach tach_worm
row "tsa 2 h HDF5, all 6 channels" tsa "$data/h120.h5" --tach tach_worm
for d in 60 600; do
    row "resample $d s WAV, 6 channels -o HDF5 (streamed)" resample "$data/w$d.wav" --tach tach_worm -o "$tmp/rs.h5"
    rm -f "$tmp/rs.h5"
    row "resample $d s WAV, 6 channels -o CSV (streamed)" resample "$data/w$d.wav" --tach tach_worm -o "$tmp/rs.csv"
    rm -f "$tmp/rs.csv"
done
row "resample 2 h WAV, 6 channels -o HDF5 (6.5 GB)" resample "$data/w120.wav" --tach tach_worm -o "$tmp/rs.h5"
rm -f "$tmp/rs.h5"
row "te 2 h HDF5 (both tachs, no -o)" te "$data/h120.h5" --worm-tach tach_worm --gear-tach tach_gear
row "info 2 h FLAC (16-bit, 1.9 GB)" info "$data/f120.flac"
row "tsa 2 h FLAC, all 6 channels" tsa "$data/f120.flac" --tach tach_worm
row "info 2 h WAV -o HDF5 (streamed conversion)" info "$data/w120.wav" -o "$tmp/conv.h5"
rm -f "$tmp/conv.h5"
row "info 2 h FLAC -o WAV --float32 (streamed)" info "$data/f120.flac" -o "$tmp/conv.wav" --float32
rm -f "$tmp/conv.wav" "$tmp/conv.wav.channels"
row "info 2 h WAV -o MAT v4 (streamed)" info "$data/w120.wav" -o "$tmp/conv4.mat" --mat-version 4
rm -f "$tmp/conv4.mat"
mat_acc=data_3,data_4,data_5,data_6,data_7,data_8
row "info 2 h MAT v5 compressed 8 x N (2.2 GB)" info "$data/m120_5z.mat"
row "tsa 2 h MAT v5 compressed 8 x N, 6 rows" tsa "$data/m120_5z.mat" --tach data_1 --ppr 25 --channels "$mat_acc"
row "info 2 h MAT v4 8 x N (2.9 GB)" info "$data/m120_4.mat"
row "tsa 2 h MAT v4 8 x N, 6 rows" tsa "$data/m120_4.mat" --tach data_1 --ppr 25 --channels "$mat_acc"
for d in 60 600; do
    row "simulate --duration $d -o CSV (streamed)" simulate --duration "$d" --quiet -o "$tmp/sim.csv"
    rm -f "$tmp/sim.csv"
done
for ext in mat tdms uff; do
    row "simulate --duration 600 -o ${ext^^} (streamed)" simulate --duration 600 --quiet -o "$tmp/sim.$ext"
    rm -f "$tmp/sim.$ext" "$tmp/sim.$ext.channels"
done
durations="600 1800 3600"
[ "${GB_BENCH_SIM_FULL:-0}" = 1 ] && durations="$durations 7200"
for d in $durations; do
    row "simulate --duration $d -o HDF5" simulate --duration "$d" --quiet -o "$tmp/sim.h5"
    rm -f "$tmp/sim.h5"
done
exit $over
