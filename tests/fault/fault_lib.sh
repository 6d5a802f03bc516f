# Shared by the fault and kill tiers (sourced after tests/cli/lib.sh): the shim, the
# three commands each tier drives with an "old" and a "new" output, and the checks
# "the target is entirely the old set or entirely the new one" and "nothing of ours is
# left beside it". docs/robustness.md, "Outputs and faults", explains the tiers.
SHIM="${GB_FAULT_SHIM:-}"
[ -f "$SHIM" ] || { echo "GB_FAULT_SHIM must name libgb_fault_shim.so" >&2; exit 2; }
SRC="${GB_SOURCE_DIR:-$(cd "$HERE/../.." && pwd)}"
CAMPAIGN="$SRC/datasets/campaign/campaign.ini"
export GB_NO_PROGRESS=1
unset GEARBENCH_NO_RENAME_EXCHANGE

# The commands: cmd_old/cmd_new NAME print the argument list (one per line) that writes
# target TARGET with the old or the new content. --jobs 1 keeps the call order fixed,
# so that "the k-th call" is the same call in every run.
args_for() { # args_for validate|simulate|sweep old|new TARGET
    case "$1:$2" in
    validate:old) printf '%s\n' validate "$CAMPAIGN" --tests 1200rpm_4Nm --jobs 1 --quiet -o "$3" ;;
    validate:new) printf '%s\n' validate "$CAMPAIGN" --tests 1800rpm_4Nm --jobs 1 --quiet -o "$3" ;;
    simulate:old) printf '%s\n' simulate --speed-rpm 1200 --duration 0.1 --quiet -o "$3" ;;
    simulate:new) printf '%s\n' simulate --speed-rpm 1800 --duration 0.1 --quiet -o "$3" ;;
    sweep:old) printf '%s\n' sweep --vary operation.worm_speed_rpm=1200,1800 --duration 0.2 --jobs 1 -o "$3" ;;
    sweep:new) printf '%s\n' sweep --vary operation.worm_speed_rpm=1500,2100 --duration 0.2 --jobs 1 -o "$3" ;;
    esac
}
target_for() { case "$1" in validate) echo res ;; simulate) echo "${SIM_TARGET:-sim.h5}" ;; sweep) echo swp ;; esac; }

run_cmd() { # run_cmd CMD old|new TARGET [env...]: runs gearbench, returns its exit code
    local a; mapfile -t a < <(args_for "$1" "$2" "$3")
    shift 3
    env "$@" "$G" "${a[@]}" >/dev/null 2>>cmd.err
}

# snap PATH: one line per entry (type, path, content hash) of a folder (followed if it
# is our link) or of a file; "absent" if nothing is there.
snap() {
    if [ -d "$1" ]; then
        (cd "$1/" && find . -mindepth 1 -printf '%y %p\n' | sort && find . -type f -exec sha1sum {} + | sort -k2)
    elif [ -f "$1" ]; then
        sha1sum < "$1"
    else
        echo absent
    fi
}

# same_h5 A B: the same channels, attributes and samples (compared by content, not by
# bytes, so that the check holds for HDF5 files of any writer).
same_h5() {
    "$PY" - "$1" "$2" <<'EOF' 2>/dev/null
import sys, h5py, numpy as np
def walk(f):
    out = {}
    def visit(name, obj):
        attrs = {k: (np.asarray(v).tolist() if not isinstance(v, (bytes, str)) else v) for k, v in obj.attrs.items()}
        data = obj[()] if isinstance(obj, h5py.Dataset) else None
        out[name] = (attrs, None if data is None else np.asarray(data).tobytes())
    f.visititems(visit)
    out['/'] = ({k: str(v) for k, v in f.attrs.items()}, None)
    return out
try:
    a, b = h5py.File(sys.argv[1], 'r'), h5py.File(sys.argv[2], 'r')
    sys.exit(0 if walk(a) == walk(b) else 1)
except Exception:
    sys.exit(1)
EOF
}

# state TARGET OLD_SNAP NEW_SNAP NEW_FILE: old, new, absent or mixed
state() {
    local s; s=$(snap "$1")
    if [ "$s" = "$(cat "$2")" ]; then echo old
    elif [ "$s" = "$(cat "$3")" ]; then echo new
    elif [ "$s" = absent ]; then echo absent
    elif [ "${1%.h5}" != "$1" ] && [ -f "$1" ] && same_h5 "$1" "$4"; then echo new
    else echo mixed
    fi
}

# leftovers DIR TARGET: what beside TARGET is ours and should not be there (a temporary
# file or folder, a version folder the link does not point to)
leftovers() {
    local t=$2 linked=""
    [ -L "$1/$t" ] && linked=$(readlink "$1/$t")
    (cd "$1" && for e in .[!.]* *; do
        [ -e "$e" ] || [ -L "$e" ] || continue
        case "$e" in
        "$t" | ".$t.lock" | cmd.err | "$linked") ;;
        "$t".tmp.* | ".$t".v.* | ".$t".tmp.*) echo "$e" ;;
        esac
    done)
}

# sweep_whole DIR REF: DIR is one complete sweep of REF's grid in which some points
# failed (a sweep records a point that failed and goes on): every file of DIR is from
# that one run: the JSON's grid is REF's, its good points are REF's, the CSV rows have
# the JSON's statuses, the HTML names every failed point's error.
sweep_whole() {
    "$PY" - "$1" "$2" <<'EOF2' 2>/dev/null
import sys, json, csv, html
d, r = json.load(open(sys.argv[1] + '/sweep.json')), json.load(open(sys.argv[2] + '/sweep.json'))
assert d['grid'] == r['grid'] and len(d['points']) == len(r['points'])
rows = list(csv.DictReader(open(sys.argv[1] + '/sweep.csv')))
page = html.unescape(open(sys.argv[1] + '/sweep.html').read())
assert len(rows) == len(d['points'])
bad = 0
for p, q, row in zip(d['points'], r['points'], rows):
    assert row['status'] == p['status']
    if p['status'] == 'ok':
        assert p == q
    else:
        bad += 1
        assert p['error'] in page
assert bad > 0
EOF2
}
