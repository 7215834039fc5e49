// The paired rounds' summary (scripts/bench.sh): from the JSON lines of the alternating rounds
// (native, wasm and numpy taking turns), each bench's fastest as one row (per implementation,
// and per stage for the grid's), then sara-vs-numpy:
// each of the core's SARA rows (the lean loop, poses + solve, the whole analysis) as a ratio to
// numpy's SARA on the same 100 k frames, with the angle between numpy's axis and the core's (the
// ratio compares the same result only when they agree).
//   node scripts/bench-paired.mjs ROUNDS.jsonl [STATISTIC]   (prints JSON lines)
import { readFileSync } from 'node:fs';

const rows = readFileSync(process.argv[2], 'utf8').split('\n').filter(Boolean).map((l) => JSON.parse(l));
const statistic = process.argv[3] ?? 'fastest of 5 rounds x 5, alternating';
const key = (bench, impl, of = '') => `${bench}|${of}|${impl}`;
const best = new Map();
for (const r of rows) {
  const t = r.fastest_s ?? r.median_s, k = key(r.bench, r.impl, r.of);
  if (!best.has(k) || t < best.get(k).median_s) best.set(k, { ...r, median_s: t });
}
const np = best.get(key('sara-numpy', 'numpy')), core = best.get(key('sara-core-paired', 'native'));
let agreeDeg = null;
if (np && core) {
  const a = np.axis_ref[1], b = core.direction;
  const dot = Math.abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / Math.hypot(...a) / Math.hypot(...b);
  agreeDeg = Number(((Math.acos(Math.min(1, dot)) * 180) / Math.PI).toPrecision(2));
  if (!(agreeDeg < 0.1)) console.error(`bench: numpy_sara.py found another axis (${agreeDeg} deg from the core's)`);
}
for (const r of best.values()) {
  const { fastest_s, axis_ref, direction, ...row } = r;
  console.log(JSON.stringify({ ...row, statistic }));
}
if (np)
  for (const impl of ['wasm-core', 'native'])
    for (const b of ['sara-lean-paired', 'sara-core-paired', 'sara-analysis-paired']) {
      const r = best.get(key(b, impl));
      if (r)
        console.log(JSON.stringify({ bench: 'sara-vs-numpy', impl, frames: r.frames, median_s: r.median_s, of: b.replace('-paired', ''),
          numpy_s: np.median_s, numpy_over: Number((np.median_s / r.median_s).toFixed(2)), numpy_axis_deg: agreeDeg, statistic }));
    }
