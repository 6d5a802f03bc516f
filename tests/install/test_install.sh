#!/bin/bash
# The install tier (docs/library.md, "Installing"): the current build installed into a
# temporary prefix (cmake --install BUILD --prefix T, whatever prefix was configured), then
# - the tree: headers (+ generated version.h, gearbench.h), libgearbench.so.VERSION with
#   soname libgearbench.so.0, libgearbench.a, gearbench.pc, the CMake package, the CLI,
#   the man page when the build made one, the shipped data; nothing names the source tree;
# - the exports: `nm -D --defined-only` of the installed .so against the GB_API
#   declarations of the installed headers, both directions;
# - tests/install/outside.c built through `pkg-config --cflags --libs gearbench` (and
#   --static against libgearbench.a) and through find_package(gearbench) (shared, and the
#   static component), each run from outside the tree with GB_SOURCE_DIR unset;
# - python/tests (pytest) against the installed library, headers and CLI;
# - the installed CLI from outside the tree; the prefix moved elsewhere (the data lookup
#   is relative: the CLI, and the library loaded from the moved lib/); the CLI alone
#   without its data (exit 66 naming the folders tried).
# usage: bash test_install.sh BUILD_DIR
set -u
B=$(cd "${1:?usage: test_install.sh BUILD_DIR}" && pwd)
HERE=$(cd "$(dirname "$0")" && pwd)
SRC=$(cd "$HERE/../.." && pwd)
T=$(mktemp -d "${TMPDIR:-/tmp}/gb_install.XXXXXX")
trap '[ -n "${GB_KEEP_INSTALL_TEST:-}" ] || rm -rf "$T"' EXIT
P=$T/prefix
fails=0
pass() { echo "ok: $*"; }
fail() { echo "FAILED: $*"; fails=$((fails + 1)); }
die() { echo "FAILED: $*"; exit 1; }
cache() { sed -n "s/^$1:[A-Z]*=//p" "$B/CMakeCache.txt"; }
LIBDIR=$(cache CMAKE_INSTALL_LIBDIR); LIBDIR=${LIBDIR:-lib}
VERSION=$(sed -n 's/^#define GB_VERSION_STRING "\(.*\)"/\1/p' "$B/include/gearbench/version.h")
# a clean environment: nothing that points at the source tree or a data folder
clean_env=(env -u GB_SOURCE_DIR -u GB_BUILD_DIR -u GEARBENCH_DATA_DIR -u GEARBENCH_PARAMS
           -u LD_LIBRARY_PATH -u PKG_CONFIG_PATH -u CMAKE_PREFIX_PATH)

# ---- install
cmake --install "$B" --prefix "$P" > "$T/install.log" 2>&1 \
    || { cat "$T/install.log"; die "cmake --install $B --prefix $P"; }
pass "cmake --install into a temporary prefix ($(grep -c Installing "$T/install.log") files)"
for f in include/gearbench/version.h include/gearbench/gearbench.h include/gearbench/api.h \
         include/gearbench/error.h "$LIBDIR/libgearbench.so.$VERSION" "$LIBDIR/libgearbench.a" \
         "$LIBDIR/pkgconfig/gearbench.pc" "$LIBDIR/cmake/gearbench/gearbenchConfig.cmake" \
         "$LIBDIR/cmake/gearbench/gearbenchConfigVersion.cmake" \
         "$LIBDIR/cmake/gearbench/gearbenchTargets.cmake" bin/gearbench \
         share/gearbench/worm-gear.ini share/gearbench/mesh-stiffness.csv \
         share/gearbench/campaign/campaign.ini; do
    [ -e "$P/$f" ] || fail "installed tree lacks $f"
