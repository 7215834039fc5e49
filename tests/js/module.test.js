// The JS library over the real module: every error path returns the error object, results are
// plain copies, and memory does not grow over repeated calls.
import { describe, it, expect, beforeAll } from 'vitest';
import * as jf from '../../web/src/lib/jointfit.js';

let M, sim;
beforeAll(async () => {
  M = await jf.loadModule();
  sim = (await jf.simulate({ romDeg: 45, noise: 'independent', seed: 5 })).value;
});
const seg = () => ({ reference: ['R1', 'R2', 'R3', 'R4'], moving: ['M1', 'M2', 'M3', 'M4'] });

describe('estimate', () => {
  it('finds the virtual joint axis (z through the origin) with SARA', async () => {
    const r = await jf.estimate(sim.trial, { ...seg(), method: 'sara' });
    expect(r.ok).toBe(true);
    const res = r.value.results[0];
    expect(res.status).toBe('ok');
    // Scenario A: the reference is still, so its local frame is the design frame shifted to its centroid.
    expect(Math.abs(res.axis.lab.direction[2])).toBeGreaterThan(0.999);
    expect(Math.hypot(res.axis.lab.point[0], res.axis.lab.point[1])).toBeLessThan(2);
    expect(res.axis.lab.frame).toBe(1);
    expect(res.singularValues.length).toBe(6);
    expect(r.value.framesUsed).toBe(200);
    expect(r.value.frames).toBeUndefined();
    const pf = await jf.estimate(sim.trial, { ...seg(), perFrame: true });
    expect(pf.value.frames.length).toBe(200);
    expect(pf.value.frames[0]).toBe(1);
    expect(pf.value.poses.reference.transforms.length).toBe(200 * 12);
    expect(pf.value.motion.angleDeg.length).toBe(200);
  });

  it('runs every method with "all" and gives labels for the segments', async () => {
    const r = await jf.estimate(sim.trial, { ...seg(), method: 'all' });
    expect(r.ok).toBe(true);
    expect(r.value.results.map((x) => x.method)).toEqual(jf.SURVEY_METHODS);
    expect(r.value.poses.reference.labels).toEqual(['R1', 'R2', 'R3', 'R4']);
    // A hinge has no well-defined centre: the centre methods say so.
    for (const m of jf.CENTRE_METHODS) {
      const c = r.value.results.find((x) => x.method === m);
      expect(c.status === 'ill-conditioned' || c.warnings.some((w) => /close to a hinge/.test(w)), m).toBe(true);
    }
    // And the axis methods carry no hinge-vs-ball warning.
    for (const m of jf.AXIS_METHODS) expect(r.value.results.find((x) => x.method === m).warnings.join()).not.toMatch(/ball/);
  });

  it('gives the lab axis at the requested file frame and honours a frame range', async () => {
    const r = await jf.estimate(sim.trial, { ...seg(), frames: '11-110', atFrame: 50 });
    expect(r.ok).toBe(true);
    expect(r.value.results[0].framesUsed).toBe(100);
    expect(r.value.results[0].axis.lab.frame).toBe(50);
  });

  it('returns specific errors instead of throwing', async () => {
    const cases = [
      [{ ...seg(), reference: ['R1', 'R2', 'NOPE'] }, 'invalid-input', /NOPE/],
      [{ ...seg(), reference: ['R1', 'R2'] }, 'too-few-markers', /at least 3/],
      [{ ...seg(), moving: ['R1', 'M2', 'M3'] }, 'invalid-input', /both segments/],
      [{ ...seg(), method: 'magic' }, 'invalid-input', /unknown method/],
      [{ ...seg(), frames: '500-900' }, 'invalid-input', /outside/],
      [{ ...seg(), frames: 'abc' }, 'invalid-input', /FIRST-LAST/],
      [{ ...seg(), atFrame: 9999 }, 'invalid-input', /no pose/],
      [{ ...seg(), options: { minPairAngleDeg: NaN } }, 'invalid-input', /finite/],
    ];
    for (const [req, code, msg] of cases) {
      const r = await jf.estimate(sim.trial, req);
      expect(r.ok, JSON.stringify(req)).toBe(false);
      expect(r.error.code).toBe(code);
      expect(r.error.message).toMatch(msg);
    }
    expect((await jf.estimate(null, seg())).ok).toBe(false);
  });

  it('reports no rotation and all-NaN data as statuses, never NaN numbers', async () => {
    const still = await jf.simulate({ romDeg: 0, noiseSdMm: 0, seed: 2 });
    const r = await jf.estimate(still.value.trial, { ...seg(), method: 'all' });
    expect(r.ok).toBe(true);
    for (const res of r.value.results) {
      expect(res.status, res.method).not.toBe('ok');
      expect(res.message.length).toBeGreaterThan(5);
      expect(res.axis).toBeUndefined();
    }
    // With skin noise but no joint motion, what looks like motion is noise: every axis method
    // gives the same answer (one hinge-or-ball reading for all), and is warned about the RoM.
    const noisy = await jf.estimate((await jf.simulate({ romDeg: 0, seed: 2 })).value.trial, { ...seg(), method: 'axes' });
    const statuses = new Set(noisy.value.results.map((x) => x.status));
    expect(statuses.size).toBe(1);
    for (const res of noisy.value.results) {
      expect(res.jointReading.kind).toBe(noisy.value.results[0].jointReading.kind);
      if (res.status === 'ok') expect(res.warnings.join()).toMatch(/RoM \d+ deg/);
      else expect(res.status).toBe('not-a-hinge');
    }
    const nan = { ...sim.trial, xyz: new Float64Array(sim.trial.xyz.length).fill(NaN) };
    const n = await jf.estimate(nan, seg());
    expect(n.ok).toBe(false);
    expect(n.error.code).toBe('too-few-frames');
  });

  it('rejects marker data of the wrong size at the boundary', () => {
    const r = M.analyse(new Float64Array(10), 200, 8, sim.trial.labels, { reference: [0, 1, 2], moving: [4, 5, 6], methods: ['sara'] });
    expect(r.ok).toBe(false);
    expect(r.error.code).toBe('invalid-input');
    expect(r.error.message).toMatch(/expected frames x markers x 3/);
  });
});

