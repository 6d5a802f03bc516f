#!/bin/bash
# The layering check (docs/design.md "The check"): fails when a file of src/ or cli/
# includes or calls into a layer above its own, when src/io and src/dsp use each other,
# or when files call each other in a cycle (any strongly connected component of the file
# call graph). Includes come from the sources, calls from the object files of a build
# (nm: what each .o defines and what it needs).
#   tests/layering.sh [BUILD_DIR]   check this tree against BUILD_DIR (default: build)
#   tests/layering.sh --self-test   the check on small synthetic trees: a clean one must
#                                   pass, one with each kind of fault must fail naming it
# Exit 0 clean, 1 violations (each printed as "src/a/x.c -> src/b/y.c (why)"), 2 usage.
set -u
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
PY=/usr/bin/python3

check() {   # check SOURCE_ROOT BUILD_DIR
    "$PY" - "$1" "$2" <<'EOF'
import os, re, subprocess, sys

root, build = sys.argv[1], sys.argv[2]

# The layers, lowest first, and what each may use besides itself. io and dsp sit side by
# side on common and never use each other; cli is the top and may use everything.
USES = {
    "common":   set(),
    "io":       {"common"},
    "dsp":      {"common"},
    "chain":    {"common", "io", "dsp"},
    "model":    {"common", "io", "dsp", "chain"},
    "bench":    {"common", "io", "dsp", "chain", "model"},
    "validate": {"common", "io", "dsp", "chain", "model", "bench"},
    "report":   {"common", "io", "dsp", "chain", "model", "bench", "validate"},
    # the MPI distributor: above validate, beside report, linked into the executable only
    "mpi":      {"common", "io", "dsp", "chain", "model", "bench", "validate"},
}
USES["cli"] = set(USES) | {"report"}
# Each public header, by the layer that implements what it declares.
PUBLIC = {
    "api.h": "common", "error.h": "common", "geometry.h": "common", "progress.h": "common",
    "data.h": "common", "version.h": "common",
    "recording.h": "io", "output.h": "io",
    "dsp.h": "dsp", "tach.h": "dsp", "ordertrack.h": "dsp", "ordermap.h": "dsp",
    "indicators.h": "dsp",
    "chain.h": "chain", "ordermap_run.h": "chain",
    "model.h": "model", "mesh.h": "model",
    "bench.h": "bench", "synth.h": "bench",
    "validate.h": "validate", "insights.h": "validate", "fit.h": "validate",
    "distribute.h": "validate",
    "sample.h": "validate",
    "report.h": "report", "results.h": "report", "ordermap_report.h": "report",
    "campbell_bench.h": "report",
}

problems = []

def layer_of(rel):
    parts = rel.split("/")
    if parts[0] == "cli":
        return "cli"
    if parts[0] == "src" and len(parts) > 2 and parts[1] in USES:
        return parts[1]
    if parts[0] == "include" and parts[-1] in PUBLIC:
        return PUBLIC[parts[-1]]
    return None

def verdict(a, b):
    """why layer a may not use layer b, or None"""
    if a == b or b in USES[a]:
        return None
    if {a, b} == {"io", "dsp"}:
        return "io and dsp must not use each other"
    return None if b is None else "above it"

files = []
for top in ("src", "cli", "include/gearbench"):
    for d, _, names in os.walk(os.path.join(root, top)):
        for n in sorted(names):
            if n.endswith((".c", ".h")):
                files.append(os.path.relpath(os.path.join(d, n), root))
files.sort()

for rel in files:
    if rel.startswith("include/"):
        if os.path.basename(rel) not in PUBLIC:
            problems.append("%s (a public header the layer map of tests/layering.sh does not know: "
                            "add it to PUBLIC)" % rel)
            continue
    if rel.startswith("src/") and layer_of(rel) is None:
        problems.append("%s (a folder of src/ the layer map of tests/layering.sh does not know)" % rel)
        continue
    me = layer_of(rel)
    with open(os.path.join(root, rel), errors="replace") as f:
        text = f.read()
    for m in re.finditer(r'^\s*#\s*include\s+"([^"]+)"', text, re.M):
        inc = m.group(1)
        if inc.startswith("gearbench/"):
            target = "include/" + inc
            if os.path.basename(inc) not in PUBLIC:
                problems.append("%s -> %s (a public header the layer map of tests/layering.sh "
                                "does not know: add it to PUBLIC)" % (rel, target))
                continue
        else:
            cands = [os.path.normpath(os.path.join(os.path.dirname(rel), inc)),
                     os.path.normpath(os.path.join("src", inc))]
            target = next((c for c in cands if os.path.exists(os.path.join(root, c))), None)
            if target is None:
                continue   # generated or system header
        tl = layer_of(target)
        if tl is None:
            continue
        why = verdict(me, tl)
        if why:
            problems.append("%s -> %s (layer %s includes layer %s %s)" % (rel, target, me, tl, why)
                            if why == "above it" else
                            "%s -> %s (layer %s includes layer %s: %s)" % (rel, target, me, tl, why))

# ---- calls, from the object files -------------------------------------------------------
objs = {}
# the library's objects are built once (gearbench_objects, for the shared and the static
# library); an older tree built them in gearbench.dir
for sub in ("CMakeFiles/gearbench_objects.dir", "CMakeFiles/gearbench.dir",
            "CMakeFiles/gearbench_cli.dir", "CMakeFiles/gearbench_mpi.dir"):
    base = os.path.join(build, sub)
    for d, _, names in os.walk(base):
        for n in names:
            if n.endswith(".c.o"):
                src = os.path.relpath(os.path.join(d, n), base)[:-2]
                if os.path.exists(os.path.join(root, src)):   # not a stale object of a moved file
                    objs[src] = os.path.join(d, n)
if not any(k.startswith("src/") for k in objs):
    print("tests/layering.sh: no object files under %s/CMakeFiles/gearbench_objects.dir/src: build the "
          "library first" % build, file=sys.stderr)
    sys.exit(2)

def nm(args):
    """{source: [fields of each symbol line]} for every object, in one nm run"""
    by_obj = {o: src for src, o in objs.items()}
    out = subprocess.run(["nm", "-A"] + args + sorted(by_obj), capture_output=True, text=True,
                         check=True).stdout
    res = {src: [] for src in objs}
    for line in out.splitlines():
        path, _, rest = line.partition(":")
        if path in by_obj and rest.strip():
            res[by_obj[path]].append(rest.split())
    return res

defined, needs = {}, {}
for src, syms in sorted(nm(["--defined-only"]).items()):
    for f in syms:
        if len(f) >= 3 and f[1] in "TDBRVWGS":   # global functions and data
            defined.setdefault(f[2], src)
for src, syms in nm(["-u"]).items():
    needs[src] = {f[-1] for f in syms}

graph = {s: set() for s in objs}
for src, syms in needs.items():
    for sym in syms:
        t = defined.get(sym)
        if t is not None and t != src:
            graph[src].add(t)

for a in sorted(graph):
    for b in sorted(graph[a]):
        la, lb = layer_of(a), layer_of(b)
        if la is None or lb is None:
            continue
        why = verdict(la, lb)
        if why == "above it":
            problems.append("%s -> %s (layer %s calls layer %s above it)" % (a, b, la, lb))
        elif why:
            problems.append("%s -> %s (layer %s calls layer %s: %s)" % (a, b, la, lb, why))

# strongly connected components (Tarjan, iterative)
index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]
for v0 in sorted(graph):
    if v0 in index:
        continue
    work = [(v0, iter(sorted(graph[v0])))]
    index[v0] = low[v0] = counter[0]; counter[0] += 1; stack.append(v0); on.add(v0)
    while work:
        v, it = work[-1]
        nxt = next(it, None)
        if nxt is not None:
            if nxt not in index:
                index[nxt] = low[nxt] = counter[0]; counter[0] += 1
                stack.append(nxt); on.add(nxt)
                work.append((nxt, iter(sorted(graph[nxt]))))
            elif nxt in on:
                low[v] = min(low[v], index[nxt])
            continue
        work.pop()
        if work:
            low[work[-1][0]] = min(low[work[-1][0]], low[v])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop(); on.discard(w); comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))
