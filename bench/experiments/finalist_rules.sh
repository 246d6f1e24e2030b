#!/usr/bin/env bash
# The finalist-rule experiment (how MatchOptions' finalist_* defaults were set; docs/tuning_log.md):
# runs the matcher on the benchmark pairs keeping every finalist's final map, scores each against
# the ground truth, then replays choose_finalist (the matcher's own rule) under other policies.
#
#   bash bench/experiments/finalist_rules.sh [OUT_DIR] [-- MATCH_BENCH_ARGS...]
#   e.g. bash bench/experiments/finalist_rules.sh bench/out -- --group 3
#
# Needs the benchmarks built (cmake -S . -B build/native -DMESHMATCH_BUILD_BENCHMARKS=ON) and
# ../shared/data. The matcher runs take ~10 s per 5k pair natively (all 152 pairs: ~40 min on two
# cores); the replay takes a second. Writes OUT_DIR/finalists.tsv (one row per finalist) and
# OUT_DIR/finalist_replay.md (the table).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-bench/out}
shift || true
[ "${1:-}" = "--" ] && shift
bin=build/native/bench
for b in "$bin/meshmatch_bench_match" "$bin/experiments/meshmatch_experiment_finalist_replay"; do
  [ -x "$b" ] || { echo "missing $b: cmake -S . -B build/native -DMESHMATCH_BUILD_BENCHMARKS=ON && cmake --build build/native" >&2; exit 2; }
done
mkdir -p "$out"
table="$out/finalists.tsv"
rm -f "$table.tmp"
"$bin/meshmatch_bench_match" --finalist-table "$table.tmp" --out "$out" "$@" > "$out/finalist_runs.log"
mv "$table.tmp" "$table"
{
  echo "# Finalist rules replayed ($(date -u +%F), $(wc -l < "$table") finalists)"
  echo
  echo '## fraction under 0.25'
  "$bin/experiments/meshmatch_experiment_finalist_replay" "$table"
  echo
  echo '## fraction under 0.25, symmetric flip allowed'
  "$bin/experiments/meshmatch_experiment_finalist_replay" "$table" --flip
} | tee "$out/finalist_replay.md"
