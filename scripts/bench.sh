#!/usr/bin/env bash
# npm run bench [-- --json] [-- --quick]: native and WebAssembly benchmarks, side by side in one
# run, with wasm/native ratios. --json prints one JSON object per measurement instead of a table;
# without it the table is also written into docs/benchmarks.md and README.md.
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
# Issue 14's first target is a ratio to numpy: SARA's poses and solve in numpy (tests/bench/
# numpy_sara.py, Debian's python3-numpy) take their turn in the same rounds, on the same 100 k
# frames (sara-core-paired is the core's poses and solve, sara-lean-paired the plain loop of QCP
# poses and the 6x6 update; sara-vs-numpy gives each one's ratio to numpy).
paired=$(mktemp)
xyz=$(mktemp)
numpy=""
if bash scripts/setup.sh python3-numpy && /usr/bin/python3 -c 'import numpy' 2>/dev/null; then
  numpy=$(./build-native/jointfit_bench --write-xyz "$xyz")
else
  echo "bench: no numpy (apt-get install python3-numpy): the sara-vs-numpy rows are skipped" >&2
fi
for round in 1 2 3 4 5; do
  ./build-native/jointfit_bench --json --analysis-only >> "$paired"
  node build-wasm/jointfit_bench_wasm.cjs --json --analysis-only >> "$paired"
  if [ -n "$numpy" ]; then
    node -e 'const m = JSON.parse(process.argv[1]); console.log([m.frames, m.markers, m.reference, m.moving].join(" "))' "$numpy" |
      { read -r f m r v; /usr/bin/python3 tests/bench/numpy_sara.py "$xyz" "$f" "$m" "$r" "$v" 5 >> "$paired"; }
  fi
done
node scripts/bench-paired.mjs "$paired" >> "$lines"
rm -f "$paired" "$xyz"
# One trial of the paper's grid by stage, on one thread (wasm/tools/native_grid_profile.cpp),
# native and wasm taking turns, three rounds, each stage's fastest: where the grid's time goes,
# beside the per-trial budget of issue 14's N = 1000 target (grid-trial).
grid=$(mktemp)
cmake --build build-native --target jointfit_native_grid_profile >&2
cmake --build build-wasm --target jointfit_grid_profile >&2
for round in 1 2 3; do
  ./build-native/jointfit_native_grid_profile --trials 10 --json >> "$grid"
  node build-wasm/jointfit_grid_profile.cjs --trials 10 --json >> "$grid"
done
node scripts/bench-paired.mjs "$grid" "fastest of 3 rounds, alternating, one thread" >> "$lines"
rm -f "$grid"
node tests/bench/wasm_bench.mjs $quick >> "$lines"
[ -f tests/bench/wasm_readers_bench.mjs ] && node tests/bench/wasm_readers_bench.mjs $quick >> "$lines" || true
# The page in headless Chromium (single file from file://): size, time to ready, the teaching grid.
bash scripts/build-app.sh >&2
node tests/bench/browser_app_bench.mjs $quick >> "$lines"
[ -f tests/bench/browser_grid_bench.mjs ] && node tests/bench/browser_grid_bench.mjs $quick >> "$lines" || true
if [ "$json" = 1 ]; then cat "$lines"; exit 0; fi
# The table, also written as markdown between the <!-- bench:begin --> and <!-- bench:end -->
# markers of docs/benchmarks.md (every row) and README.md (the headline rows).
node scripts/bench-table.mjs "$lines" --write docs/benchmarks.md --write-headline README.md \
  --note "\`npm run bench${quick:+ -- --quick}\`, $(date -u +%Y-%m-%d)."