for comp in sorted(comps):
    members = set(comp)
    for a in comp:
        for b in sorted(graph[a] & members):
            problems.append("%s -> %s (call cycle of %d files: %s)" % (a, b, len(comp), " ".join(comp)))

for p in problems:
    print(p)
if problems:
    print("tests/layering.sh: %d layering violation(s) (docs/design.md)" % len(problems), file=sys.stderr)
    sys.exit(1)
print("tests/layering.sh: %d files, %d object files: no include or call goes up a layer, no call "
      "cycle" % (len(files), len(objs)))
EOF
}

self_test() {
    local rc out fail=0
    t=$(mktemp -d) || exit 2
    trap 'rm -rf "$t"' EXIT
    mk() {   # mk TREE FILE CONTENT: a source and, for a .c, its object in the tree's build
        mkdir -p "$(dirname "$t/$1/$2")"
        printf '%s\n' "$3" > "$t/$1/$2"
        case "$2" in
        *.c) local dir=gearbench_objects.dir; case "$2" in cli/*) dir=gearbench_cli.dir;; esac
             mkdir -p "$(dirname "$t/$1/build/CMakeFiles/$dir/$2")"
             cc -c -w -I"$t/$1/include" -I"$t/$1/src" -o "$t/$1/build/CMakeFiles/$dir/$2.o" "$t/$1/$2" || exit 2;;
        esac
    }
    base_tree() {   # a small tree that keeps every rule
        mk "$1" include/gearbench/error.h 'int gb_err(void);'
        mk "$1" include/gearbench/dsp.h '#include "gearbench/error.h"'
        mk "$1" src/common/err.c '#include "gearbench/error.h"
int gb_err(void) { return 0; }'
        mk "$1" src/io/rd.c '#include "gearbench/error.h"
int gb_io_read(void) { return gb_err(); }'
        mk "$1" src/dsp/fft.c '#include "gearbench/dsp.h"
int gb_dsp_fft(void) { return gb_err(); }'
        mk "$1" src/chain/run.c 'int gb_io_read(void); int gb_dsp_fft(void);
int gb_chain_run(void) { return gb_io_read() + gb_dsp_fft(); }'
        mk "$1" cli/cmd.c 'int gb_chain_run(void);
int cmd(void) { return gb_chain_run(); }'
    }
    expect() {   # expect TREE WANT_RC LINE...
        local tree=$1 want=$2; shift 2
        out=$(check "$t/$tree" "$t/$tree/build" 2>&1); rc=$?
        if [ "$rc" != "$want" ]; then
            echo "self-test $tree: exit $rc, expected $want:"; echo "$out"; fail=1
        fi
        for line in "$@"; do
            if ! grep -qxF -- "$line" <<<"$out"; then
                echo "self-test $tree: missing line: $line"; echo "$out"; fail=1
            fi
        done
        [ "$want" = 0 ] || [ "$(grep -c ' -> \| (a ' <<<"$out")" = "$#" ] || {
            echo "self-test $tree: $# violations expected, got:"; echo "$out"; fail=1; }
    }
    base_tree clean
    expect clean 0
    # each fault alone, on a copy of the clean tree
    base_tree up;   mk up src/common/up.c 'int gb_chain_run(void);
int gb_up(void) { return gb_chain_run(); }'
    expect up 1 "src/common/up.c -> src/chain/run.c (layer common calls layer chain above it)"
    base_tree side; mk side src/dsp/fft.c 'int gb_io_read(void);
int gb_dsp_fft(void) { return gb_io_read(); }'
    expect side 1 "src/dsp/fft.c -> src/io/rd.c (layer dsp calls layer io: io and dsp must not use each other)"
    base_tree inc;  mk inc include/gearbench/chain.h 'int gb_chain_run(void);'
    mk inc src/io/rd.h 'int gb_io_read(void);'
    mk inc src/dsp/fft.c '#include "gearbench/chain.h"
#include "io/rd.h"
int gb_err(void); int gb_dsp_fft(void) { return gb_err(); }'
    mk inc include/gearbench/nowhere.h ''
    expect inc 1 "src/dsp/fft.c -> include/gearbench/chain.h (layer dsp includes layer chain above it)" \
        "src/dsp/fft.c -> src/io/rd.h (layer dsp includes layer io: io and dsp must not use each other)" \
        "include/gearbench/nowhere.h (a public header the layer map of tests/layering.sh does not know: add it to PUBLIC)"
    base_tree cyc;  mk cyc src/chain/a.c 'int gb_b(void); int gb_a(int n) { return n ? gb_b() : 0; }'
    mk cyc src/chain/b.c 'int gb_c(void); int gb_b(void) { return gb_c(); }'
    mk cyc src/chain/c.c 'int gb_a(int); int gb_c(void) { return gb_a(0); }'
    expect cyc 1 "src/chain/a.c -> src/chain/b.c (call cycle of 3 files: src/chain/a.c src/chain/b.c src/chain/c.c)" \
        "src/chain/b.c -> src/chain/c.c (call cycle of 3 files: src/chain/a.c src/chain/b.c src/chain/c.c)" \
        "src/chain/c.c -> src/chain/a.c (call cycle of 3 files: src/chain/a.c src/chain/b.c src/chain/c.c)"
    [ $fail = 0 ] && echo "tests/layering.sh --self-test: a clean tree passes; upward calls, io<->dsp calls, upward and sideways includes, unknown public headers and a 3-file call cycle are each reported"
    return $fail
}

case "${1:-}" in
--self-test) self_test; exit $? ;;
-h|--help) sed -n '2,12p' "$0"; exit 0 ;;
esac
check "$root" "${1:-$root/build}"
