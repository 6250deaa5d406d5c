#!/usr/bin/env bash
# Renders report.html of a quick study in headless Chromium at 1280 and 800 px: fails on
# console errors, horizontal overflow, or key numbers below the first screen; saves the
# screenshots. Needs Debian's chromium and chromium-driver (apt-get install chromium chromium-driver).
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
