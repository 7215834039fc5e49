// WebAssembly benchmarks in Node, through the same JS library the app uses.
// One JSON object per line: {"bench":"sara","impl":"wasm","frames":N,"median_s":t}, ...
import { performance } from 'node:perf_hooks';
import * as jf from '../../web/src/lib/jointfit.js';
import { reproduceOnThreads } from '../../web/cli/node-worker.mjs';

const quick = process.argv.includes('--quick');
const out = (o) => process.stdout.write(JSON.stringify({ impl: 'wasm', ...o }) + '\n');
const median = async (n, f) => {
  const t = [];
  for (let i = 0; i < n; i++) { const t0 = performance.now(); await f(); t.push((performance.now() - t0) / 1000); }
  t.sort((a, b) => a - b);
  return t[Math.floor(t.length / 2)];
};

// Module load: a fresh import in a new worker would be fairer; here the first instantiation.
{
  const t0 = performance.now();
  await jf.loadModule();
  out({ bench: 'module-load', median_s: (performance.now() - t0) / 1000 });
}
const seg = { reference: [0, 1, 2, 3], moving: [4, 5, 6, 7], method: 'sara' };
for (const frames of quick ? [1000, 10000, 100000] : [1000, 10000, 100000, 1000000]) {
  const sim = await jf.simulate({ scenario: 'B', noise: 'combined', romDeg: 45, frames, seed: 42 });
  if (!sim.ok) throw new Error(sim.error.message);
  const trial = sim.value.trial;
  const repeats = frames >= 1000000 ? 3 : frames >= 100000 ? 5 : 21;
  const s = await median(repeats, async () => {
    const r = await jf.estimate(trial, seg);
    if (!r.ok || r.value.results[0].status !== 'ok') throw new Error('sara failed');
  });
  out({ bench: 'sara-analysis', frames, median_s: s, frames_per_s: frames / s });
}
// The same SARA on a trial kept in the module (openTrial): no copy of the marker data per
// estimate, as the page's worker runs it. (The trial goes in once as CSV text.)
if (jf.openTrial) {
  const frames = 100000;
  const sim = await jf.simulate({ scenario: 'B', noise: 'combined', romDeg: 45, frames, seed: 42 });
  const csv = await jf.convert(sim.value.trial, 'csv');
  const kept = await jf.openTrial(new TextEncoder().encode(csv.value), 'sim.csv');
  if (!kept.ok) throw new Error(kept.error.message);
  const t = kept.value.trial;
  const meta = { handle: t.handle, frames: t.frames, markers: t.markers, labels: t.labels, firstFrame: t.firstFrame };
  const s = await median(5, async () => {
    const r = await jf.estimate(meta, seg);
    if (!r.ok || r.value.results[0].status !== 'ok') throw new Error('sara failed');
  });
  await jf.releaseTrial(t.handle);
  out({ bench: 'sara-kept', frames, median_s: s, frames_per_s: frames / s });
}
{
  const sim = await jf.simulate({ scenario: 'B', noise: 'combined', romDeg: 45, frames: 10000, seed: 42 });
  const s = await median(3, () => jf.estimate(sim.value.trial, { ...seg, bootstrap: 200 }));
  out({ bench: 'bootstrap', method: 'sara', frames: 10000, resamples: 200, median_s: s });
}
{
  // The expected error of SARA on right_knee.c3d, as `jointfit estimate --accuracy 100` runs it.
  const { readFileSync } = await import('node:fs');
  const rec = await jf.readTrial(new Uint8Array(readFileSync('tests/data/c3d/right_knee.c3d')), 'right_knee.c3d');
  if (!rec.ok) throw new Error(rec.error.message);
  const knee = { reference: ['RTHI1', 'RTHI2', 'RTHI3'], moving: ['RLEG1', 'RLEG2', 'RLEG3'], method: 'sara' };
  for (const trials of [0, 100]) {
    let frames = 0;
    const s = await median(trials ? 3 : 11, async () => {
      const r = await jf.estimate(rec.value.trial, { ...knee, accuracy: trials });
      if (!r.ok || r.value.results[0].status !== 'ok') throw new Error('sara failed');
      frames = r.value.framesUsed;
    });
    out({ bench: 'accuracy', method: 'sara', frames, trials, median_s: s });
  }
}
{
  const trials = quick ? 10 : 100;
  const t0 = performance.now();
  await reproduceOnThreads({ trials, seed: 1 });
  out({ bench: 'reproduce', trials, threads: (await import('node:os')).cpus().length, median_s: (performance.now() - t0) / 1000 });
}
