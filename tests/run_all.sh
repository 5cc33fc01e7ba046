#!/usr/bin/env bash
# Installs the dependencies, builds with warnings as errors, runs every test (ctest), then runs
# each libFuzzer target for RFB_FUZZ_SECONDS (default 60) seconds. This is the README's test command.
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/install-deps.sh
cmake --preset ci
cmake --build --preset ci
ctest --preset ci

cmake --preset fuzz >/dev/null
cmake --build --preset fuzz --target fuzz_targets
seconds=${RFB_FUZZ_SECONDS:-60}
shopt -s nullglob
for target in build/fuzz/bin/fuzz_*; do
  name=$(basename "$target")
  corpus=build/fuzz/corpus/$name
  mkdir -p "$corpus"
  seeds=tests/fuzz/seeds/${name#fuzz_}
  echo "fuzzing $name for ${seconds}s"
  "$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -print_final_stats=1 \
    "$corpus" $( [ -d "$seeds" ] && echo "$seeds" ) 2>&1 | tail -n 15
done
echo "fuzz: all targets ran without a crash"
