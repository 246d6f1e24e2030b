#!/usr/bin/env bash
# The main job: install what is missing, build, and serve the page on
# http://127.0.0.1:${PORT:-8080}/ (with the COOP/COEP headers that the threaded build needs).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
exec node scripts/serve.mjs "${PORT:-8080}"
