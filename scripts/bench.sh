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
node -e '
  const rows = require("fs").readFileSync(process.argv[1], "utf8").split("\n").filter(Boolean).map(JSON.parse);
  const best = new Map();
  for (const r of rows) {
    const t = r.fastest_s ?? r.median_s, k = r.bench + "|" + r.impl;
    if (!best.has(k) || t < best.get(k).median_s) best.set(k, { ...r, median_s: t });
  }
  const statistic = "fastest of 5 rounds x 5, alternating";
  // The numpy reference must find the same axis: the angle between its direction and the core'"'"'s.
  const np = best.get("sara-numpy|numpy"), core = best.get("sara-core-paired|native");
  let agreeDeg = null;
  if (np && core) {
    const a = np.axis_ref[1], b = core.direction;
    const dot = Math.abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / Math.hypot(...a) / Math.hypot(...b);
    agreeDeg = Number((Math.acos(Math.min(1, dot)) * 180 / Math.PI).toPrecision(2));
    if (!(agreeDeg < 0.1)) console.error(`bench: numpy_sara.py found another axis (${agreeDeg} deg from the core'"'"'s)`);
  }
  for (const r of best.values()) { delete r.fastest_s; delete r.axis_ref; delete r.direction; console.log(JSON.stringify({ ...r, statistic })); }
  if (np) for (const impl of ["wasm-core", "native"])
    for (const b of ["sara-lean-paired", "sara-core-paired", "sara-analysis-paired"]) {
      const r = best.get(b + "|" + impl);
      if (r) console.log(JSON.stringify({ bench: "sara-vs-numpy", impl, frames: r.frames, median_s: r.median_s,
        of: b.replace("-paired", ""), numpy_s: np.median_s, numpy_over: Number((np.median_s / r.median_s).toFixed(2)), numpy_axis_deg: agreeDeg, statistic }));
    }
' "$paired" >> "$lines"
rm -f "$paired" "$xyz"
node tests/bench/wasm_bench.mjs $quick >> "$lines"
[ -f tests/bench/wasm_readers_bench.mjs ] && node tests/bench/wasm_readers_bench.mjs $quick >> "$lines" || true
# The page in headless Chromium (single file from file://): size, time to ready, the teaching grid.
bash scripts/build-app.sh >&2
node tests/bench/browser_app_bench.mjs $quick >> "$lines"
[ -f tests/bench/browser_grid_bench.mjs ] && node tests/bench/browser_grid_bench.mjs $quick >> "$lines" || true
if [ "$json" = 1 ]; then cat "$lines"; exit 0; fi
node scripts/bench-table.mjs "$lines"
