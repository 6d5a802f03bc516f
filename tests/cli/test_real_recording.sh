#!/usr/bin/env bash
# Real public recordings (docs/real-recordings.md), processed from their original files and
# compared with the independent reader and chain bench/real_recording.py. The files are
# not in the repository: GB_REAL_DATA_DIR names a folder holding them under their own
# base names (docs/real-recordings.md says where each comes from). Without it the test
# says so and passes; a file missing from the folder is skipped by name.
source "$(dirname "$0")/lib.sh"
SRC=${GB_SOURCE_DIR:-$HERE/../..}
RR="$SRC/bench/real_recording.py"
[ -f "$RR" ] || { echo "FAIL: $RR not found"; exit 1; }
# the reference chain itself, on a synthesised recording of known answer (always run)
"$PY" "$RR" selftest || { echo "FAIL: the reference chain's known-answer check"; exit 1; }
D=${GB_REAL_DATA_DIR:-}
if [ -z "$D" ]; then
    echo "skipped: GB_REAL_DATA_DIR not set"
    exit 0
fi
D=$(readlink -f "$D")
have() { [ -f "$D/$1" ] && return 0; echo "skip: $1 is not in $D"; return 1; }
# check python code on two JSON files, a.json (gearbench's; None when absent) and b.json
# (the reference's)
cmp_json() {
    local what=$1 code=$2
    "$PY" - "$code" <<'EOF' && pass "$what" || fail "$what"
import json, sys
import numpy as np
import os
a = json.load(open('a.json')) if os.path.exists('a.json') else None
b = json.load(open('b.json'))
try:
    exec(sys.argv[1])
except AssertionError as e:
    print("assertion:", e, file=sys.stderr)
    sys.exit(1)
EOF
}
# which drivers read a plain file of known content (the MAT and UFF readers of issue 9
# may not be built yet: then the direct reads are reported, not failed)
"$PY" "$RR" probe . || { echo "FAIL: probe files"; exit 1; }
mat_built=0; uff_built=0; tdms_built=0
"$G" info probe.mat >/dev/null 2>&1 && mat_built=1
"$G" info probe.uff >/dev/null 2>&1 && uff_built=1
"$G" info probe.tdms >/dev/null 2>&1 && tdms_built=1
echo "readers built: MAT $mat_built, UFF58 $uff_built, TDMS $tdms_built"

# --- Tobias-Degli/Gearbox data.mat: a MATLAB timetable (Data Acquisition Toolbox), five
# channels at 50 kHz: two quadrature encoders (1000 lines, A rising edges) on the pinion
# (Dev1_ai8/ai12) and the gear (Dev1_ai10/ai15), the motor current shunt (Dev1_ai14)
if have data.mat; then
    "$PY" "$RR" describe "$D/data.mat" --json >b.json || fail "reference reads data.mat"
    cmp_json "reference: data.mat is a timetable of 5 channels x 250000 samples at 50 kHz" '
c = {x["name"]: x for x in b["channels"]}
assert sorted(c) == ["Dev1_ai10", "Dev1_ai12", "Dev1_ai14", "Dev1_ai15", "Dev1_ai8"], sorted(c)
assert all(x["samples"] == 250000 and abs(x["rate"] - 50000) < 1e-6 for x in c.values())'
    # gearbench reads the span straight from the original (when it decodes the
    # timetable), else from the reference's conversion of the same samples
    SRC=(steady.h5); T0=0
    if [ $mat_built = 1 ]; then
        "$G" info "$D/data.mat" --json >a.json 2>err
        rc=$?
        if [ $rc = 0 ]; then
            SRC=("$D/data.mat" --ppr 1000 --from 1.2 --to 3.3); T0=1.2
            cmp_json "gearbench reads data.mat's timetable as the reference does" '
