#!/usr/bin/env bash
# npm run bench [-- --json] [-- --quick]: native and WebAssembly benchmarks, side by side in one
# run, with wasm/native ratios. --json prints one JSON object per measurement instead of a table.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh >&2
json=0; quick=""
for a in "$@"; do
  case "$a" in --json) json=1 ;; --quick) quick="--quick" ;; esac
done
lines=$(mktemp)
./build-native/jointfit_bench --json $quick >> "$lines"
[ -x build-native/jointfit_native_bench_readers ] && ./build-native/jointfit_native_bench_readers $quick >> "$lines" || true
# The core's SARA rows compiled to wasm ("wasm-core": the same C++ as the native rows, in Node).
cmake --build build-wasm --target jointfit_bench_wasm >&2 && node build-wasm/jointfit_bench_wasm.cjs --json --sara-only $quick >> "$lines"
# wasm/native of the whole SARA analysis, paired: the two runs above are minutes apart, and this
# VM's speed drifts by more than the ratio's target in that time. Here the native program and its
# wasm build take turns, five rounds, and each keeps its fastest (sara-analysis-paired).
paired=$(mktemp)
for round in 1 2 3 4 5; do
  ./build-native/jointfit_bench --json --analysis-only >> "$paired"
  node build-wasm/jointfit_bench_wasm.cjs --json --analysis-only >> "$paired"
done
node -e '
  const rows = require("fs").readFileSync(process.argv[1], "utf8").split("\n").filter(Boolean).map(JSON.parse);
  const best = new Map();
  for (const r of rows) if (!best.has(r.impl) || r.median_s < best.get(r.impl).median_s) best.set(r.impl, r);
  for (const r of best.values()) console.log(JSON.stringify({ ...r, statistic: "fastest of 5 rounds x 5, alternating" }));
' "$paired" >> "$lines"
rm -f "$paired"
node tests/bench/wasm_bench.mjs $quick >> "$lines"
[ -f tests/bench/wasm_readers_bench.mjs ] && node tests/bench/wasm_readers_bench.mjs $quick >> "$lines" || true
# The page in headless Chromium (single file from file://): size, time to ready, the teaching grid.
bash scripts/build-app.sh >&2
node tests/bench/browser_app_bench.mjs $quick >> "$lines"
[ -f tests/bench/browser_grid_bench.mjs ] && node tests/bench/browser_grid_bench.mjs $quick >> "$lines" || true
if [ "$json" = 1 ]; then cat "$lines"; exit 0; fi
node scripts/bench-table.mjs "$lines"
