#!/usr/bin/env bash
# End-to-end check of the HTML report (gearbench/report.h): test_report writes a sample
# report with every kind of chart, then tests/support/check_report.py checks that it is
# self-contained and well-formed and, when chromium is installed, that a headless browser
# renders all of its charts into a non-trivial screenshot, and that at a 1400 px wide
# window nothing is clipped (a measuring script injected into a test copy only: no box
# whose content is wider than it, no chart text outside its <svg>). Then the real page:
# `gearbench validate` on the shipped campaign, linear and with [report] spectra = db,
# must show its physical units (TE in um and urad, the channels' m/s^2 and N, dB re 1
# unit), never a bare SI prefix as a tick label, and pass the same 1400 px check; so
# must a small `gearbench sweep` page (its wide tables).
# Without chromium: SKIP, exit 0.
# usage: bash test_report_browser.sh [/path/to/gearbench]  (env: GB_BUILD_DIR, GB_SOURCE_DIR,
# optional GB_CHROMIUM: the browser, default /usr/bin/chromium)
set -euo pipefail

build=${GB_BUILD_DIR:?GB_BUILD_DIR is not set}
src=${GB_SOURCE_DIR:?GB_SOURCE_DIR is not set}
gearbench=${1:-${GEARBENCH:-}}
py=/usr/bin/python3
html=$build/sample-report.html
browser=${GB_CHROMIUM:-/usr/bin/chromium}

if [ ! -x "$build/test_report" ]; then
    echo "FAIL: $build/test_report is not built (cmake --build $build --target test_report)"
    exit 1
fi
if [ ! -x "$py" ]; then
    echo "FAIL: $py is missing (apt-get install python3)"
    exit 1
fi

rm -f "$html"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
log=$tmp/log
if ! (cd "$build" && GB_BUILD_DIR="$build" "$build/test_report") >"$log" 2>&1; then
    cat "$log"
    echo "FAIL: test_report failed, so there is no sample report to render"
    exit 1
fi
if [ ! -s "$html" ]; then
    echo "FAIL: test_report did not write $html"
    exit 1
fi

# The charts the sample report holds (tests/test_report.c, sample_ids): listed here as
# well, so that a chart lost between the C side and the browser shows up.
charts=(te-1200-4 te-1200-8 te-1200-12 te-1800-4 te-1800-8 te-1800-12
        te-2100-4 te-2100-8 te-2100-12 index-speed-x index-speed-y index-speed-z
        norm-speed index-torque-y orders-te orders-acc-log ias-1200 te-nm
        te-um-urad orders-db)

status=0
"$py" "$src/tests/support/check_report.py" --browser "$browser" --exact --overflow 1400 \
    --screenshot "$build/sample-report.png" "$html" "${charts[@]}" || status=$?
case $status in
    0)  echo "PASS: sample report renders with ${#charts[@]} charts, nothing clipped at 1400 px ($build/sample-report.png)" ;;
    77) echo "SKIP: chromium is not installed; static checks passed"; exit 0 ;;
    *)  echo "FAIL: check_report.py found problems (status $status)"; exit 1 ;;
esac

# ---- the real report of the shipped campaign ----
if [ -z "$gearbench" ] || [ ! -x "$gearbench" ]; then
    echo "FAIL: no gearbench binary given (argument 1 or \$GEARBENCH): the campaign report is not checked"
    exit 1
fi
camp=$src/datasets/campaign
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
# the campaign with absolute paths and without its housing FRFs (so that the model's
# channels stay forces, in N), linear (as shipped) and with [report] spectra = db
sed -e "s#^params = ../#params = $src/datasets/#" \
    -e "s#^tape_calibration = #tape_calibration = $camp/#" \
    -e "/= housing\//d" \
    -e "s#^recording = #recording = $camp/#" "$camp/campaign.ini" >"$tmp/linear.ini"
