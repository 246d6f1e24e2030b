#!/usr/bin/env bash
# Builds the WebAssembly engine twice (single-threaded fallback and pthreads) and assembles
#   dist/meshmatch/{meshmatch.mjs,worker.mjs,meshmatch.d.mts}
#   dist/meshmatch/st/{meshmatch_engine.mjs,.wasm,meshmatch_engine_node.cjs,.wasm}
#   dist/meshmatch/mt/ the same plus the pthread worker scripts (*.worker.js)
# Idempotent; incremental (cmake) when nothing changed.
# Environment: JOBS (default 2), MESHMATCH_WASM_SIMD=OFF|autovec|sse2|ssse3|sse4.1 (default sse2;
# see wasm/CMakeLists.txt and bench/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."

# emcc 3.1.6 (Debian) runs its JS optimizer under Node and needs acorn etc. from here.
export NODE_PATH=/usr/share/nodejs
JOBS="${JOBS:-2}"
SIMD="${MESHMATCH_WASM_SIMD:-sse2}"

command -v emcmake >/dev/null || { echo "build_wasm.sh: emcmake not found (install emscripten)" >&2; exit 1; }

build() {  # build <dir> <threads ON|OFF>
  local dir="$1" threads="$2"
  # Configure only when needed (first run or a changed option); cmake re-runs itself when
  # a CMakeLists.txt changes.
  local want="THREADS=$threads SIMD=$SIMD"
  if [[ ! -f "$dir/CMakeCache.txt" || ! -f "$dir/.meshmatch-config" || "$(cat "$dir/.meshmatch-config")" != "$want" ]]; then
    emcmake cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release \
      -DMESHMATCH_WASM_THREADS="$threads" -DMESHMATCH_WASM_SIMD="$SIMD" >/dev/null
    echo "$want" > "$dir/.meshmatch-config"
  fi
  cmake --build "$dir" -j"$JOBS" --target meshmatch_engine meshmatch_engine_node
}

build build/wasm-st OFF
build build/wasm-mt ON

out=dist/meshmatch
mkdir -p "$out/st" "$out/mt"
# cp -p keeps timestamps; only copy what differs so repeated runs touch nothing.
put() { cmp -s "$1" "$2" 2>/dev/null || cp -p "$1" "$2"; }
put wasm/meshmatch.mjs "$out/meshmatch.mjs"
put wasm/worker.mjs "$out/worker.mjs"
put wasm/meshmatch.d.mts "$out/meshmatch.d.mts"
rm -f "$out/meshmatch.d.ts"  # (the name before 23 Dec: TypeScript read it as CommonJS)
for f in meshmatch_engine.mjs meshmatch_engine.wasm meshmatch_engine_node.cjs meshmatch_engine_node.wasm; do
  put "build/wasm-st/wasm/$f" "$out/st/$f"
  put "build/wasm-mt/wasm/$f" "$out/mt/$f"
done
shopt -s nullglob
workers=(build/wasm-mt/wasm/*.worker.js)
[[ ${#workers[@]} -gt 0 ]] || { echo "build_wasm.sh: the threaded build emitted no pthread worker script" >&2; exit 1; }
for f in "${workers[@]}"; do put "$f" "$out/mt/$(basename "$f")"; done
# Nothing stale from an older layout.
for f in "$out"/st/* "$out"/mt/*; do
  case "$(basename "$f")" in
    meshmatch_engine.mjs|meshmatch_engine.wasm|meshmatch_engine_node.cjs|meshmatch_engine_node.wasm) ;;
    *.worker.js) [[ "$f" == "$out"/mt/* && -f "build/wasm-mt/wasm/$(basename "$f")" ]] || rm -f "$f" ;;
    *) rm -f "$f" ;;
  esac
done
echo "build_wasm.sh: $out ready (st + mt, simd=$SIMD)"
