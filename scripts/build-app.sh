#!/usr/bin/env bash
# Builds the page twice from web/: dist/app/ (served by `npm start`) and dist/jointfit.html (one
# self-contained file, wasm and worker inlined, for file:// on machines without a server).
set -euo pipefail
cd "$(dirname "$0")/.."
npx vite build --logLevel warn
SINGLE=1 npx vite build --logLevel warn
cp dist/single/index.html dist/jointfit.html
echo "wrote dist/jointfit.html ($(du -k dist/jointfit.html | cut -f1) KB) and dist/app/"
