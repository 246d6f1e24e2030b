#!/usr/bin/env bash
# meshmatch — do two CLIs give the same maps? Every pair of meshmatch_bench_match (62; or those
# its --group / --dataset / --quick select, passed through) matched with defaults by both
# binaries: MD5 of both dense maps and the vertex-to-point map, per pair, and the number of
# source vertices whose forward image differs. For changes meant to keep every map bit for bit
# (bench/README "Speed"); ~20 min natively on the 2-core VM.
#
#   bash bench/compare_maps.sh BASELINE_CLI [NEW_CLI] [--data DIR] [meshmatch_bench_match filters]
#
# NEW_CLI defaults to build/native/meshmatch, DIR to ../shared/data. Exit 1 if any pair differs.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
base="${1:?usage: compare_maps.sh BASELINE_CLI [NEW_CLI] [--data DIR] [filters]}"
shift
new="$root/build/native/meshmatch"
if [[ $# -gt 0 && "$1" != --* ]]; then new="$1"; shift; fi
data="$root/../shared/data"
filters=()
while [[ $# -gt 0 ]]; do
  if [[ "$1" == --data ]]; then data="$2"; shift 2; else filters+=("$1"); shift; fi
done
bench="$root/build/native/bench/meshmatch_bench_match"
[[ -x "$bench" ]] || { echo "compare_maps: $bench not built (cmake -DMESHMATCH_BUILD_BENCHMARKS=ON)" >&2; exit 2; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
diffs=0 n=0
while read -r dir a b; do
  s="$data/$dir/$a.off" t="$data/$dir/$b.off"
  for who in base new; do
    cli="$base"; [[ $who == new ]] && cli="$new"
    "$cli" match "$s" "$t" --out "$tmp/$who.fwd" --out-reverse "$tmp/$who.bwd" --out-points "$tmp/$who.pts" >/dev/null 2>"$tmp/$who.err" ||
      { echo "compare_maps: $who failed on $dir $a $b: $(tail -1 "$tmp/$who.err")" >&2; exit 2; }
  done
  x=$(cat "$tmp/base.fwd" "$tmp/base.bwd" "$tmp/base.pts" | md5sum | cut -c1-12)
  y=$(cat "$tmp/new.fwd" "$tmp/new.bwd" "$tmp/new.pts" | md5sum | cut -c1-12)
  moved=$(paste -d' ' "$tmp/base.fwd" "$tmp/new.fwd" | awk '$1 != $2' | wc -l)
  n=$((n + 1))
  if [[ $x == "$y" ]]; then verdict=same; else verdict=DIFF; diffs=$((diffs + 1)); fi
  echo "$dir $a $b $x $y $verdict forward_vertices_moved=$moved"
done < <("$bench" --list-pairs --data "$data" "${filters[@]}")
echo "compare_maps: $((n - diffs)) of $n pairs byte-identical"
[[ $diffs -eq 0 ]]
