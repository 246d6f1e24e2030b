#!/usr/bin/env bash
# Builds a baseline revision for bench/speed_bench.mjs: a git worktree of REV at DIR with its
# native CLI (DIR/build/native/meshmatch) and its WebAssembly package (DIR/dist/meshmatch).
#   bash scripts/build_baseline.sh REV DIR      (e.g. af6f173 /tmp/meshmatch-baseline)
# Remove it afterwards with: git worktree remove --force DIR
set -euo pipefail
cd "$(dirname "$0")/.."
REV="${1:?usage: build_baseline.sh REV DIR}"
DIR="${2:?usage: build_baseline.sh REV DIR}"
JOBS="${JOBS:-2}"
if [[ ! -d "$DIR/.git" && ! -f "$DIR/.git" ]]; then
  git worktree add --detach "$DIR" "$REV"
fi
cd "$DIR"
ln -sfn "$(git -C "$OLDPWD" rev-parse --show-toplevel)/node_modules" node_modules 2>/dev/null || true
cmake -S . -B build/native -DCMAKE_BUILD_TYPE=Release -DMESHMATCH_BUILD_TESTS=OFF >/dev/null
cmake --build build/native -j"$JOBS" --target meshmatch
bash scripts/build_wasm.sh
echo "baseline $REV: $DIR/build/native/meshmatch, $DIR/dist/meshmatch"