cp "$tmp/linear.ini" "$tmp/db.ini"
printf '\n[report]\nspectra = db\n' >>"$tmp/db.ini"
for mode in linear db; do
    if ! GB_NO_PROGRESS=1 "$gearbench" validate "$tmp/$mode.ini" -o "$tmp/$mode" >"$log" 2>&1; then
        fail "gearbench validate ($mode) failed: $(tail -5 "$log")"
        continue
    fi
    page=$tmp/$mode/report.html
    ids=(te-0 te-phys-0 te-phys-8 orders-te-0 orders-0-0 bars-0-0 norm-0-y ias-0)
    st=0
    "$py" "$src/tests/support/check_report.py" --browser "$browser" --overflow 1400 \
        --screenshot "$build/campaign-report-$mode.png" "$page" "${ids[@]}" >"$log" 2>&1 || st=$?
    [ $st -eq 0 ] && echo "ok: campaign report ($mode spectra): $(grep '^overflow' "$log")" \
        || fail "campaign report ($mode spectra): $(cat "$log")"
    # the units on the page, and no tick label that is a number with a bare SI prefix
    # ("1 m" for 1e-3 would read as one metre)
    st=0
    "$py" - "$page" "$mode" "$src/datasets/worm-gear.ini" >"$log" 2>&1 <<'PYEOF' || st=$?
import re, sys
html = open(sys.argv[1], encoding="utf-8").read()
mode = sys.argv[2]
need = ["TE (\u00b5m)", "at the worm (\u00b5rad)", "m/s\u00b2", "worm order",
        "1 \u00b5m of TE is"]
need += ["dB re 1 m/s\u00b2", "dB re 1 N", "dB re 1 m)"] if mode == "db" else ["model (\u00b5N)", "TE (\u00b5m)"]
missing = [n for n in need if n not in html]
bare = re.findall(r'<text[^>]*text-anchor="(?:end|start|middle)"[^>]*>([\u2212\-]?[0-9.]+ ?[yzafpn\u00b5mkMGTPEZY])</text>', html)
if missing or bare:
    print("missing %s; bare-prefix tick labels %s" % (missing, sorted(set(bare))[:10]))
    sys.exit(1)
# the TE at the worm, computed here from the parameter file: 1 / (cos(phi_n) sin(lambda) R_w)
import configparser, math
ini = configparser.ConfigParser(inline_comment_prefixes=(";", "#"))
ini.read(sys.argv[3])
def num(key):
    for sec in ini.sections():
        if ini.has_option(sec, key):
            return float(ini.get(sec, key))
    raise KeyError(key)
zw, zg = num("worm_starts"), num("gear_teeth")
rw, rg = num("worm_radius_mm") / 1e3, num("gear_radius_mm") / 1e3
phi = math.radians(num("pressure_angle_deg"))
lam = math.atan(zw * rg / (zg * rw))
f = 1 / (math.cos(phi) * math.sin(lam) * rw)
m = re.search(r"1 \u00b5m of TE is ([0-9.]+) \u00b5rad", html)
if m is None or abs(float(m.group(1)) - f) > 5e-4 * f:
    print("TE at the worm: page says %s urad per um, expected %.4g" % (m.group(1) if m else None, f))
    sys.exit(1)
print("units present, no bare prefix, 1 um of TE = %s urad (expected %.4g)" % (m.group(1), f))
PYEOF
    [ $st -eq 0 ] && echo "ok: campaign report ($mode spectra): $(cat "$log")" \
        || fail "campaign report ($mode spectra) units: $(cat "$log")"
done
# the sweep page (14 columns of results, parameter keys as headers) at 1400 px too
if GB_NO_PROGRESS=1 "$gearbench" sweep --duration 0.2 --vary friction.mu=0,0.05 \
        --vary operation.gear_torque_Nm=4,8 --jobs 2 -o "$tmp/sweep" >"$log" 2>&1; then
    st=0
    "$py" "$src/tests/support/check_report.py" --browser "$browser" --overflow 1400 \
        "$tmp/sweep/sweep.html" >"$log" 2>&1 || st=$?
    [ $st -eq 0 ] && echo "ok: sweep report: $(grep '^overflow' "$log")" || fail "sweep report: $(cat "$log")"
else
    fail "gearbench sweep failed: $(tail -5 "$log")"
fi
[ $fails -eq 0 ] && echo "PASS: campaign reports (linear and dB spectra) in physical units, nothing clipped at 1400 px" \
    || { echo "FAIL: $fails problems"; exit 1; }
