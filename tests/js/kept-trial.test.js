// The trial kept in the module (openTrial / releaseTrial): decoded once, referred to by a handle,
// every estimate on it the same as on the trial sent whole; "all methods" in one core call with
// progress per method from inside it; released when the worker's next file replaces it.
import { describe, it, expect } from 'vitest';
import { readFileSync } from 'node:fs';
import * as jf from '../../web/src/lib/jointfit.js';
import { handle } from '../../web/src/worker/handlers.js';
import { buffersOf } from '../../web/src/worker/transfer.js';
import { bundledFile } from './support/data.js';

const KNEE = bundledFile('c3d/right_knee.c3d');
const SEG = { reference: ['RTHI1', 'RTHI2', 'RTHI3'], moving: ['RLEG1', 'RLEG2', 'RLEG3'] };
const bytes = () => new Uint8Array(readFileSync(KNEE));
// What the page sends for a kept trial: no marker data.
const meta = (t) => ({ handle: t.handle, frames: t.frames, markers: t.markers, labels: t.labels, firstFrame: t.firstFrame });

async function runAll(gen) {
  const progress = [];
  let step;
  while (!(step = await gen.next()).done) progress.push(step.value.progress);
  return { outcome: step.value, progress };
}

describe('a trial kept in the module', () => {
  it('gives every method the same answer as the trial sent whole, with progress per method from one call', async () => {
    const whole = await jf.readTrial(bytes(), 'right_knee.c3d');
    const kept = await jf.openTrial(bytes(), 'right_knee.c3d');
    expect(whole.ok && kept.ok).toBe(true);
    expect(Number.isInteger(kept.value.handle)).toBe(true);
    expect(kept.value.trial.frames).toBe(whole.value.trial.frames);
    expect(kept.value.gaps).toEqual(whole.value.gaps);
    const calls = [];
    const request = { ...SEG, method: 'all', frames: undefined, bootstrap: 20, perFrame: true };
    const a = await jf.estimate(whole.value.trial, request);
    const b = await jf.estimate(meta(kept.value.trial), request, (done, total, stage) => calls.push([done, total, stage]));
    expect(a.ok && b.ok).toBe(true);
    expect(b.value.results.map((r) => r.method)).toEqual(jf.SURVEY_METHODS);
    // Same numbers, bit for bit: the same core code on the same data.
    expect(JSON.stringify(b.value.results)).toBe(JSON.stringify(a.value.results));
    expect(Array.from(b.value.poses.reference.transforms)).toEqual(Array.from(a.value.poses.reference.transforms));
    // One progress call per method, in order, before it runs.
    expect(calls).toEqual(jf.SURVEY_METHODS.map((m, i) => [i, jf.SURVEY_METHODS.length, m]));
    expect((await jf.releaseTrial(kept.value.handle)).value).toBe(true);
  });

  it('reports the expected error as a second step of each method that gave an answer', async () => {
    const kept = await jf.openTrial(bytes(), 'right_knee.c3d');
    const calls = [];
    const r = await jf.estimate(meta(kept.value.trial), { ...SEG, method: ['sara', 'score'], accuracy: 5 }, (...c) => calls.push(c));
    expect(r.ok).toBe(true);
    const okMethods = r.value.results.filter((x) => x.status === 'ok').map((x) => x.method);
    expect(okMethods).toContain('sara');
    expect(r.value.results.find((x) => x.method === 'sara').accuracy.trials).toBe(5);
    const expected = [];
    ['sara', 'score'].forEach((m, i) => {
      expected.push([2 * i, 4, m]);
      if (okMethods.includes(m)) expected.push([2 * i + 1, 4, `${m}: expected error (5 simulated trials)`]);
    });
    expect(calls).toEqual(expected);
    await jf.releaseTrial(kept.value.handle);
  });

  it('suggests segments and converts from the handle as from the whole trial', async () => {
    const whole = await jf.readTrial(bytes(), 'right_knee.c3d');
    const kept = await jf.openTrial(bytes(), 'right_knee.c3d');
    const s1 = await jf.detectSegments(whole.value.trial), s2 = await jf.detectSegments(meta(kept.value.trial));
    expect(s2.ok).toBe(true);
    expect(s2.value.referenceLabels).toEqual(s1.value.referenceLabels);
    expect(s2.value.movingLabels).toEqual(s1.value.movingLabels);
    const c1 = await jf.convert(whole.value.trial, 'trc'), c2 = await jf.convert(meta(kept.value.trial), 'trc');
    expect(c2.ok).toBe(true);
    expect(c2.value).toBe(c1.value);
    await jf.releaseTrial(kept.value.handle);
  });

  it('is gone after releaseTrial: a specific error, and the memory is given back', async () => {
    const M = await jf.loadModule();
    const before = M.memoryInUse();
    const kept = await jf.openTrial(bytes(), 'right_knee.c3d');
    expect(M.memoryInUse()).toBeGreaterThan(before + 8 * 3 * kept.value.trial.frames * kept.value.trial.markers);
    expect((await jf.releaseTrial(kept.value.handle)).value).toBe(true);
    expect(M.memoryInUse()).toBeLessThan(before + 64 * 1024);
    expect((await jf.releaseTrial(kept.value.handle)).value).toBe(false);
    const r = await jf.estimate(meta(kept.value.trial), { ...SEG, method: 'sara' });
    expect(r.ok).toBe(false);
    expect(r.error.code).toBe('no-trial');
    expect(r.error.message).toMatch(/not open/);
  });

  it('hands over its marker data as a view of the kept trial: no copy, the same values bit for bit, valid after the memory grows, gone after release', async () => {
    const M = await jf.loadModule();
    const whole = await jf.readTrial(bytes(), 'right_knee.c3d');
    const kept = await jf.openTrial(bytes(), 'right_knee.c3d');
    const t = kept.value.trial, want = whole.value.trial.xyz;
    expect(t.xyz).toBeInstanceOf(Float64Array);
    expect(t.xyz.buffer).toBe(M.HEAPF64.buffer);  // on the module's memory, not a copy
    expect(t.xyz.length).toBe(want.length);
    const same = (a, b) => a.every((v, i) => Object.is(v, b[i]));
    expect(same(t.xyz, want)).toBe(true);
    expect(Object.keys(t)).not.toContain('xyz');  // postMessage does not try to clone the module's memory
    // Grow the memory (another trial kept: about 4 MB more than the heap has now), then read again.
    const heapBefore = M.HEAPF64.buffer.byteLength;
    const big = await jf.simulate({ frames: Math.min(1000000, Math.ceil((heapBefore + 4e6) / (8 * 3 * 8))), noiseSdMm: 0.5 });
    expect(big.ok).toBe(true);
    expect(M.HEAPF64.buffer.byteLength).toBeGreaterThan(heapBefore);
    expect(t.xyz.buffer).toBe(M.HEAPF64.buffer);
    expect(same(t.xyz, want)).toBe(true);
    await jf.releaseTrial(kept.value.handle);
    expect(() => t.xyz).toThrow(/released/);
  });

  it('gives the page a float32 copy to draw with from the worker, and nothing else of the kept data', async () => {
    const whole = await jf.readTrial(bytes(), 'right_knee.c3d');
    const opened = await runAll(handle('openTrial', { bytes: bytes().buffer, fileName: 'right_knee.c3d' }));
    expect(opened.outcome.ok).toBe(true);
    const t = opened.outcome.value.trial;
    expect(t.xyz).toBeInstanceOf(Float32Array);
    expect(Array.from(t.xyz)).toEqual(Array.from(Float32Array.from(whole.value.trial.xyz)));
    expect({ frames: t.frames, markers: t.markers, labels: t.labels, firstFrame: t.firstFrame, rateHz: t.rateHz })
      .toEqual({ frames: whole.value.trial.frames, markers: whole.value.trial.markers, labels: whole.value.trial.labels,
        firstFrame: whole.value.trial.firstFrame, rateHz: whole.value.trial.rateHz });
    expect(Number.isInteger(t.handle)).toBe(true);
    // What the worker posts: the copy's buffer only (transferred), never the module's memory.
    const M = await jf.loadModule();
    expect([...buffersOf(opened.outcome.value)]).toEqual([t.xyz.buffer]);
    expect(t.xyz.buffer).not.toBe(M.HEAPF64.buffer);
  });

  it('reads a file pulled from a source a few MB at a time, as from its bytes; a source that fails gives io, naming where', async () => {
    // right_knee.c3d fits one 4 MB window; a CSV of a simulated trial (about 30 MB) takes several.
    const sim = await jf.simulate({ frames: 160000, noiseSdMm: 0.5, seed: 5 });
    const big = new TextEncoder().encode((await jf.convert(sim.value.trial, 'csv')).value);
    for (const [name, data] of [['right_knee.c3d', bytes()], ['big.csv', big]]) {
      const pieces = [];
      const source = { size: data.length, read: (o, n) => { pieces.push(n); return data.subarray(o, o + n); } };
      const a = await jf.readTrial(data, name), b = await jf.readTrial(source, name);
      expect(a.ok && b.ok, name).toBe(true);
      expect(b.value.trial.frames).toBe(a.value.trial.frames);
      expect(b.value.trial.xyz.every((v, i) => Object.is(v, a.value.trial.xyz[i])), name).toBe(true);
      expect(b.value.gaps).toEqual(a.value.gaps);
      expect(Math.max(...pieces)).toBeLessThanOrEqual(4 << 20);
      if (data.length > 8 << 20) expect(pieces.length, name).toBeGreaterThan(2);
    }
    // A read that throws half way, and one that gives too few bytes: 'io', with the offset and the cause.
    const half = big.length >> 1;
    const throwing = { size: big.length, read: (o, n) => { if (o + n > half) throw new Error('NotReadableError: the file changed'); return big.subarray(o, o + n); } };
    const r1 = await jf.openTrial(throwing, 'big.csv');
    expect(r1.ok).toBe(false);
    expect(r1.error.code).toBe('io');
    expect(r1.error.message).toMatch(/^could not read big\.csv at byte \d+ .*: NotReadableError: the file changed$/);
    const short = { size: big.length, read: (o, n) => big.subarray(o, o + Math.min(n, 1000)) };
    const r2 = await jf.readTrial(short, 'big.csv');
    expect(r2.error.code).toBe('io');
    expect(r2.error.message).toMatch(/^could not read big\.csv at byte (\d+) .*: the source gave 1000 bytes for \d+ at \1$/);
    expect((await jf.readTrial({ size: 0, read: () => new Uint8Array(0) }, 'none.c3d')).error.code).toBe('empty');
    // The module is still usable.
    expect((await jf.readTrial(bytes(), 'right_knee.c3d')).ok).toBe(true);
  });

  it('warms the core on a trial of its own: the kept trial stays open and the memory is given back', async () => {
    const opened = await runAll(handle('openTrial', { bytes: bytes().buffer, fileName: 'right_knee.c3d' }));
    expect(opened.outcome.ok).toBe(true);
    const M = await jf.loadModule();
    const before = M.memoryInUse();
    const w = await runAll(handle('warmUp', {}));
    expect(w.outcome).toEqual({ ok: true, value: 'warm' });
    expect(M.memoryInUse()).toBeLessThan(before + 256 * 1024);
    const r = await runAll(handle('estimate', { trial: meta(opened.outcome.value.trial), request: { ...SEG, method: 'sara' } }));
    expect(r.outcome.ok, r.outcome.error?.message).toBe(true);
  });

  it('is replaced in the worker by the next file, and estimates there post progress from inside one call', async () => {
    const first = await runAll(handle('openTrial', { bytes: bytes().buffer, fileName: 'right_knee.c3d' }));
    const second = await runAll(handle('openTrial', { bytes: bytes().buffer, fileName: 'right_knee.c3d' }));
    expect(first.outcome.ok && second.outcome.ok).toBe(true);
    const posted = [];
    const onFirst = handle('estimate', { trial: meta(first.outcome.value.trial), request: { ...SEG, method: 'sara' } }, (p) => posted.push(p));
    const gone = await runAll(onFirst);
    expect(gone.outcome.error.code).toBe('no-trial');  // released when the second file came
    const onSecond = await runAll(handle('estimate', { trial: meta(second.outcome.value.trial), request: { ...SEG, method: 'axes' } },
      (p) => posted.push(p)));
    expect(onSecond.outcome.ok).toBe(true);
    expect(onSecond.outcome.value.results.length).toBe(jf.AXIS_METHODS.length);
    expect(onSecond.progress).toEqual([]);  // nothing yielded: progress came through the callback
    expect(posted).toEqual(jf.AXIS_METHODS.map((m, i) => ({ done: i, total: jf.AXIS_METHODS.length, stage: m })));
    // A file that cannot be read does not release the trial already loaded.
    const broken = await runAll(handle('openTrial', { bytes: new Uint8Array([0x02, 0x50, 1, 2, 3, 4, 5]).buffer, fileName: 'broken.c3d' }));
    expect(broken.outcome.ok).toBe(false);
    const still = await runAll(handle('estimate', { trial: meta(second.outcome.value.trial), request: { ...SEG, method: 'sara' } }));
    expect(still.outcome.ok, still.outcome.error?.message).toBe(true);
  });
});
