#!/usr/bin/env bash
# Renders a study's report (report.html and every detail page it links) in headless Chromium
# at 1280 and 800 px and fails on what a reader trips over: console errors, horizontal
# overflow, key numbers below the first screen, a summary page over 15 screens, figure text
# under 11 px as shown at 800 px, duplicate tick labels, numbered categorical axes (the
# bounds and the measured figures are printed; scripts/check_report.py). Saves a screenshot
# of each page. Needs Debian's chromium and chromium-driver (apt-get install chromium
# chromium-driver).
# usage: scripts/check-report.sh [REPORT_HTML] [SCREENSHOT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
report="${1:-}"
shots="${2:-target/report-check}"
if [ -z "$report" ]; then
    out="$(mktemp -d)/study"
    cargo run --release -q -p flexjoint-cli -- study --quick --out "$out" > /dev/null
    report="$out/report.html"
fi
python3 scripts/check_report.py "$report" "$shots"
