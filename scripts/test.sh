#!/usr/bin/env bash
# Runs every test: installs what is missing, builds, then the native Catch2 tests (ctest), a
# fast subset of them built with ASan + UBSan (scripts/sanitize.sh), the CLI contract tests,
# the WASM/JS API tests in Node and the browser tests in Chromium.
# All suites run even if one fails; the exit status is non-zero if any failed.
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh || exit 1
bash scripts/build.sh || exit 1

passed=0
failed=0
skipped=0
status=0
log=$(mktemp)
trap 'rm -f "$log"' EXIT

# Adds a ctest log's counts to the totals (skipped: cases whose data are missing, exit code 4,
# tests/core/skip.h); no summary line counts as a failure.
count_ctest() {
  local line total nfail nskip
  line=$(grep -E "tests passed, [0-9]+ tests failed out of [0-9]+" "$1" | tail -1)
  if [ -z "$line" ]; then failed=$((failed + 1)); return; fi
  total=$(sed -E 's/.* out of ([0-9]+).*/\1/' <<<"$line")
  nfail=$(sed -E 's/.*passed, ([0-9]+) tests failed.*/\1/' <<<"$line")
  nskip=$(grep -cE "^\s*[0-9]+ - .*\(Skipped\)" "$1" || true)
  passed=$((passed + total - nfail - nskip))
  failed=$((failed + nfail))
  skipped=$((skipped + nskip))
}

echo "== native (ctest)"
ctest --test-dir build/native --output-on-failure -j"$(nproc)" 2>&1 | tee "$log"
[ "${PIPESTATUS[0]}" -eq 0 ] || status=1
count_ctest "$log"

# The same Catch2 suite built with ASan + UBSan: its fast subset (scripts/sanitize.sh).
echo "== native sanitized (ASan + UBSan, fast subset)"
bash scripts/sanitize.sh 2>&1 | tee "$log"
[ "${PIPESTATUS[0]}" -eq 0 ] || status=1
count_ctest "$log"

for suite in tests/cli tests/node tests/package tests/browser; do
  [ -d "$suite" ] || continue
  echo "== $suite (node --test)"
  node --test --test-reporter=tap "$suite"/ 2>&1 | tee "$log"
  [ "${PIPESTATUS[0]}" -eq 0 ] || status=1
  p=$(grep -E "^# pass [0-9]+" "$log" | tail -1 | awk '{print $3}')
  f=$(grep -E "^# fail [0-9]+" "$log" | tail -1 | awk '{print $3}')
  k=$(grep -E "^# skipped [0-9]+" "$log" | tail -1 | awk '{print $3}')
  skipped=$((skipped + ${k:-0}))
  if [ -z "$p" ]; then failed=$((failed + 1)); status=1; continue; fi
  passed=$((passed + p))
  failed=$((failed + ${f:-0}))
done

echo
echo "meshmatch: $passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ] || status=1
exit $status
