#!/usr/bin/env bash
# Installs what is missing on a Debian 12 machine (run as root, or with sudo available):
# the Debian packages of the toolchain and header-only libraries, Chromium for the browser
# tests, and the npm packages of package-lock.json. Idempotent: does nothing when all is there.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(cmake make g++ nodejs emscripten libeigen3-dev libspectra-dev liblbfgspp-dev libnanoflann-dev
  libtinygltf-dev nlohmann-json3-dev libtinyobjloader-dev catch2 chromium parallel)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if ! command -v npm >/dev/null; then
  echo "setup: npm is missing (Node.js 20 with npm is expected)" >&2
  exit 1
fi
# npm packages: three (page), playwright-core (browser tests; it drives /usr/bin/chromium,
# it never downloads a browser), typescript + @types/node (the type check of the npm package).
if [ ! -d node_modules/three ] || [ ! -d node_modules/playwright-core ] || [ ! -d node_modules/typescript ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then
  echo "setup: npm ci"
  npm ci --no-audit --no-fund --loglevel=error
fi