ref = {x["name"]: x for x in b["channels"]}
got = {x["name"]: x for x in a["channels"]}
assert sorted(got) == sorted(ref), sorted(got)
for n, x in got.items():
    assert x["length"] == 250000 and abs(x["sample_rate"] - 50000) < 1e-6, (n, x)
    assert abs(x["rms"] / ref[n]["rms"] - 1) < 1e-12, (n, x["rms"], ref[n]["rms"])
assert a["meta"]["channels_from"].startswith("a MATLAB timetable of 5 variables x 250000 rows"), a["meta"]'
        elif grep -qi "timetable" err && [ $rc = 65 -o $rc = 66 ]; then
            pass "gearbench refuses data.mat naming the timetable (exit $rc): $(head -c 200 err)"
        else
            fail "data.mat: exit $rc without naming the timetable: $(head -c 300 err)"
        fi
    else
        echo "skip: gearbench reads no MAT file yet (data.mat converted below)"
    fi
    # the steady part, 1.2 .. 3.3 s (two whole pinion revolutions), converted
    "$PY" "$RR" to-h5 "$D/data.mat" steady.h5 --from 1.2 --to 3.3 --ppr Dev1_ai8=1000 \
        --ppr Dev1_ai12=1000 --ppr Dev1_ai10=1000 --ppr Dev1_ai15=1000 >/dev/null ||
        fail "convert data.mat"
    # speed: gearbench's sinc edges drop the first edge (inside its reconstruction
    # margin), so the reference starts one edge later to compare the same revolutions
    expect 0 "ias on the pinion encoder (${SRC[0]##*/})" -- "$G" ias "${SRC[@]}" --tach Dev1_ai8 --json
    cp out a.json
    "$PY" "$RR" tach steady.h5 --tach Dev1_ai8 --ppr 1000 --skip-edges 1 --channels Dev1_ai14 \
        --json >b.json || fail "reference tach"
    cmp_json "pinion speed per revolution within 1e-5 of linear crossings (2 revolutions)" '
