#!/usr/bin/env bash
# Installs the native build into a temporary prefix and builds a project outside the tree
# against it with find_package(meshmatch) (tests/install/consumer), then runs it.
# usage: tests/install/run.sh BUILD_DIR   (ctest runs it as install.find_package)
set -euo pipefail
build=${1:?usage: run.sh BUILD_DIR}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
test -f "$tmp/prefix/include/meshmatch/matcher/matcher.h"
test -f "$tmp/prefix/lib/cmake/meshmatch/meshmatchConfig.cmake"
# Nothing in the installed headers may reach a private (src/) header.
if grep -rn '#include "' "$tmp/prefix/include/meshmatch"; then echo "quoted include in an installed header"; exit 1; fi
cmake -S "$here/consumer" -B "$tmp/build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$tmp/prefix" >/dev/null
cmake --build "$tmp/build" -j2 >/dev/null
"$tmp/build/consumer"
