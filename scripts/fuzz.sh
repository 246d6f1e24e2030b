#!/usr/bin/env bash
# Fuzzes every reader with libFuzzer + ASan + UBSan (tests/fuzz): builds them with clang in
# build/fuzz, seeds each harness with tests/data/malformed and small valid files, runs each for
# SECONDS (default 60), one after the other (or only the HARNESSes named: mesh, text_readers).
# Findings (crash-*, leak-*, timeout-*, oom-*) are written to build/fuzz/findings/<harness>/;
# the exit status is non-zero if there are any.
#   bash scripts/fuzz.sh [SECONDS] [HARNESS…]   (FUZZ_TIMEOUT: seconds one input may take, default 10;
#   on a loaded machine a slow input can pass it: rerun a timeout-* file alone to check)
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
[ $# -gt 0 ] && shift
harnesses=("$@")
[ ${#harnesses[@]} -gt 0 ] || harnesses=(mesh text_readers)
out=build/fuzz
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ is missing (Debian: clang)" >&2; exit 2; }
cmake -S . -B "$out" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMESHMATCH_FUZZ=ON \
  -DMESHMATCH_BUILD_TESTS=OFF >/dev/null
cmake --build "$out" -j"$(nproc)" --target meshmatch_fuzz_mesh meshmatch_fuzz_text_readers >/dev/null

# Seeds: the first byte selects the reader (tests/fuzz/*.cpp).
seed() { mkdir -p "$1"; { printf "\\x$(printf %02x "$2")"; cat "$3"; } > "$1/$(basename "$3").$2"; }
mesh_seeds=$out/seeds/mesh text_seeds=$out/seeds/text
rm -rf "$out/seeds"
for f in tests/data/malformed/* web/assets/default_a.glb; do
  case "${f##*.}" in off) k=0 ;; ply) k=1 ;; obj) k=2 ;; gltf) k=3 ;; glb) k=4 ;; xyz) k=5 ;; *) continue ;; esac
  seed "$mesh_seeds" "$k" "$f"
  seed "$mesh_seeds" $((k + 18)) "$f"   # the same with allow_points
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '3\n\n0 1 2\n1 0 1\n2 1 0\n\n0 5 2\n5 0 3\n2 3 0\n' > "$tmp/qap.dat"; seed "$text_seeds" 0 "$tmp/qap.dat"
printf '3 22\n2 3 1\n' > "$tmp/qap.sln"; seed "$text_seeds" 1 "$tmp/qap.sln"
printf '1\n5\n7\n99\n' > "$tmp/ids.vts"; seed "$text_seeds" 2 "$tmp/ids.vts"; seed "$text_seeds" 3 "$tmp/ids.vts"
seq 0 49 > "$tmp/map.txt"; seed "$text_seeds" 4 "$tmp/map.txt"
printf '0 1 0 0\n1 0.5 0.25 0.25\n2 0 0 1\n3 0.2 0.3 0.5\n' > "$tmp/points.txt"; seed "$text_seeds" 5 "$tmp/points.txt"
seq 0 39 | awk '{print $1 % 3}' > "$tmp/labels.txt"; seed "$text_seeds" 6 "$tmp/labels.txt"
printf '# pairs\n0 1\n2 3\n\n29 39\n' > "$tmp/pairs.txt"; seed "$text_seeds" 7 "$tmp/pairs.txt"

# the text readers' corpus (tests/data/malformed/text/expected.tsv: file, reader, kind)
tail -n +2 tests/data/malformed/text/expected.tsv | while IFS=$'\t' read -r file reader _; do
  case "$reader" in qaplib) k=0 ;; vertex_ids) k=2 ;; map) k=4 ;; point_map) k=5 ;; labels) k=6 ;; *) continue ;; esac
  seed "$text_seeds" "$k" "tests/data/malformed/text/$file"
done

status=0
for h in "${harnesses[@]}"; do
  seeds=$out/seeds/${h%%_*}
  corpus=$out/corpus/$h findings=$out/findings/$h
  rm -rf "$findings"
  mkdir -p "$corpus" "$findings"
  echo "== meshmatch_fuzz_$h: ${secs} s"
  if ! "$out/tests/fuzz/meshmatch_fuzz_$h" -max_total_time="$secs" -timeout="${FUZZ_TIMEOUT:-10}" -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$findings/" "$corpus" "$seeds" 2>&1 | tail -n 25; then
    status=1
  fi
  if compgen -G "$findings/*" >/dev/null; then echo "findings in $findings:"; ls "$findings"; status=1; fi
done
exit $status