assert a["missing_pulses"] == 0 and a["extra_pulses"] == 0
rpm = np.array(a["rpm"])
dt = 60.0 / (1000 * rpm)
rev = [60.0 / dt[i * 1000:(i + 1) * 1000].sum() for i in range(len(rpm) // 1000)]
assert len(rev) == len(b["rev_rpm"]) == 2, (rev, b["rev_rpm"])
e = np.array(rev) / np.array(b["rev_rpm"]) - 1
assert np.all(np.abs(e) < 1e-5), e
assert 80 < rev[0] < 84 and 80 < rev[1] < 84, rev'
    expect 0 "ias --linear on the pinion encoder" -- "$G" ias "${SRC[@]}" --tach Dev1_ai8 --linear --json
    cp out a.json
    "$PY" "$RR" tach steady.h5 --tach Dev1_ai8 --ppr 1000 --channels Dev1_ai14 --json >b.json ||
        fail "reference tach"
    cmp_json "linear edges: every pulse interval within 5e-4 of the reference (threshold differs)" '
assert a["pulses"] == b["edges"], (a["pulses"], b["edges"])
rpm = np.array(a["rpm"])
e = np.array(a["time_s"]) - '"$T0"'
assert abs(e[0] - 0.5 * (b["first_edge_s"] + b["first_edge_s"] + 60 / (1000 * rpm[0]))) < 1e-6
assert abs(rpm.min() / b["pulse_rpm_min"] - 1) < 5e-4 and abs(rpm.max() / b["pulse_rpm_max"] - 1) < 5e-4'
    # orders of the motor current against the pinion angle, at S = 65536 (no anti-alias
    # filter: its cut-off 0.45 S x 1.36 rev/s is above 0.45 fs)
    expect 0 "tsa of the current, S = 65536" -- "$G" tsa "${SRC[@]}" --tach Dev1_ai8 \
        --samples-per-rev 65536 --channels Dev1_ai14 --json
    cp out a.json
    "$PY" "$RR" tach steady.h5 --tach Dev1_ai8 --ppr 1000 --skip-edges 1 --channels Dev1_ai14 \
        --samples-per-rev 65536 --orders 1,2,3,4,56,673 --json >b.json || fail "reference tsa"
    cmp_json "current orders 1-4 within 2e-4, orders 56 and 673 within 1e-3, mean speed 1e-6" '
assert a["revolutions"] == b["span"]["revolutions"] == 2, (a["revolutions"], b["span"])
assert abs(a["mean_rpm"] / b["span"]["mean_rpm"] - 1) < 1e-6, (a["mean_rpm"], b["span"])
o = a["channels"]["Dev1_ai14"]["orders"]
r = b["channels"]["Dev1_ai14"]["orders"]
for k, tol in (("1", 2e-4), ("2", 2e-4), ("3", 2e-4), ("4", 2e-4), ("56", 1e-3), ("673", 1e-3)):
    assert abs(o[int(k)] / r[k] - 1) < tol, (k, o[int(k)], r[k])'
    # the revolutions analysed must not depend on S (issue 9): report what S = 1024 used
    "$G" tsa "${SRC[@]}" --tach Dev1_ai8 --samples-per-rev 1024 --channels Dev1_ai14 --json >a.json 2>err &&
        "$PY" -c "import json; d = json.load(open('a.json')); print('S = 1024: %d revolution(s), mean %.5f rpm' % (d['revolutions'], d['mean_rpm']))"
    # the gear encoder (Dev1_ai10): its uneven lines repeat every 997 edges, not 1000; the
    # reference finds the lag by its own normalisation (interval / running median)
    rm -f a.json
    "$PY" "$RR" wheel "$D/data.mat" --tach Dev1_ai10 --ppr 1000 --from 1.2 --to 3.3 --json >b.json ||
        fail "reference wheel"
    cmp_json "reference: the gear wheel's lines repeat every 997 edges (1.47 revolutions in the span)" '
assert b["best_lag"] == 997 and b["edges"] == 1469, (b["best_lag"], b["edges"])
assert b["mismatch_best"] < 0.5 * b["next_lags"][0][1], b
assert b["uneven_seen_once"] > 0, b'
    expect 65 "gear encoder with ppr 1000: refused naming the wheel's 997 edges" -- \
        "$G" ias "${SRC[@]}" --tach Dev1_ai10 --json
    grep -q "the code wheel's uneven lines repeat every 997 pulses, not every 1000 .*(--ppr 997)" err &&
        pass "the refusal names --ppr 997" || fail "refusal text: $(head -c 300 err)"
    if [ "$T0" = 0 ]; then
        "$PY" "$RR" to-h5 "$D/data.mat" steady997.h5 --from 1.2 --to 3.3 --ppr Dev1_ai8=1000 \
            --ppr Dev1_ai10=997 >/dev/null || fail "convert data.mat (gear at 997)"
        SRC997=(steady997.h5)
    else
        SRC997=("$D/data.mat" --ppr 997 --from 1.2 --to 3.3)
    fi
    # with 997: the lines that repeat inside the span are the wheel's; the refusal is in
    # the stretch the span shows once only (no check can tell it from a fault there)
    "$G" ias "${SRC997[@]}" --tach Dev1_ai10 --json >a.json 2>err
    rc=$?
    t=$(sed -n 's/.*irregular pulse interval at t = \([0-9.]*\) s.*/\1/p' err)
    rm -f a.json
    if [ $rc = 65 ] && [ -n "$t" ] && grep -q "fewer than two" err; then
        cmp_json "gear at 997: refused at t = $t s, inside the stretch the reference sees once" '
lo, hi = b["seen_once_s"]
t = float("'"$t"'")   # the check'"'"'s message counts from the span'"'"'s start (--from)
assert lo - 0.01 <= t <= hi, (t, lo, hi)'
    else
        fail "gear at 997: exit $rc: $(head -c 300 err)"
    fi
fi

# --- penway/Gear0 3027_217_Data_Chan16.mat: MAT v5 by libmatio 1.5.2, each variable
# twice (Data1 first all zeros, then the signal), the rate only in struct Head_1.SampFreq
if have 3027_217_Data_Chan16.mat; then
    "$PY" "$RR" describe "$D/3027_217_Data_Chan16.mat" --json >b.json || fail "reference Gear0"
    cmp_json "reference: Data1 is the second copy, 282624 samples at 25.6 kHz, rms 2.959" '
x = b["channels"][0]
assert x["name"] == "Data1" and x["samples"] == 282624 and x["rate"] == 25600, x
assert abs(x["rms"] - 2.95918) < 1e-5, x
assert any("more than once" in n for n in b["notes"]), b["notes"]'
    if [ $mat_built = 1 ]; then
        # the rate is only in the vendor header struct Head_1 (SampFreq 25600, XInc
        # 3.90625e-5): read from there, and info says so
        if "$G" info "$D/3027_217_Data_Chan16.mat" --json >a.json 2>err; then
            cmp_json "Gear0 Chan16: the rate from Head_1 (SampFreq and XInc agree), said in meta" '
x = [c for c in a["channels"] if c["name"] == "Data1"][0]
assert x["sample_rate"] == 25600 and x["length"] == 282624, x
assert abs(x["rms"] - b["channels"][0]["rms"]) < 1e-6 * b["channels"][0]["rms"], ("rms", x["rms"])
assert a["meta"]["sample_rate_from"] == "Head_1.SampFreq = 25600 Hz, Head_1.XInc = 3.90625e-05 s", a["meta"]'
        else
            fail "Gear0 Chan16 without --rate: exit $? ($(head -c 200 err))"
        fi
        if "$G" info "$D/3027_217_Data_Chan16.mat" --rate 25600 --json >a.json 2>err; then
            cmp_json "gearbench reads Gear0's signal (with --rate), not the all-zero first copy" '
x = [c for c in a["channels"] if c["name"] == "Data1"]
assert len(x) == 1, [c["name"] for c in a["channels"]]
x = x[0]
assert x["length"] == 282624, x
assert abs(x["rms"] - b["channels"][0]["rms"]) < 1e-6 * b["channels"][0]["rms"], ("rms", x["rms"])
assert abs(x["sample_rate"] - 25600) < 1e-9, ("rate", x["sample_rate"])'
        else
            fail "Gear0 Chan16 with --rate 25600: $(head -c 200 err)"
        fi
    fi
fi

# --- ladisk/pyuff data: a real UFF 58b file of four accelerometer records (two of them
# on the same node and direction, 1+Z) and one microphone record in 58 and 58b
for f in "MPSTD#Set001_2024_10_08_10_27_07.uff" Sample_UFF58_ascii.uff Sample_UFF58b_bin.uff; do
    have "$f" || continue
    "$PY" "$RR" describe "$D/$f" --json >b.json || { fail "reference reads $f"; continue; }
    if [ $uff_built = 1 ]; then
        "$G" info "$D/$f" --json >a.json 2>err || { fail "$f: exit $?: $(head -c 200 err)"; continue; }
        cmp_json "$f: records, lengths, rates, units and rms as the reference" '
ref = b["channels"]
got = a["channels"]
assert len(got) == len(ref), ([c["name"] for c in got], [c["name"] for c in ref])
assert len(set(c["name"] for c in got)) == len(got), "channel names repeat"
for g, r in zip(got, ref):
    assert g["length"] == r["samples"] and g["unit"] == r["unit"], (g, r)
    # dx has 6 significant digits in the file (1.52588E-05 for 65536 Hz): its rounding
    assert abs(g["sample_rate"] / r["rate"] - 1) < 1e-5, (g["sample_rate"], r["rate"])
    assert abs(g["rms"] / r["rms"] - 1) < 1e-9, (g["name"], g["rms"], r["rms"])'
    else
        echo "skip: gearbench reads no UFF58 file yet ($f)"
    fi
done
# --- adamreeve/npTDMS nptdms/test/data: files written by LabVIEW, SignalExpress and
# DAQmx; the first ten values are the ones npTDMS's own tests expect
# (test_example_files.py), the independent reading
tdms_first10() {   # FILE CHANNEL-NAME-SUFFIX: the channel's first 10 values as JSON in a.json
    local f=$1 suffix=$2 name
    "$G" info "$D/$f" --json >info.json 2>err || return 1
    name=$("$PY" -c "import json, sys
d = json.load(open('info.json'))
n = [c['name'] for c in d['channels'] if c['name'].endswith(sys.argv[1])]
print(n[0] if len(n) == 1 else '')" "$suffix")
    [ -n "$name" ] || { echo "no single channel ending in '$suffix'" >err; return 1; }
    "$G" info "$D/$f" --channels "$name" -o first.csv >/dev/null 2>err || return 1
    "$PY" -c "import json
rows = [l for l in open('first.csv') if not l.startswith('#')][1:11]
json.dump([float(r.split(',')[-1]) for r in rows], open('a.json', 'w'))"
}
for spec in "big_endian.tdms|Phase sweep|0.0000000,0.0634176,0.1265799,0.1892325,0.2511234,0.3120033,0.3716271,0.4297548,0.4861524,0.5405928" \
            "Digital_Input.tdms|Decimated Data_Level1:Dev1_port3_line7 - line 0|0,1,0,1,0,1,0,1,0,1" \
            "raw1.tdms|First  Channel|-0.18402661,0.14801477,-0.24506363,-0.29725028,-0.20020142,0.18158513,0.02380444,0.20661031,0.20447401,0.2517777"; do
    IFS='|' read -r f ch vals <<<"$spec"
    have "$f" || continue
    if [ $tdms_built = 0 ]; then echo "skip: gearbench reads no TDMS file yet ($f)"; continue; fi
    echo "[$vals]" >b.json
    if tdms_first10 "$f" "$ch"; then
        cmp_json "$f '$ch': the first 10 values npTDMS expects (to their 7-8 digits)" '
assert np.allclose(a, b, rtol=0, atol=1e-7), (a, b)'
    else
        fail "$f '$ch': $(head -c 300 err)"
    fi
done
# order tracking on the real start-up of data.mat: the motor current against the pinion
# encoder over its steady 81 rpm (3 revolutions, windows of 2), against the independent
# computation of bench/real_ordertrack.py (a fine grid, no folding), within 1e-3 (measured:
# 1.4e-4; the two chains' splines and anti-aliasing differ)
if have data.mat; then
    if "$G" ordertrack "$D/data.mat" --tach Dev1_ai8 --ppr 1000 --orders 1,2,4 --channels Dev1_ai14 \
           --window-revs 2 --hop-revs 1 --from 0.9 --to 3.6 --json > ot.json 2>err \
       && "$PY" "$(dirname "$RR")/real_ordertrack.py" "$D/data.mat" ot.json 1e-3 > ot.txt 2>&1; then
        pass "data.mat: ordertrack of the motor current as the reference ($(tail -1 ot.txt))"
    else
        fail "data.mat: ordertrack: $(head -c 300 err) $(tail -3 ot.txt 2>/dev/null)"
    fi
    # the window's mean is removed: the current's 2.45 V mean is not order 1
    "$PY" -c "import json; d=json.load(open('ot.json')); a=d['channels']['Dev1_ai14']['amplitude']['1']; assert max(a) < 0.05, a" \
        && pass "data.mat: order 1 of the current is 0.016 V, not its 2.45 V mean" \
        || fail "data.mat: order 1 of the current carries the mean"
fi
[ "$failures" -eq 0 ] && echo "all real-recording checks passed" || exit 1
