// Teaching mode's experiment and live trial through the real worker protocol (the core worker in
// Node worker threads, as the page runs it in Web Workers): the grid split across a pool gives the
// CLI's CSV byte for byte, the split does not change a number, cancel stops it; the liveTrial
// request scores every axis method by Eq. 3.
import { describe, it, expect, afterAll } from 'vitest';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { CoreWorker } from '../../web/src/worker/client.js';
import { GridRunner, planChunks, defaultChunk } from '../../web/src/worker/grid-runner.js';
import { applyRigid } from '../../web/src/lib/design-frame.js';
import { AXIS_METHODS } from '../../web/src/lib/results.js';
import { reproductionCsv } from '../../web/src/lib/jointfit.js';
import { spawnNodeCoreWorker } from '../../web/cli/node-worker.mjs';
import * as jf from '../../web/src/lib/jointfit.js';

// Eq. 3 distances (mm) of lines already in the design frame: the identity local -> design map.
const IDENTITY = Float64Array.from([30, 105, 25, -25, 95, 30, 5, 120, -30, -5, 80, -25]);
const eq3 = async (lines) => Array.from((await jf.scoreInDesign(IDENTITY, IDENTITY, lines)).value.distances);

const TRIALS = 4, SEED = 7;
const cliCsv = (() => {
  let text;
  return () => {
    if (text) return text;
    const out = join(mkdtempSync(join(tmpdir(), 'jf-grid-')), 'cli.csv');
    const r = spawnSync('node', ['web/cli/jointfit.mjs', 'reproduce', '--trials', String(TRIALS), '--seed', String(SEED), '--out', out], { encoding: 'utf8' });
    expect(r.status, r.stderr).toBe(0);
    text = readFileSync(out, 'utf8');
    return text;
  };
})();

// A core worker whose messages to it (onPost) and from it (onReply) the test sees.
const watchedSpawn = (onPost, onReply = () => {}) => () => {
  const w = spawnNodeCoreWorker();
  const facade = {
    onmessage: null, onerror: null,
    postMessage: (msg, transfer) => { onPost(msg); w.postMessage(msg, transfer); },
    terminate: () => w.terminate(),
  };
  w.onmessage = (e) => { onReply(e.data); facade.onmessage?.(e); };
  w.onerror = (e) => facade.onerror?.(e);
  return facade;
};

const runners = [];
const runner = (o) => { const r = new GridRunner({ spawn: spawnNodeCoreWorker, ...o }); runners.push(r); return r; };
afterAll(() => { for (const r of runners) r.dispose(); });

