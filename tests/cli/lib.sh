# Shared by the end-to-end scripts (sourced, not run): the gearbench binary from $1 or
# $GEARBENCH, a temporary working folder, and the pass/fail/expect/check helpers.
set -u
G="${1:-${GEARBENCH:-}}"
PY=/usr/bin/python3
[ -x "$G" ] || { echo "usage: $(basename "$0") /path/to/gearbench" >&2; exit 2; }
G=$(readlink -f "$G")
HERE=$(cd "$(dirname "$0")" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cd "$T"
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
pass() { echo "ok: $*"; }
# expect CODE DESCRIPTION -- command...: run, keep stdout/stderr in out/err.
expect() {
    local want=$1 what=$2
    shift 3
    "$@" >out 2>err
    local rc=$?
    if [ "$rc" -ne "$want" ]; then
        fail "$what: exit $rc, expected $want; stderr: $(cat err)"
        return 1
    fi
    pass "$what (exit $rc)"
}
stderr_has() { grep -qF -- "$1" err || fail "stderr lacks '$1': $(cat err)"; }
# check DESCRIPTION PYTHON: run python on the JSON in `out` (as d); it must print ok.
check() {
    local what=$1 r
    r=$("$PY" -c "import json,sys,math
d=json.load(open('out'))
$2
print('ok')" 2>&1) || true
    [ "$r" = ok ] && pass "$what" || fail "$what: $r"
}
