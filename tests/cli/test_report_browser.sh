#!/usr/bin/env bash
# End-to-end check of the HTML report (gearbench/report.h): test_report writes a sample
# report with every kind of chart, then tests/support/check_report.py checks that it is
# self-contained and well-formed and, when chromium is installed, that a headless browser
# renders all of its charts into a non-trivial screenshot. Without chromium: SKIP, exit 0.
# usage: bash test_report_browser.sh [/path/to/gearbench]  (env: GB_BUILD_DIR, GB_SOURCE_DIR,
# optional GB_CHROMIUM: the browser, default /usr/bin/chromium)
set -euo pipefail

build=${GB_BUILD_DIR:?GB_BUILD_DIR is not set}
src=${GB_SOURCE_DIR:?GB_SOURCE_DIR is not set}
py=/usr/bin/python3
html=$build/sample-report.html

if [ ! -x "$build/test_report" ]; then
    echo "FAIL: $build/test_report is not built (cmake --build $build --target test_report)"
    exit 1
fi
if [ ! -x "$py" ]; then
    echo "FAIL: $py is missing (apt-get install python3)"
    exit 1
fi

rm -f "$html"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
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
        norm-speed index-torque-y orders-te orders-acc-log ias-1200 te-nm)

status=0
"$py" "$src/tests/support/check_report.py" --browser "${GB_CHROMIUM:-/usr/bin/chromium}" --exact --screenshot "$build/sample-report.png" \
    "$html" "${charts[@]}" || status=$?
case $status in
    0)  echo "PASS: sample report renders with ${#charts[@]} charts ($build/sample-report.png)" ;;
    77) echo "SKIP: chromium is not installed; static checks passed"; exit 0 ;;
    *)  echo "FAIL: check_report.py found problems (status $status)"; exit 1 ;;
esac
