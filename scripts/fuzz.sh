#!/usr/bin/env bash
# Runs each fuzz target (loader, table, cli_args) for a bounded time (default 60 s each). Needs cargo-fuzz
# (`cargo install cargo-fuzz`); cargo-fuzz's sanitizer flags need nightly features, so the
# stable compiler is asked for them with RUSTC_BOOTSTRAP=1. Crashing inputs land in
# fuzz/artifacts/<target>/; copy them to tests/fuzz-regressions/ so the test suite keeps them.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs=${1:-60}
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
# Build first, unfiltered: a compile error must show, not vanish in the filter below.
RUSTC_BOOTSTRAP=1 cargo fuzz build
for target in loader table cli_args; do
  mkdir -p "corpus/$target"
  cp -n seeds/$target/* "corpus/$target/" 2>/dev/null || true
  RUSTC_BOOTSTRAP=1 cargo fuzz run "$target" "corpus/$target" -- -max_total_time="$secs" -print_final_stats=1 2>&1 \
    | grep -E "stat::number_of_executed_units|stat::average_exec_per_sec|ERROR|panicked|SUMMARY|^Done" || true
done
