#!/usr/bin/env bash
# Builds everything: the native library, CLI and tests (build/native), the WASM engine in
# its single- and multi-threaded builds (dist/meshmatch), and the static page (dist/).
# Incremental: reruns are fast when nothing changed.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
cmake -S . -B build/native -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/native -j"$JOBS"
bash scripts/build_wasm.sh
bash scripts/build_web.sh
