#!/usr/bin/env bash
# Matches many pairs with `meshmatch match`, scheduled by GNU parallel (Debian `parallel`,
# installed by scripts/setup.sh).
#
#   scripts/batch_match.sh PAIRS OUTDIR [--jobs N] [--line K] [--retry-failed] [--bin MESHMATCH]
#                          [-- MATCH OPTIONS…]
#
# PAIRS: one pair per line, 'SOURCE TARGET' (paths separated by white space, relative to the
# current directory; '#' comments and blank lines are skipped). Each pair gets a key, its two
# file names and 8 hex digits of the SHA-1 of both paths (so reordering PAIRS or adding lines
# keeps every key), and in OUTDIR:
#   maps/KEY.txt        the map (`match --out`: one target vertex per source vertex)
#   reports/KEY.json    the report (`match --report`)
#   logs/KEY.log        stderr of the run (its last line is {"error","kind"} when it failed)
#   status/KEY.tsv      'exit seconds source target' — written last; its presence marks the pair done
#   summary.csv         one row per pair of PAIRS (rewritten at the end of every run)
#   joblog              GNU parallel's job log of the last run
# Every file is written in OUTDIR/tmp and renamed into place (atomic on one file system), so a
# killed run leaves no partial file. Rerunning resumes: pairs with a status file are skipped;
# with --retry-failed, those that exited non-zero are run again. Exit: 0 when every pair of
# PAIRS succeeded, 1 when some failed (see summary.csv), 2 on bad usage.
# --line K runs only the K-th pair (1-based, counting pairs, not comments), for a Slurm array:
#   sbatch --array=1-$(grep -cv '^\s*\(#\|$\)' pairs.txt) --wrap 'scripts/batch_match.sh pairs.txt out --line $SLURM_ARRAY_TASK_ID'
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)

usage() {
  sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}

# --- one pair (run by GNU parallel): __job OUTDIR BIN SOURCE TARGET [MATCH OPTIONS…] ---
if [ "${1:-}" = "__job" ]; then
  shift
  out=$1 bin=$2 src=$3 tgt=$4
  shift 4
  key=$(bash "$0" __key "$src" "$tgt")
  tmp=$(mktemp -d "$out/tmp/$key.XXXXXX")
  start=$(date +%s.%N)
  set +e
  "$bin" match "$src" "$tgt" --out "$tmp/map.txt" --report "$tmp/report.json" "$@" > /dev/null 2> "$tmp/log"
  rc=$?
  set -e
  end=$(date +%s.%N)
  if [ "$rc" -ge 128 ]; then rm -rf "$tmp"; exit "$rc"; fi  # killed: leave the pair to the next run
  secs=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.3f", b - a }')
  [ -f "$tmp/map.txt" ] && mv -f "$tmp/map.txt" "$out/maps/$key.txt"
  [ -f "$tmp/report.json" ] && mv -f "$tmp/report.json" "$out/reports/$key.json"
  mv -f "$tmp/log" "$out/logs/$key.log"
  printf '%s\t%s\t%s\t%s\n' "$rc" "$secs" "$src" "$tgt" > "$tmp/status"
  mv -f "$tmp/status" "$out/status/$key.tsv"
  rmdir "$tmp"
  exit 0  # the pair's own exit status is in its status file, not the scheduler's
fi

# --- the key of a pair: __key SOURCE TARGET ---
if [ "${1:-}" = "__key" ]; then
  a=$(basename "$2"); b=$(basename "$3")
  a=${a%.*}; b=${b%.*}
  h=$(printf '%s\t%s' "$2" "$3" | sha1sum | cut -c1-8)
  printf '%s__%s__%s\n' "${a//[^A-Za-z0-9_.-]/_}" "${b//[^A-Za-z0-9_.-]/_}" "$h"
  exit 0
fi

[ $# -ge 2 ] || usage
pairs=$1 out=$2
shift 2
jobs=$(nproc) line=0 retry=0 bin=${MESHMATCH_BIN:-$root/build/native/meshmatch}
opts=()
while [ $# -gt 0 ]; do
  case "$1" in
    --jobs) [ $# -ge 2 ] || usage; jobs=$2; shift 2 ;;
    --line) [ $# -ge 2 ] || usage; line=$2; shift 2 ;;
    --retry-failed) retry=1; shift ;;
    --bin) [ $# -ge 2 ] || usage; bin=$2; shift 2 ;;
    --) shift; opts=("$@"); break ;;
    -h|--help) usage ;;
    *) echo "batch_match.sh: unknown argument '$1'" >&2; usage ;;
  esac