describe('the grid on a pool of core workers', () => {
  it('cuts every cell into chunks covering its trials once, in cell order', () => {
    expect(defaultChunk(1000, 2)).toBe(250);
    expect(defaultChunk(1, 8)).toBe(1);
    const plan = planChunks(3, 10, 4);
    expect(plan.map((p) => [p.cell, p.begin, p.end])).toEqual([[0, 0, 4], [0, 4, 8], [0, 8, 10], [1, 0, 4], [1, 4, 8], [1, 8, 10], [2, 0, 4], [2, 4, 8], [2, 8, 10]]);
  });

  it('asks for the next chunk before the finished cell\'s summary has come back (no core idles on the round trip)', async () => {
    // One worker, one trial per chunk: after cell c's only chunk the runner posts summariseCell
    // for c and, without waiting for its reply, reproduceCell for c + 1.
    const log = [];
    const spawn = watchedSpawn((msg) => log.push(`post ${msg.type} ${msg.data.cell}`),
      (msg) => { if (msg.type !== 'progress') log.push(`reply ${msg.id}`); });
    const r = new GridRunner({ workers: 1, spawn });
    runners.push(r);
    const cells = [];
    const out = await r.run({ trials: 1, seed: SEED }, { onCell: (c) => cells.push(c) });
    expect(out.ok).toBe(true);
    expect(cells).toEqual([...Array(36).keys()]);
    const posts = log.filter((l) => l.startsWith('post'));
    expect(posts.slice(1, 5)).toEqual(['post reproduceCell 0', 'post summariseCell 0', 'post reproduceCell 1', 'post summariseCell 1']);
    // Between posting cell 0's summary and cell 1's chunk, no reply arrived.
    const a = log.indexOf('post summariseCell 0'), b = log.indexOf('post reproduceCell 1');
    expect(log.slice(a + 1, b)).toEqual([]);
  });

  it('gives the same CSV, byte for byte, as `jointfit reproduce` with the same seed and trials, each cell reported once', async () => {
    const cells = [], progress = [];
    const r = await runner({ workers: 2 }).run({ trials: TRIALS, seed: SEED }, {
      onCell: (c, rows) => cells.push([c, rows.length]),
      onProgress: (done, total) => progress.push([done, total]),
    });
    expect(r.ok).toBe(true);
    expect(r.value.length).toBe(36 * AXIS_METHODS.length);
    expect((await reproductionCsv(r.value)).value).toBe(cliCsv());
    expect(cells.length).toBe(36);
    expect(cells.every(([, n]) => n === AXIS_METHODS.length)).toBe(true);
    expect(cells.map(([c]) => c).sort((a, b) => a - b)).toEqual([...Array(36).keys()]);
    expect(progress.at(-1)).toEqual([36 * TRIALS, 36 * TRIALS]);
  });

  it('warms every worker once (two trials of one cell), and a run after the warm-up gives the CLI\'s CSV', async () => {
    const posts = [];
    const spawn = watchedSpawn((msg) => posts.push(msg.type));
    const g = runner({ workers: 2, spawn });
    const [a, b] = [g.warm(), g.warm()];
    expect(b).toBe(a);  // one warm-up, however often asked
    expect(await a).toEqual({ ok: true, value: 'warm' });
    expect(posts).toEqual(['warmGrid', 'warmGrid']);
    const r = await g.run({ trials: TRIALS, seed: SEED });
    expect(r.ok).toBe(true);
    expect((await reproductionCsv(r.value)).value).toBe(cliCsv());
    expect(posts.filter((t) => t === 'warmGrid').length).toBe(2);
    // Cancelling replaces the workers with cold ones: the next warm() warms those.
    g.cancel();
    g.stopWorkers();
    expect(await g.warm()).toEqual({ ok: true, value: 'warm' });
    expect(posts.filter((t) => t === 'warmGrid').length).toBe(4);
  });

  it('gives the same numbers on one worker with whole cells as on two with one-trial chunks', async () => {
    const one = await runner({ workers: 1 }).run({ trials: 3, seed: 11, chunk: 3 });
    const two = await runner({ workers: 2 }).run({ trials: 3, seed: 11, chunk: 1 });
    expect(one.ok && two.ok).toBe(true);
    expect((await reproductionCsv(two.value)).value).toBe((await reproductionCsv(one.value)).value);
  });

  it('stops at once on cancel(), reports "cancelled", and runs again afterwards', async () => {
    const g = runner({ workers: 2 });
    let cellsSeen = 0;
    const t0 = performance.now();
    const pending = g.run({ trials: 400, seed: 1 }, { onCell: () => cellsSeen++ });
    setTimeout(() => g.cancel(), 300);
    const r = await pending;
    expect(r).toEqual({ ok: false, error: { code: 'cancelled', message: 'cancelled' } });
    expect(performance.now() - t0).toBeLessThan(5000); // 400 trials × 36 cells would take minutes
    expect(cellsSeen).toBeLessThan(36);
    const again = await g.run({ trials: 2, seed: 5 });
    expect(again.ok).toBe(true);
    expect(again.value.every((row) => row.trials === 2)).toBe(true);
  });

  it('refuses a second run while one is going, and bad trial counts', async () => {
    const g = runner({ workers: 1 });
    const first = g.run({ trials: 1, seed: 1 });
    expect(await g.run({ trials: 1, seed: 1 })).toMatchObject({ ok: false, error: { code: 'busy' } });
    expect((await first).ok).toBe(true);
    expect(await g.run({ trials: 0, seed: 1 })).toMatchObject({ ok: false, error: { code: 'invalid-input' } });
  });
});

