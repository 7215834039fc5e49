// Prints the benchmark JSON lines as a table, with wasm/native ratios for matching benches.
import { readFileSync } from 'node:fs';
const rows = readFileSync(process.argv[2], 'utf8').split('\n').filter((l) => l.startsWith('{')).map((l) => JSON.parse(l));
const key = (r) => [r.bench, r.of ?? '', r.method ?? '', r.frames ?? '', r.bytes ?? '', r.trials ?? '', r.resamples ?? ''].join('|');
const byKey = new Map();
for (const r of rows) byKey.set(key(r) + '|' + r.impl, r);
const fmtS = (s) => (s < 1e-3 ? `${(s * 1e6).toFixed(0)} us` : s < 1 ? `${(s * 1e3).toFixed(2)} ms` : `${s.toFixed(2)} s`);
console.log(`${'bench'.padEnd(44)}impl      median        extra                         wasm/native`);
for (const r of rows) {
  const label = [r.bench, r.method, r.frames && `${r.frames} frames`, r.bytes && `${(r.bytes / 1e6).toFixed(0)} MB`,
    r.trials && `N=${r.trials}`, r.resamples && `x${r.resamples}`].filter(Boolean).join(' ');
  // The grid's budget: issue 14's N = 1000 target, 36 000 trials in 20 s on 2 workers.
  const extra = r.numpy_over ? `${r.of}: ${r.numpy_over}x numpy` : r.bench === 'grid-trial' ? `${r.us_per_trial} us/trial (budget 1111)` :
    r.us_per_trial ? `${r.of}: ${r.us_per_trial} us/trial` : r.frames_per_s ? `${(r.frames_per_s / 1e6).toFixed(2)} M frames/s` : r.mb_per_s ? `${r.mb_per_s.toFixed(0)} MB/s` : r.status ?? '';
  let ratio = '';
  if (r.impl === 'wasm' || r.impl === 'wasm-core') {
    const n = byKey.get(key(r) + '|native');
    if (n) ratio = `${(r.median_s / n.median_s).toFixed(2)}x`;
  }
  console.log(`${label.padEnd(44)}${r.impl.padEnd(10)}${(r.median_s === 0 && r.bytes ? '–' : fmtS(r.median_s)).padEnd(14)}${String(extra).padEnd(30)}${ratio}`);
}
