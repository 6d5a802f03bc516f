#!/usr/bin/env bash
# End-to-end `gearbench stiffness`: the shipped FE estimate turned into the shipped
# surface bit for bit (file and stdout), the text and JSON summaries against numbers
# recomputed independently (Eqs. 19-21 in Python), and the exit codes of bad input
# (64 usage, 65 data with the line, 66 no input, 73 cannot create, 78 bad parameter
# file), with no partial or clobbered output on failure.
source "$(dirname "$0")/lib.sh"
SRC="${GB_SOURCE_DIR:-$(cd "$HERE/../.." && pwd)}"
FE="$SRC/datasets/fe-displacements-estimate.csv"
SURF="$SRC/datasets/mesh-stiffness.csv"
stdout_has() { grep -qF -- "$1" out || fail "stdout lacks '$1'"; }

# --- the shipped pipeline: FE estimate -> surface, bit for bit
expect 0 "shipped FE estimate -> surface" -- "$G" stiffness "$FE" -o surf.csv
cmp -s surf.csv "$SURF" && pass "surface identical to datasets/mesh-stiffness.csv" \
    || fail "surface differs from datasets/mesh-stiffness.csv (regenerate it, see docs/mesh.md)"
stdout_has "48 pitch x 16 delta points"
expect 0 "surface to stdout" -- "$G" stiffness "$FE"
cmp -s out "$SURF" && pass "stdout surface identical" || fail "stdout surface differs"
grep -q "ESTIMATE, NOT THE PAPER'S FE RESULT" "$SURF" || fail "shipped surface lacks the estimate notice"
# the generator reproduces the shipped FE file bit for bit
"$PY" "$SRC/datasets/tools/make_fe_estimate.py" > fe-again.csv && cmp -s fe-again.csv "$FE" \
    && pass "make_fe_estimate.py reproduces the FE estimate" || fail "make_fe_estimate.py output differs"

# --- JSON: the FE points against Eqs. 19-21 recomputed here, and the summary
expect 0 "--json with -o" -- "$G" stiffness "$FE" -o surf2.csv --json
"$PY" - "$FE" <<'PYEOF' || fail "JSON check"
import json, math, sys
doc = json.load(open("out"))
rows = [l for l in open(sys.argv[1]) if not l.startswith("#")]
hdr = rows[0].strip().split(",")
phi, rw, rg = math.radians(20.0), 0.016, 0.0452
lam = math.atan(45.2 / (30 * 16.0))
c1, c2, c3 = math.cos(phi) * math.sin(lam), math.cos(phi) * math.cos(lam), math.sin(phi)
ref = {}
for r in rows[1:]:
    v = dict(zip(hdr, map(float, r.split(","))))
    xr = (c1 * (v["xw"] - v["xg"] - rw * v["uthw"] / 1e-4)
          + c2 * (-v["yw"] + v["yg"] - rg * v["uthg"] / 3.5e-4) + c3 * (v["zw"] - v["zg"]))
    ref[(v["pitch_fraction"], v["torque_Nm"])] = (xr, v["torque_Nm"] / (rw * xr))
pts = doc["fe"]["points"]
assert doc["fe"]["positions"] == 12 and doc["fe"]["torques"] == 7 and len(pts) == 84, doc["fe"]
for p in pts:
    xr, k = ref[(p["pitch_fraction"], p["torque_Nm"])]
    assert abs(p["x_r_m"] / xr - 1) < 1e-12 and abs(p["k_N_per_m"] / k - 1) < 1e-12, p
g = doc["geometry"]
assert abs(g["lead_angle_deg"] - 5.3795) < 1e-3 and g["r_fe_gear_m"] == 3.5e-4, g
s = doc["summary"]
assert s["pitch_points"] == 48 and s["delta_points"] == 16
# the delta range is the range all positions cover
by_p = {}
for (p, t), (xr, k) in ref.items():
    by_p.setdefault(p, []).append((t, xr))
lo = max(min(v)[1] for v in by_p.values())
hi = min(max(v)[1] for v in by_p.values())
assert abs(s["delta_min_m"] / lo - 1) < 1e-12 and abs(s["delta_max_m"] / hi - 1) < 1e-12
assert 1e8 < s["stiffness_min_N_per_m"] < s["stiffness_max_N_per_m"] < 1e9
# double contact (low) around 0 .. 1/3, triple (high) around 1/3 .. 1
zones = {z["kind"]: z for z in s["zones"]}
assert len(s["zones"]) == 2, s["zones"]
assert 0.25 < zones["high"]["p_start"] < 1 / 3 + 1e-9, zones
assert zones["low"]["p_start"] > 0.9 or zones["low"]["p_start"] < 0.02, zones
assert zones["low"]["mean_N_per_m"] < zones["high"]["mean_N_per_m"]
PYEOF
cmp -s surf2.csv "$SURF" || fail "--json run wrote a different surface"

# --- the summary of a surface file
expect 0 "--surface text summary" -- "$G" stiffness --surface "$SURF"
stdout_has "zones of the mean stiffness over delta"
stdout_has "double contact"
stdout_has "triple contact"
[ "$(grep -cE '^ +0\.[0-9]{6} ' out)" -eq 48 ] || fail "text summary lacks the 48 pitch rows"
expect 0 "--surface --json" -- "$G" stiffness --surface "$SURF" --json
"$PY" -c 'import json; d = json.load(open("out")); s = d["summary"]; p = s["pitch"][16]; assert len(s["pitch"]) == 48 and abs(p["pitch_fraction"] - 1/3) < 1e-15 and p["min_N_per_m"] <= p["mean_N_per_m"] <= p["max_N_per_m"]' \
    || fail "--surface --json document"

