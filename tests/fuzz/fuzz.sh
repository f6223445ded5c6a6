#!/usr/bin/env bash
# Build the case-loader fuzz target (clang + libFuzzer + ASan/UBSan) and fuzz for SECONDS, starting
# from every shipped case and bad-input file; then replay the regression inputs.
#   tests/fuzz/fuzz.sh SECONDS [BUILD_DIR]     (an hour: tests/fuzz/fuzz.sh 3600)
# A crashing input is saved as BUILD_DIR/crash-*; copy it to tests/fuzz/regressions/ with the fix.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
seconds="${1:-60}"
build="${2:-$root/build/fuzz}"
command -v clang++ >/dev/null || { echo "fuzz: clang++ not installed (tools/setup.sh installs clang)"; exit 2; }
mkdir -p "$build/corpus"
cmake -S "$here" -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCPM_GENERATED_INCLUDE="$root/build/generated" >/dev/null
cmake --build "$build" -j"$(nproc)" >/dev/null
cp -n "$root"/cases/*.yaml "$root"/tests/errors/*.yaml "$root"/tests/e2e/cases/*.yaml "$build/corpus/" 2>/dev/null || true
export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1
# the regressions first: each must pass
regressions=("$here"/regressions/*)
if [ -e "${regressions[0]}" ]; then "$build/fuzz_case_loader" "${regressions[@]}" >/dev/null 2>&1 || { echo "fuzz: a regression input fails"; "$build/fuzz_case_loader" "${regressions[@]}"; exit 1; }; fi
cd "$build"
"$build/fuzz_case_loader" -max_total_time="$seconds" -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
    -dict="$here/yaml.dict" -print_final_stats=1 "$build/corpus" 2>"$build/fuzz.log" || { tail -40 "$build/fuzz.log"; exit 1; }
grep -E "stat::number_of_executed_units|stat::peak_rss_mb|cov:" "$build/fuzz.log" | tail -3
echo "fuzz: $seconds s without a failure"
