// The worker protocol: requests and progress through CoreWorker, errors as results, a dead
// worker replaced, transferred buffers — with the real worker module in a Node worker thread.
import { describe, it, expect, afterAll } from 'vitest';
import { readFileSync } from 'node:fs';
import { CoreWorker } from '../../web/src/worker/client.js';
import { spawnNodeCoreWorker } from '../../web/cli/node-worker.mjs';
import * as jf from '../../web/src/lib/jointfit.js';
import { bundledFile } from './support/data.js';

const KNEE = bundledFile('c3d/right_knee.c3d');
const core = new CoreWorker(spawnNodeCoreWorker);
afterAll(() => core.dispose());

describe('the core worker', () => {
  it('reads a file sent as a transferred buffer and estimates with progress over every method', async () => {
    const bytes = new Uint8Array(readFileSync(KNEE));
    const buffer = bytes.slice().buffer;
    const rec = await core.call('readTrial', { bytes: buffer, fileName: 'right_knee.c3d' }, { transfer: true });
    expect(rec.ok).toBe(true);
    expect(buffer.byteLength).toBe(0); // transferred, not copied
    expect(rec.value.trial.xyz).toBeInstanceOf(Float64Array);
    const progress = [];
    const request = { reference: ['RTHI1', 'RTHI2', 'RTHI3'], moving: ['RLEG1', 'RLEG2', 'RLEG3'], method: 'all', perFrame: true };
    const r = await core.call('estimate', { trial: rec.value.trial, request }, { onProgress: (d, t, s) => progress.push([d, t, s]) });
    expect(r.ok).toBe(true);
    expect(progress.map((p) => p[2])).toEqual(jf.ALL_METHODS);
    expect(r.value.results.map((x) => x.method)).toEqual(jf.ALL_METHODS);
    expect(r.value.poses.reference.transforms).toBeInstanceOf(Float64Array);
    // Same answer as one call in this thread with every method.
    const direct = await jf.estimate((await jf.readTrial(bytes, 'right_knee.c3d')).value.trial, { ...request, perFrame: false });
    for (let i = 0; i < direct.value.results.length; i++) {
      const a = direct.value.results[i], b = r.value.results[i];
      expect(b.status).toBe(a.status);
      if (a.axis) for (let k = 0; k < 3; k++) expect(b.axis.lab.direction[k]).toBeCloseTo(a.axis.lab.direction[k], 12);
      if (a.centre) for (let k = 0; k < 3; k++) expect(b.centre.lab[k]).toBeCloseTo(a.centre.lab[k], 9);
    }
  });

  it('answers bad input with the reader\'s error, and an unknown request with invalid-input', async () => {
    const bad = await core.call('readTrial', { bytes: new Uint8Array([0x02, 0x50, 1, 2, 3]).buffer, fileName: 'broken.c3d' });
    expect(bad.ok).toBe(false);
    expect(bad.error.code).not.toBe('internal');
    expect(bad.error.message.length).toBeGreaterThan(10);
    const unknown = await core.call('launchRockets', {});
    expect(unknown).toEqual({ ok: false, error: { code: 'invalid-input', message: 'unknown worker request "launchRockets"' } });
    // The worker is still usable afterwards.
    expect((await core.call('ping')).ok).toBe(true);
  });

  it('cancel() resolves pending calls as cancelled and the next call gets a fresh worker', async () => {
    const w = new CoreWorker(spawnNodeCoreWorker);
    const slow = w.call('reproduceCell', { options: { trials: 400, seed: 3 }, cell: 0, begin: 0, end: 400 });
    setTimeout(() => w.cancel(), 50);
    expect(await slow).toEqual({ ok: false, error: { code: 'cancelled', message: 'cancelled' } });
    const again = await w.call('reproduceCell', { options: { trials: 2, seed: 3 }, cell: 0, begin: 0, end: 2 });
    expect(again.ok).toBe(true);
    const here = await jf.reproduceCell({ trials: 2, seed: 3 }, 0, 0, 2);
    expect(Array.from(again.value)).toEqual(Array.from(here.value));
    w.dispose();
  });
});