# --- options that change the result, or must not
expect 0 "--pitch-points 12 --delta-points 5" -- "$G" stiffness "$FE" --pitch-points 12 --delta-points 5 -o small.csv
[ "$(grep -vc '^#' small.csv)" -eq 61 ] || fail "a 12 x 5 surface has 60 rows and a header"
expect 0 "explicit geometry equal to the parameter file" -- "$G" stiffness "$FE" --pressure-angle-deg 20 \
    --worm-radius-mm 16 --gear-radius-mm 45.2 --params "$SRC/datasets/worm-gear.ini" -o geo.csv
cmp -s geo.csv "$SURF" && pass "explicit geometry: same surface" || fail "explicit geometry changed the surface"
expect 0 "a mismatched lead angle warns" -- "$G" stiffness "$FE" --lead-angle-deg 6 -o lead.csv
stderr_has "warning: --lead-angle-deg 6 disagrees"
cmp -s lead.csv "$SURF" && fail "--lead-angle-deg 6 did not change the surface"

# --- failures: exit codes, one message, no partial output
echo "keep me" > existing.csv
expect 64 "no FE file" -- "$G" stiffness
stderr_has "no FE file given"
expect 64 "unknown option" -- "$G" stiffness "$FE" --bogus -o existing.csv
expect 64 "missing option value" -- "$G" stiffness "$FE" -o
expect 64 "--pitch-points 0" -- "$G" stiffness "$FE" --pitch-points 0 -o existing.csv
stderr_has "--pitch-points: '0' is not an integer in [1, 100000]"
expect 64 "--delta-points 1" -- "$G" stiffness "$FE" --delta-points 1 -o existing.csv
expect 64 "--r-fe-worm abc" -- "$G" stiffness "$FE" --r-fe-worm abc -o existing.csv
expect 64 "--json without -o" -- "$G" stiffness "$FE" --json
expect 64 "two FE files" -- "$G" stiffness "$FE" "$FE" -o existing.csv
expect 64 "--surface with an FE file" -- "$G" stiffness "$FE" --surface "$SURF"
cp "$FE" fe-copy.csv
expect 64 "refuses to overwrite its input" -- "$G" stiffness fe-copy.csv -o fe-copy.csv
cmp -s fe-copy.csv "$FE" || fail "the input was modified"
expect 66 "missing FE file" -- "$G" stiffness nonexistent.csv -o existing.csv
stderr_has "cannot open 'nonexistent.csv'"
expect 66 "missing surface file" -- "$G" stiffness --surface nonexistent.csv
expect 66 "missing parameter file" -- "$G" stiffness "$FE" --params nonexistent.ini -o existing.csv
printf '[gearbox]\nworm_radius_mm = -3\n' > bad.ini
expect 78 "bad parameter file" -- "$G" stiffness "$FE" --params bad.ini -o existing.csv
stderr_has "bad.ini:2: gearbox.worm_radius_mm = -3 mm is outside [1, 1000] mm"
printf '[gearbox]\nworm_radius = 16\n' > bad-key.ini
expect 78 "unknown key in the parameter file" -- "$G" stiffness "$FE" --params bad-key.ini -o existing.csv
expect 73 "output folder missing" -- "$G" stiffness "$FE" -o no/such/dir/s.csv
[ ! -e no ] || fail "a folder was created"

# data errors name the line
sed '12s/^\([^,]*\),\([^,]*\),/\1,\2,oops/' "$FE" > bad-number.csv
expect 65 "non-numeric field" -- "$G" stiffness bad-number.csv -o existing.csv
stderr_has "line 12: 'oops"
awk -F, 'BEGIN { OFS = "," } /^#/ || /^pitch/ { print; next } NR == 20 { $6 = -$6 * 1000 } { print }' "$FE" > bad-sign.csv
expect 65 "x_r <= 0 (wrong sign convention)" -- "$G" stiffness bad-sign.csv -o existing.csv
stderr_has "line 20: x_r ="
stderr_has "is not a compression"
grep -v '^0.5,8,' "$FE" > missing-row.csv
expect 65 "missing (pitch, torque) row" -- "$G" stiffness missing-row.csv -o existing.csv
stderr_has "no row for pitch_fraction 0.5 at torque_Nm 8"
printf 'pitch,torque\n0,1\n' > bad-header.csv
expect 65 "wrong header" -- "$G" stiffness bad-header.csv -o existing.csv
stderr_has "line 1: wrong header"
printf 'pitch_fraction,delta_m,stiffness_N_per_m\n0,1e-7,1e8\n0.5,1e-7,nan\n' > bad-surface.csv
expect 65 "NaN in a surface" -- "$G" stiffness --surface bad-surface.csv
stderr_has "line 3: stiffness_N_per_m is not finite"
[ "$(cat existing.csv)" = "keep me" ] && pass "failed runs left existing.csv alone" || fail "existing.csv was clobbered"
leftovers=$(ls -A | grep '\.tmp\.')
[ -z "$leftovers" ] || fail "temporary files left behind: $leftovers"

expect 0 "--help" -- "$G" stiffness --help
stdout_has "gearbench stiffness datasets/fe-displacements-estimate.csv -o datasets/mesh-stiffness.csv"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "all stiffness CLI checks passed"