done
for h in "$SRC"/include/gearbench/*.h; do
    cmp -s "$h" "$P/include/gearbench/$(basename "$h")" || fail "header $(basename "$h") not installed as is"
done
[ "$(readlink "$P/$LIBDIR/libgearbench.so")" = libgearbench.so.0 ] \
    && [ "$(readlink "$P/$LIBDIR/libgearbench.so.0")" = "libgearbench.so.$VERSION" ] \
    || fail "libgearbench.so -> .so.0 -> .so.$VERSION links"
soname=$(readelf -d "$P/$LIBDIR/libgearbench.so.$VERSION" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
[ "$soname" = libgearbench.so.0 ] && pass "soname $soname, version $VERSION" || fail "soname '$soname'"
if readelf -d "$P/$LIBDIR/libgearbench.so.$VERSION" "$P/bin/gearbench" | grep -E 'R(UN)?PATH' | grep -q "$B"; then
    fail "an installed binary keeps an RPATH into the build tree"
fi
if [ -f "$B/gearbench.1" ]; then
    [ -f "$P/share/man/man1/gearbench.1" ] && pass "man page installed" || fail "man page not installed"
fi
for f in "$P/$LIBDIR/libgearbench.so.$VERSION" "$P/bin/gearbench"; do
    objcopy -O binary --only-section=.rodata "$f" "$T/rodata" 2>/dev/null
    grep -q -F "$SRC" "$T/rodata" && fail "$(basename "$f") names the source tree ($SRC)"
done
grep -rl -F "$SRC" "$P/$LIBDIR/pkgconfig" "$P/$LIBDIR/cmake" "$P/include" && fail "package files name the source tree"
pass "the installed tree is complete and does not name the source tree"

# ---- exports: the .so's dynamic symbols = the GB_API declarations of the headers
nm -D --defined-only "$P/$LIBDIR/libgearbench.so" | awk '{print $3}' | sed 's/@.*//' | sort -u > "$T/exported"
/usr/bin/python3 - "$P/include/gearbench" > "$T/declared" <<'PY' || die "parsing the installed headers"
import pathlib, re, sys
names = set()
for h in sorted(pathlib.Path(sys.argv[1]).glob("*.h")):
    text = re.sub(r"/\*.*?\*/|//[^\n]*", " ", h.read_text(), flags=re.S)
    text = "\n".join(l for l in text.splitlines() if not l.lstrip().startswith("#"))
    # GB_API <return type> name(  -- the declared name is the last word before "("
    names.update(re.findall(r"\bGB_API\b[^;{}()]*?\b([A-Za-z_]\w*)\s*\(", text))
print("\n".join(sorted(names)))
PY
n_exp=$(wc -l < "$T/exported"); n_dec=$(wc -l < "$T/declared")
extra=$(comm -23 "$T/exported" "$T/declared"); missing=$(comm -13 "$T/exported" "$T/declared")
[ -z "$extra" ] || fail "exported but not declared GB_API in include/gearbench/*.h: $(echo $extra)"
[ -z "$missing" ] || fail "declared GB_API but not exported: $(echo $missing)"
grep -qv '^gb_' "$T/exported" && fail "exported names outside gb_: $(grep -v '^gb_' "$T/exported" | tr '\n' ' ')"
[ -z "$extra$missing" ] && pass "nm -D: $n_exp symbols exported = the $n_dec GB_API declarations, all gb_"

# ---- the outside program through pkg-config
export PKG_CONFIG_PATH=$P/$LIBDIR/pkgconfig
pc_flags=$(pkg-config --cflags --libs gearbench) || die "pkg-config --cflags --libs gearbench"
[ "$(pkg-config --modversion gearbench)" = "$VERSION" ] || fail "pkg-config --modversion"
[ "$(pkg-config --variable=pkgdatadir gearbench)" = "$P/share/gearbench" ] || fail "pkg-config pkgdatadir"
mkdir -p "$T/pc" "$T/elsewhere"
# shellcheck disable=SC2086
cc -std=c17 -Wall -Wextra -Werror "$HERE/outside.c" -o "$T/pc/outside" $pc_flags -lm \
   -Wl,-rpath,"$(pkg-config --variable=libdir gearbench)" 2> "$T/cc.log" \
    || { cat "$T/cc.log"; die "cc outside.c \$(pkg-config --cflags --libs gearbench)"; }