describe('readTrial', () => {
  it('refuses empty, random and truncated files with specific messages', async () => {
    expect((await jf.readTrial(new Uint8Array(0), 'x.c3d')).error.code).toBe('empty');
    let seed = 7;
    const rnd = new Uint8Array(5000).map(() => (seed = (seed * 1103515245 + 12345) >>> 0) >>> 24);
    const r = await jf.readTrial(rnd, 'noise.c3d');
    expect(r.ok).toBe(false);
    expect(r.error.message.length).toBeGreaterThan(10);
    expect((await jf.readTrial('not bytes', 'a.csv')).error.code).toBe('invalid-input');
  });

  it('reads the simple Frame,Time,NAME_X,NAME_Y,NAME_Z CSV', async () => {
    const text = 'Frame,Time,A_X,A_Y,A_Z,B_X,B_Y,B_Z\n1,0,1,2,3,4,5,6\n2,0.01,1.5,2.5,3.5,,,\n';
    const r = await jf.readTrial(new TextEncoder().encode(text), 'bare.csv');
    expect(r.ok, JSON.stringify(r.error)).toBe(true);
    expect(r.value.trial.labels).toEqual(['A', 'B']);
    expect(r.value.trial.frames).toBe(2);
    expect(Array.from(r.value.trial.xyz.slice(0, 6))).toEqual([1, 2, 3, 4, 5, 6]);
    expect(Number.isNaN(r.value.trial.xyz[9])).toBe(true);
    expect(r.value.gaps).toEqual([0, 1]);
  });
});

describe('simulate and reproduce', () => {
  it('validates options', async () => {
    expect((await jf.simulate({ frames: 1 })).error.code).toBe('invalid-input');
    expect((await jf.simulate({ romDeg: -5 })).error.code).toBe('invalid-input');
    expect((await jf.reproduceCell({}, 99, 0, 1)).error.code).toBe('invalid-input');
    expect((await jf.reproduce({ trials: 0 })).error.code).toBe('invalid-input');
  });
});

describe('memory', () => {
  it('does not grow over 1000 repeated calls', async () => {
    const req = { ...seg(), method: ['sara', 'geometric'] };
    for (let i = 0; i < 50; i++) await jf.estimate(sim.trial, req);  // warm up
    const before = M.memoryInUse();
    const heapBefore = M.HEAP8.buffer.byteLength;
    for (let i = 0; i < 1000; i++) {
      const r = await jf.estimate(sim.trial, req);
      if (!r.ok) throw new Error(r.error.message);
    }
    for (let i = 0; i < 200; i++) await jf.readTrial(new Uint8Array([1, 2, 3, 4]), 'bad.c3d');
    expect(M.memoryInUse()).toBe(before);
    expect(M.HEAP8.buffer.byteLength).toBe(heapBefore);
  });
});
