#!/usr/bin/env bash
# End-to-end refusals of inputs the format can prove wrong (docs/model.md "Ranges",
# docs/mesh.md, docs/validate.md): model settings outside their physical range (exit 78
# naming the key, the value, the range and why, from --set, a parameter file with its
# line, and the CLI's --speed-rpm / --torque-nm / --duration), FE and surface files cut
# at a pitch boundary (exit 65), and unbounded text: /dev/zero and a generated 1 MB
# single line as the parameter file, the campaign and the mesh files, and an endless
# stream of valid mesh rows from a pipe, each refused with a clear message in bounded
# memory (peak RSS < 300 MB: 75 MB in Release, 185 MB under ASan, where an unbounded
# reader would grow until the timeout) and bounded time (timeout 60 s).
source "$(dirname "$0")/lib.sh"
SRC="${GB_SOURCE_DIR:-$(cd "$HERE/../.." && pwd)}"
FE="$SRC/datasets/fe-displacements-estimate.csv"

# bounded memory and time: run under GNU time, peak RSS in KB on the last line of err
bounded() {   # bounded CODE DESCRIPTION -- command...
    local want=$1 what=$2
    shift 3
    timeout 60 /usr/bin/time -f "maxrss %M" "$@" >out 2>err
    local rc=$? kb
    kb=$(sed -n 's/^maxrss //p' err | tail -1)
    if [ "$rc" -ne "$want" ]; then
        fail "$what: exit $rc, expected $want; stderr: $(cat err)"
        return 1
    fi
    if [ -z "$kb" ] || [ "$kb" -gt 307200 ]; then
        fail "$what: peak RSS ${kb:-?} KB (more than 300 MB)"
        return 1
    fi
    pass "$what (exit $rc, peak RSS $kb KB)"
}

# --- model settings outside their physical range
expect 78 "--set step 1e-30" -- "$G" simulate --set simulation.step_s=1e-30 -o x.h5
stderr_has "simulation.step_s = 1e-30 s is outside [1e-09, 0.01] s (the rk4 step: below 1 ns is rounding, above 10 ms misses every mesh period)"
expect 78 "--set gear teeth 2" -- "$G" modes --set gearbox.gear_teeth=2
stderr_has "gearbox.gear_teeth = 2 is outside [5, 1000] (worm wheels have about 20 to 200 teeth)"
expect 78 "--set mu 1.5" -- "$G" simulate --set friction.mu=1.5 -o x.h5
stderr_has "friction.mu = 1.5 is outside [0, 1]"
expect 78 "--speed-rpm 40000" -- "$G" simulate --speed-rpm 40000 -o x.h5
stderr_has "--speed-rpm: operation.worm_speed_rpm = 40000 rpm is outside [0, 30000] rpm"
expect 78 "--torque-nm 2e6" -- "$G" contributions --torque-nm 2e6
stderr_has "--torque-nm: operation.gear_torque_Nm = 2e+06 N m is outside [-1e+06, 1e+06] N m"
expect 78 "--duration 1e6" -- "$G" simulate --duration 1e6 -o x.h5
stderr_has "--duration: simulation.duration_s = 1e+06 s is outside [0.0001, 86400] s"
expect 64 "--duration abc" -- "$G" simulate --duration abc -o x.h5
stderr_has "--duration: 'abc' is not a number"
printf '[inertia]\nworm_mass_kg = 0.8\ngear_inertia_kgm2 = 1e9\n' > heavy.ini
expect 78 "parameter file out of range" -- "$G" simulate --params heavy.ini -o x.h5
stderr_has "heavy.ini:3: inertia.gear_inertia_kgm2 = 1e+09 kg m^2 is outside [1e-09, 1e+06] kg m^2"
[ -e x.h5 ] && fail "x.h5 written after a refusal"

# --- FE and surface files cut at a pitch boundary (a rectangular grid, exit 0 before)
grep -v '^#' "$FE" | awk -F, 'NR == 1 || $1 == 0' > fe1.csv
expect 65 "FE file cut after its first position" -- "$G" stiffness fe1.csv -o s.csv
stderr_has "'fe1.csv': 1 pitch position (p = 0): at least 2 are needed to describe the mesh over a pitch"
grep -v '^#' "$FE" | awk -F, 'NR == 1 || ($1 != "pitch_fraction" && $1 < 0.45)' > fe6.csv
expect 65 "FE file cut after 6 of 12 positions" -- "$G" stiffness fe6.csv -o s.csv
stderr_has "the pitch positions stop at p = 0.416667"
[ -e s.csv ] && fail "s.csv written after a refusal"
"$G" stiffness "$FE" -o whole.csv >/dev/null 2>&1 || fail "the shipped FE file"
awk -F, '/^#/ || $1 == "pitch_fraction" || $1 < 0.1' whole.csv > cut.csv
expect 65 "surface cut at a pitch boundary" -- "$G" stiffness --surface cut.csv
stderr_has "the pitch positions stop at p = 0.0833333"
sed 's|^mesh_surface = .*|mesh_surface = cut.csv|' "$SRC/datasets/worm-gear.ini" > cut.ini
expect 65 "a model on a cut surface" -- "$G" simulate --params cut.ini --duration 0.01 -o x.h5

# --- unbounded text: /dev/zero, a 1 MB single line, an endless stream of rows
head -c 1000000 /dev/zero | tr '\0' 'a' > oneline.txt
bounded 78 "/dev/zero as the parameter file" -- "$G" simulate --params /dev/zero -o x.h5
stderr_has "/dev/zero:1: not a text file (NUL byte)"
bounded 78 "1 MB line as the parameter file" -- "$G" simulate --params oneline.txt -o x.h5
stderr_has "oneline.txt:1: line longer than"
bounded 78 "/dev/zero as the campaign" -- "$G" validate /dev/zero -o out
stderr_has "/dev/zero:1: not a text file (NUL byte)"
bounded 78 "1 MB line as the campaign" -- "$G" validate oneline.txt -o out
stderr_has "oneline.txt:1: line longer than"
bounded 65 "/dev/zero as the surface" -- "$G" stiffness --surface /dev/zero
stderr_has "'/dev/zero' line 1: longer than 65536 bytes (not a mesh stiffness file?)"
bounded 65 "/dev/zero as the FE file" -- "$G" stiffness /dev/zero -o s.csv
stderr_has "'/dev/zero' line 1: longer than 65536 bytes"
bounded 65 "1 MB line as the FE file" -- "$G" stiffness oneline.txt -o s.csv
stderr_has "'oneline.txt' line 1: longer than 65536 bytes"
bounded 65 "endless valid surface rows from a pipe" -- bash -c \
    "'$G' stiffness --surface <(echo pitch_fraction,delta_m,stiffness_N_per_m; yes 0,1e-7,1e8)"
stderr_has "line 2000002: more than 2000000 data rows (not a mesh stiffness surface?)"

[ "$failures" -eq 0 ] || { echo "$failures failure(s)"; exit 1; }
echo "all passed"