ldd "$T/pc/outside" | grep -q "libgearbench.so.0 => $P/$LIBDIR/libgearbench.so.0" \
    || fail "outside (pkg-config) does not load the installed libgearbench.so.0"
run_outside() {   # label, binary, prefix [VAR=value...]
    local label=$1 bin=$2 prefix=$3
    shift 3
    (cd "$T/elsewhere" && "${clean_env[@]}" "$@" "$bin" "$prefix") > "$T/out.$label" 2>&1
    local st=$?
    if [ $st -eq 0 ] && grep -q '^all checks passed$' "$T/out.$label"; then
        pass "outside ($label): $(grep -E '^(chain|  mode 1 )' "$T/out.$label" | tr -s ' ' | tr '\n' ';')"
    else
        cat "$T/out.$label"; fail "outside ($label) exit $st"
    fi
}
run_outside pkg-config "$T/pc/outside" "$P"
# libgearbench.a against the system's shared libraries: its Requires.private modules and
# Libs.private must name everything it needs (`pkg-config --static` would also pull in
# those modules' own private libraries, for a fully static link)
pc_private=$(pkg-config --print-requires-private gearbench | awk '{print $1}' | tr '\n' ' ')
pc_static="$P/$LIBDIR/libgearbench.a $(pkg-config --libs gearbench $pc_private) $(sed -n 's/^Libs.private: //p' "$PKG_CONFIG_PATH/gearbench.pc")"
# shellcheck disable=SC2086
cc -std=c17 -Wall -Wextra -Werror $(pkg-config --cflags gearbench) "$HERE/outside.c" \
   -o "$T/pc/outside_static" $pc_static -lm 2> "$T/cc.log" \
    || { cat "$T/cc.log"; die "cc outside.c libgearbench.a + Requires.private + Libs.private"; }
ldd "$T/pc/outside_static" | grep -q libgearbench && fail "outside (libgearbench.a) loads libgearbench.so"
# linked statically and outside the prefix, a program has no relative way to the data:
# it names it (or relies on the configured data folder)
run_outside "pkg-config, libgearbench.a" "$T/pc/outside_static" "$P" GEARBENCH_DATA_DIR="$P/share/gearbench"
unset PKG_CONFIG_PATH

# ---- the outside program through find_package(gearbench)
for link in shared static; do
    cmake -S "$HERE" -B "$T/cmake-$link" -DCMAKE_PREFIX_PATH="$P" -DGB_LINK=$link \
          -DCMAKE_BUILD_TYPE=Release > "$T/cmake.log" 2>&1 \
        && cmake --build "$T/cmake-$link" >> "$T/cmake.log" 2>&1 \
        || { cat "$T/cmake.log"; die "find_package(gearbench) project ($link)"; }
    data=()
    [ $link = static ] && data=(GEARBENCH_DATA_DIR="$P/share/gearbench")
    run_outside "find_package, $link" "$T/cmake-$link/outside" "$P" "${data[@]}"
done
ldd "$T/cmake-shared/outside" | grep -q "$P/$LIBDIR/libgearbench.so.0" \
    || fail "outside (find_package) does not load the installed libgearbench.so.0"

# ---- the installed CLI, from outside the tree
G=$P/bin/gearbench
v=$(cd "$T/elsewhere" && "${clean_env[@]}" "$G" --version)
[ "$v" = "gearbench $VERSION" ] && pass "installed CLI: $v" || fail "gearbench --version printed '$v'"
(cd "$T/elsewhere" && "${clean_env[@]}" "$G" modes) > "$T/modes" 2>&1
grep -qE '^ +1 +1149\.0 ' "$T/modes" && pass "installed CLI: gearbench modes (mode 1 at 1149.0 Hz)" \
    || { cat "$T/modes"; fail "installed gearbench modes"; }

