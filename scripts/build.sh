#!/usr/bin/env bash
# Builds the native core, tests and tools (build-native/) and the WebAssembly module
# (build-wasm/, copied to web/src/wasm/jointfit.mjs). Incremental: fast when nothing changed.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${JOBS:-2}"
source scripts/ccache.sh
if [ ! -f build-native/build.ninja ]; then
  cmake -S . -B build-native -G Ninja -DCMAKE_BUILD_TYPE=Release "${LAUNCHER[@]}" >/dev/null
fi
cmake --build build-native -j "$JOBS"
if [ "${JOINTFIT_SKIP_WASM:-0}" != 1 ]; then
  if [ ! -f build-wasm/build.ninja ]; then
    emcmake cmake -S . -B build-wasm -G Ninja -DCMAKE_BUILD_TYPE=Release "${LAUNCHER[@]}" >/dev/null
  fi
  cmake --build build-wasm -j "$JOBS"
fi
# The core's registries for JavaScript (web/src/generated/: the methods, the error codes, limits,
# enums, the option schema and its TypeScript unions; committed, so that vite and the tests work
# from a checkout). Rewritten only when they changed.
mkdir -p web/src/generated
for what in methods.json error-codes.json limits.json enums.json schema.json options.d.ts; do
  build-native/jointfit_native_registry_json "${what%%.*}" > "build-native/$what"
  cmp -s "build-native/$what" "web/src/generated/$what" || cp "build-native/$what" "web/src/generated/$what"
done