done
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "batch_match.sh: --jobs must be a positive integer" >&2; exit 2; }
[[ "$line" =~ ^[0-9]+$ ]] || { echo "batch_match.sh: --line must be a positive integer" >&2; exit 2; }
[ -r "$pairs" ] || { echo "batch_match.sh: cannot read '$pairs'" >&2; exit 2; }
[ -x "$bin" ] || { echo "batch_match.sh: no meshmatch binary at '$bin' (build first, or --bin)" >&2; exit 2; }
command -v parallel > /dev/null || { echo "batch_match.sh: GNU parallel is missing (bash scripts/setup.sh installs it)" >&2; exit 2; }
for o in "${opts[@]}"; do
  case "$o" in --out|--report|--out-reverse|--out-points|--out-points-reverse)
    echo "batch_match.sh: '$o' is set by the batch (OUTDIR/maps, OUTDIR/reports)" >&2; exit 2 ;;
  esac
done

mkdir -p "$out"/{maps,reports,logs,status,tmp}
[ "$line" -eq 0 ] && find "$out/tmp" -mindepth 1 -maxdepth 1 -exec rm -rf {} +  # left by a killed run

# The pairs (tab-separated source, target); malformed lines are usage errors.
list=$(mktemp)
todo=$(mktemp)
trap 'rm -f "$list" "$todo"' EXIT
awk 'NF == 0 || $1 ~ /^#/ { next }
     NF != 2 { printf "batch_match.sh: %s:%d: expected SOURCE TARGET, got %d fields\n", FILENAME, NR, NF > "/dev/stderr"; bad = 1; next }
     { print $1 "\t" $2 }
     END { exit bad }' "$pairs" > "$list" || exit 2
n=$(wc -l < "$list")
[ "$n" -gt 0 ] || { echo "batch_match.sh: '$pairs' lists no pairs" >&2; exit 2; }
if [ "$line" -gt 0 ]; then
  [ "$line" -le "$n" ] || { echo "batch_match.sh: --line $line, but '$pairs' lists $n pairs" >&2; exit 2; }
  sed -n "${line}p" "$list" > "$todo.one" && mv "$todo.one" "$list"
fi

skipped=0
while IFS=$'\t' read -r s t; do
  k=$(bash "$0" __key "$s" "$t")
  if [ -f "$out/status/$k.tsv" ]; then
    if [ "$retry" -eq 1 ] && [ "$(cut -f1 "$out/status/$k.tsv")" != "0" ]; then
      rm -f "$out/status/$k.tsv"
    else
      skipped=$((skipped + 1)); continue
    fi
  fi
  printf '%s\t%s\n' "$s" "$t" >> "$todo"
done < "$list"
echo "batch_match.sh: $(wc -l < "$list") pairs, $skipped already done, $(wc -l < "$todo") to run on $jobs jobs" >&2

if [ -s "$todo" ]; then
  # --halt never: one failing pair does not stop the others. A signal to this script reaches
  # parallel, which ends the running jobs; their temporary folders are removed on the next run.
  parallel --will-cite --jobs "$jobs" --colsep '\t' --halt never --joblog "$out/joblog" -q \
    bash "$0" __job "$out" "$bin" {1} {2} "${opts[@]}" < "$todo"
fi

# summary.csv: one row per pair of PAIRS, from the status files and reports.
if [ "$line" -gt 0 ]; then  # one task of an array: its own exit status; no summary (tasks would race)
  IFS=$'\t' read -r s t < "$list"
  rc=$(cut -f1 "$out/status/$(bash "$0" __key "$s" "$t").tsv" 2> /dev/null || echo 1)
  [ "$rc" = 0 ] && exit 0 || exit 1
fi
keys=$(mktemp)
while IFS=$'\t' read -r s t; do printf '%s\t%s\t%s\n' "$(bash "$0" __key "$s" "$t")" "$s" "$t"; done \
  < <(awk 'NF == 2 && $1 !~ /^#/ { print $1 "\t" $2 }' "$pairs") > "$keys"
node "$here/batch_summary.mjs" "$out" "$keys" > "$out/tmp/summary.csv"
mv -f "$out/tmp/summary.csv" "$out/summary.csv"
rm -f "$keys"
failed=$(awk -F, 'NR > 1 && $4 != "ok" { n++ } END { print n + 0 }' "$out/summary.csv")
echo "batch_match.sh: $(($(wc -l < "$out/summary.csv") - 1)) pairs in $out/summary.csv, $failed not ok" >&2
[ "$failed" -eq 0 ]