# ---- the Python package's tests against the installed prefix: the library found through
# the prefix's gearbench.pc (no GEARBENCH_LIBRARY), its headers for the cdef check, its CLI
if [ -x /usr/bin/python3 ] && /usr/bin/python3 -c 'import cffi, numpy, pytest' 2>/dev/null; then
    (cd "$T/elsewhere" && "${clean_env[@]}" -u GEARBENCH_LIBRARY PKG_CONFIG_PATH="$P/$LIBDIR/pkgconfig" \
        GEARBENCH_INCLUDE_DIR="$P/include" GEARBENCH="$P/bin/gearbench" PYTHONDONTWRITEBYTECODE=1 \
        /usr/bin/python3 -m pytest -q -p no:cacheprovider "$SRC/python/tests") > "$T/pytest.log" 2>&1
    st=$?
    lp=$(cd "$T/elsewhere" && "${clean_env[@]}" -u GEARBENCH_LIBRARY PKG_CONFIG_PATH="$P/$LIBDIR/pkgconfig" \
         PYTHONPATH="$SRC/python" PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 -c \
         'import gearbench; print(gearbench.library_path)' 2>&1)
    if [ $st -eq 0 ] && [ "${lp#"$P/"}" != "$lp" ]; then
        pass "Python tests against the installed library ($lp): $(tail -n 1 "$T/pytest.log")"
    else
        tail -n 40 "$T/pytest.log"; fail "Python tests against the installed library (exit $st, loaded '$lp')"
    fi
else
    echo "skip: python3 with cffi, numpy and pytest is not installed"
fi

# ---- a moved prefix: the data is found relative to the library and to the executable
mv "$P" "$T/moved"
M=$T/moved
(cd "$T/elsewhere" && "${clean_env[@]}" "$M/bin/gearbench" modes) > "$T/modes" 2>&1 \
    && grep -qE '^ +1 +1149\.0 ' "$T/modes" && pass "moved prefix: the CLI finds its data" \
    || { cat "$T/modes"; fail "moved prefix: gearbench modes"; }
# outside (pkg-config) lives in $T/pc: only the library's own folder leads to the data
(cd "$T/elsewhere" && "${clean_env[@]}" LD_LIBRARY_PATH="$M/$LIBDIR" "$T/pc/outside" "$M") \
    > "$T/out.moved" 2>&1 && grep -q '^all checks passed$' "$T/out.moved" \
    && pass "moved prefix: the shared library finds its data beside itself" \
    || { cat "$T/out.moved"; fail "moved prefix: outside with LD_LIBRARY_PATH=$M/$LIBDIR"; }

# ---- the CLI without its data: exit 66 and the folders tried
datadir=$(cache CMAKE_INSTALL_PREFIX)/share/gearbench
if [ -e "$datadir" ]; then
    echo "skip: the configured data folder $datadir exists on this machine"
else
    mkdir -p "$T/bare/bin" && cp "$M/bin/gearbench" "$T/bare/bin/"
    (cd "$T/elsewhere" && "${clean_env[@]}" "$T/bare/bin/gearbench" modes) > "$T/bare.out" 2> "$T/bare.err"
    st=$?
    if [ $st -eq 66 ] && grep -qF "cannot find 'worm-gear.ini' in the gearbench data folders (tried '" "$T/bare.err" \
       && grep -qF "$T/bare/share/gearbench'" "$T/bare.err" && grep -qF "'$datadir'" "$T/bare.err"; then
        pass "no data: exit 66, $(head -c 120 "$T/bare.err")..."
    else
        cat "$T/bare.err"; fail "no data: exit $st"
    fi
fi

[ $fails -eq 0 ] || { echo "$fails check(s) failed"; exit 1; }
echo "all install checks passed"