describe('the liveTrial request', () => {
  const core = new CoreWorker(spawnNodeCoreWorker);
  afterAll(() => core.dispose());
  const base = { scenario: 'A', noise: 'collective', romDeg: 5, frames: 200, noiseSdMm: 1, seed: 1 };

  it('returns every axis method with its Eq. 3 error and the markers in the design frame', async () => {
    const r = await core.call('liveTrial', { options: base });
    expect(r.ok).toBe(true);
    const v = r.value;
    expect(v.methods.map((m) => m.method)).toEqual(AXIS_METHODS);
    expect(v.markersDesign).toBeInstanceOf(Float32Array);
    expect(v.markersDesign.length).toBe(200 * 8 * 3);
    // Scenario A: the reference segment stands still at its design position (docs/methods.md §5).
    expect(Array.from(v.markersDesign.slice(0, 3), (x) => Math.round(x))).toEqual([30, 105, 25]);
    const byName = Object.fromEntries(v.methods.map((m) => [m.method, m]));
    // Scenario A: SARA reduces to ATT (paper §3).
    expect(byName.sara.eq3Mm).toBeCloseTo(byName.att.eq3Mm, 9);
    // The lecture's point: collective skin artefact at 5° — SARA a few mm, the algebraic and cylinder fits far off.
    expect(byName.sara.eq3Mm).toBeLessThan(5);
    expect(byName.algebraic.eq3Mm).toBeGreaterThan(5 * byName.sara.eq3Mm);
    expect(byName.cylinder.eq3Mm).toBeGreaterThan(5 * byName.sara.eq3Mm);
    const ok = v.methods.filter((m) => m.status === 'ok');
    const again = await eq3(ok.map((m) => m.axis));
    ok.forEach((m, i) => expect(again[i]).toBeCloseTo(m.eq3Mm, 9)); // identity fit: equal to round-off
  });

  it('finds the exact axis in every method without noise, with the joint moving in space (scenario B)', async () => {
    const r = await core.call('liveTrial', { options: { ...base, scenario: 'B', noise: 'combined', noiseSdMm: 0, romDeg: 45 } });
    expect(r.ok).toBe(true);
    for (const m of r.value.methods) {
      expect(m.status, m.method).toBe('ok');
      expect(m.eq3Mm, m.method).toBeLessThan(1e-6);
    }
  });

  it('takes the open choices and measures the bias: in A the mean SARA axis lies toward the noisy shank', async () => {
    const o = { ...base, noise: 'independent', layout: 'angled', angleLaw: 'symmetric', fitStart: 'sara', planeOffsetMm: 80, biasTrials: 12 };
    const r = await core.call('liveTrial', { options: o });
    expect(r.ok).toBe(true);
    const b = r.value.bias;
    expect(b.trials).toBe(12);
    expect(b.crossings.length + b.failed).toBe(12);
    expect(b.towardMoving).toEqual([1, 0]);  // angled: the shank's cluster on +x
    // 5°, 1 mm independent noise: about 3 cm toward the shank (native --bias: 3.13 cm, SD 0.30 at N = 50), none toward the thigh.
    expect(b.towardMovingMm).toBeGreaterThan(20);
    expect(b.towardMovingMm).toBeLessThan(45);
    expect(Math.abs(b.towardReferenceMm)).toBeLessThan(5);
    expect(b.towardMovingMm).toBeGreaterThan(4 * b.towardMovingSdMm / Math.sqrt(b.crossings.length));
    // The planes reach the scoring: the same axes scored at ±80 mm are never closer than at ±10 mm.
    const near = await core.call('liveTrial', { options: { ...o, planeOffsetMm: 10, biasTrials: 0 } });
    expect(near.value.bias).toBeNull();
    for (let i = 0; i < near.value.methods.length; i++)
      if (Number.isFinite(near.value.methods[i].eq3Mm)) expect(r.value.methods[i].eq3Mm).toBeGreaterThanOrEqual(near.value.methods[i].eq3Mm - 1e-9);
    expect(await core.call('liveTrial', { options: { ...base, layout: 'sideways' } })).toMatchObject({ ok: false, error: { code: 'invalid-input' } });
    expect(await core.call('liveTrial', { options: { ...base, planeOffsetMm: 0 } })).toMatchObject({ ok: false, error: { code: 'invalid-input' } });
    // The core refuses an unknown name too (no silent default): the binding's strict parser.
    expect(await jf.simulate({ ...base, angleLaw: 'onesided' })).toMatchObject({ ok: false, error: { code: 'invalid-input' } });
  });

  it('answers bad options with invalid-input, not NaN', async () => {
    expect(await core.call('liveTrial', { options: { ...base, romDeg: -3 } })).toMatchObject({ ok: false, error: { code: 'invalid-input' } });
    expect(await core.call('liveTrial', { options: { ...base, noise: 'pink' } })).toMatchObject({ ok: false, error: { code: 'invalid-input' } });
    expect(await core.call('liveTrial', { options: { ...base, frames: 2.5 } })).toMatchObject({ ok: false, error: { code: 'invalid-input' } });
  });
});

describe('Eq. 3 and the rigid map (scoreInDesign, the grid\'s own scoring)', () => {
  it('scores a parallel axis 3 mm off as 3 mm, a tilted one by its plane crossings, a perpendicular one as a failure', async () => {
    const [a, b, c] = await eq3([{ point: [3, 0, 50], direction: [0, 0, -2] }, { point: [0, 0, 0], direction: [0.1, 0, 1] },
      { point: [0, 0, 0], direction: [1, 0, 0] }]);
    expect(a).toBeCloseTo(3, 12);
    // Through the origin, tilted by atan(0.1): crossings 1 mm from the axis at z = ±10.
    expect(b).toBeCloseTo(1, 12);
    expect(c).toBe(Infinity);
  });

  it('recovers a known rotation and translation', async () => {
    const c = Math.cos(0.7), s = Math.sin(0.7);
    const T = { R: [c, -s, 0, s, c, 0, 0, 0, 1], t: [10, -4, 3] };
    const from = [30, 105, 25, -25, 95, 30, 5, 120, -30, -5, 80, -25];
    const to = [];
    for (let i = 0; i < 4; i++) to.push(...applyRigid(T, from.slice(3 * i, 3 * i + 3)));
    const fit = (await jf.scoreInDesign(Float64Array.from(from), Float64Array.from(to), [])).value;
    fit.R.forEach((x, i) => expect(x).toBeCloseTo(T.R[i], 10));
    fit.t.forEach((x, i) => expect(x).toBeCloseTo(T.t[i], 8));
  });
});
