#!/usr/bin/env bash
# npm start: sets up, builds the core and the app, writes dist/jointfit.html (one self-contained
# file for offline use from file://: open it by double-click), and serves dist/app on
# http://127.0.0.1:5173/ (PORT=... to change). For development with live reload: npx vite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
bash scripts/build-app.sh
echo "serving the app on http://127.0.0.1:${PORT:-5173}/ (Ctrl-C to stop); offline copy: dist/jointfit.html"
exec npx vite preview --host 127.0.0.1 --port "${PORT:-5173}" --strictPort
