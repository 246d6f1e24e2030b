#!/usr/bin/env bash
# The Catch2 suite built with AddressSanitizer + UndefinedBehaviorSanitizer (build/sanitize,
# -DMESHMATCH_SANITIZE=ON). Any sanitizer report fails the case (-fno-sanitize-recover,
# halt_on_error; LeakSanitizer on).
#   bash scripts/sanitize.sh            the fast subset scripts/test.sh runs: the cases that need
#                                       no ../shared/data, without the end-to-end matcher cases
#                                       (~1 min of tests after a ~10 min build on two cores)
#   bash scripts/sanitize.sh --no-data  every case that needs no shared data (~5.5 min)
#   bash scripts/sanitize.sh --all      every case (slow: the matcher cases take ~3×)
set -euo pipefail
cd "$(dirname "$0")/.."
out=build/sanitize
JOBS=${JOBS:-$(nproc)}
cmake -S . -B "$out" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMESHMATCH_SANITIZE=ON >/dev/null
cmake --build "$out" -j"$JOBS" --target meshmatch_tests >/dev/null
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
case "${1:-}" in
  --all) select=(-E '^install\.') ;;
  --no-data) select=(-LE shared -E '^install\.') ;;
  *) select=(-LE shared -E '^(install\.|matcher:)') ;;
esac
ctest --test-dir "$out" --output-on-failure -j"$JOBS" "${select[@]}"
