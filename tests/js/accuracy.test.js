// The block bootstrap and the expected error (simulated accuracy) through the CLI, the JS library
// and the core worker, on the bundled right_knee.c3d.
import { describe, it, expect, afterAll } from 'vitest';
import { spawnSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { CoreWorker } from '../../web/src/worker/client.js';
import { spawnNodeCoreWorker } from '../../web/cli/node-worker.mjs';
import * as jf from '../../web/src/lib/jointfit.js';
import { bundledFile } from './support/data.js';
import { describeAccuracy, jsonResult, textReport } from '../../web/src/lib/results.js';

const KNEE = bundledFile('c3d/right_knee.c3d');
const SEG = ['--reference', 'RTHI1,RTHI2,RTHI3', '--moving', 'RLEG1,RLEG2,RLEG3'];
const run = (...args) => spawnSync('node', ['web/cli/jointfit.mjs', ...args], { encoding: 'utf8', maxBuffer: 1 << 28 });
const core = new CoreWorker(spawnNodeCoreWorker);
afterAll(() => core.dispose());

describe('block bootstrap and expected error', () => {
  it('estimate --json: the block bootstrap by default, its block length, and the frame-wise mode as an option', () => {
    const block = JSON.parse(run('estimate', KNEE, ...SEG, '--json', '--bootstrap', '100').stdout);
    const frames = JSON.parse(run('estimate', KNEE, ...SEG, '--json', '--bootstrap', '100', '--bootstrap-mode', 'frames').stdout);
    expect(block.bootstrap.mode).toBe('block');
    expect(block.bootstrap.blockLength).toBeGreaterThan(5);
    expect(frames.bootstrap).toMatchObject({ mode: 'frames', blockLength: 1, resamples: 100 });
    // The real residuals are correlated in time: blocks see a wider spread than single frames.
    expect(block.bootstrap.coneHalfAngleDeg).toBeGreaterThan(2 * frames.bootstrap.coneHalfAngleDeg);
    expect(block.bootstrap.pointSpreadMm).toBeGreaterThan(2 * frames.bootstrap.pointSpreadMm);
    const bad = run('estimate', KNEE, ...SEG, '--bootstrap', '10', '--bootstrap-mode', 'blocks');
    expect(bad.status).toBe(2);
    expect(bad.stderr).toMatch(/--bootstrap-mode must be one of block\|frames, got "blocks"/);
  });

  it('estimate --accuracy K adds the expected error to --json and to the text line, larger than the bootstrap cone', () => {
    const r = run('estimate', KNEE, ...SEG, '--json', '--bootstrap', '200', '--accuracy', '30');
    expect(r.status, r.stderr).toBe(0);
    const o = JSON.parse(r.stdout);
    expect(o.accuracy.trials).toBe(30);
    expect(o.accuracy.failed).toBe(0);
    expect(o.accuracy.centreMm).toBeUndefined();
    for (const k of ['eq3Mm', 'angleDeg']) {
      expect(o.accuracy[k].p95).toBeGreaterThan(o.accuracy[k].median);
      expect(o.accuracy[k].median).toBeGreaterThan(0);
    }
    expect(o.accuracy.noise.independentSdMm).toHaveLength(2);
    expect(o.accuracy.angleDeg.p95).toBeGreaterThan(o.bootstrap.coneHalfAngleDeg);
    expect(o.accuracy.eq3Mm.p95).toBeGreaterThan(o.bootstrap.pointSpreadMm);
    const text = run('estimate', KNEE, ...SEG, '--accuracy', '30');
    expect(text.stdout).toContain(`expected error (30 simulated trials): Eq. 3 p95 ${o.accuracy.eq3Mm.p95.toFixed(1)} mm`);
    expect(text.stdout).toContain(`angle p95 ${o.accuracy.angleDeg.p95.toFixed(2)} deg`);
    // Centre methods report the distance instead.
    const c = JSON.parse(run('estimate', KNEE, ...SEG, '--json', '--method', 'score', '--accuracy', '10').stdout);
    expect(c.accuracy.centreMm.p95).toBeGreaterThan(0);
    expect(c.accuracy.eq3Mm).toBeUndefined();
    for (const v of ['-1', 'many']) {
      const bad = run('estimate', KNEE, ...SEG, '--accuracy', v);
      expect(bad.status).not.toBe(0);
      expect(bad.stderr).toMatch(/accuracy/);
    }
  });

  it('the worker computes the expected error as a second step per method, with progress, and the same figures', async () => {
    const rec = await jf.readTrial(new Uint8Array(readFileSync(KNEE)), 'right_knee.c3d');
    expect(rec.ok).toBe(true);
    const request = { reference: ['RTHI1', 'RTHI2', 'RTHI3'], moving: ['RLEG1', 'RLEG2', 'RLEG3'], method: ['sara', 'score'], bootstrap: 20, accuracy: 10 };
    const progress = [];
    const r = await core.call('estimate', { trial: rec.value.trial, request }, { onProgress: (d, t, s) => progress.push([d, t, s]) });
    expect(r.ok).toBe(true);
    expect(progress).toEqual([[0, 4, 'sara'], [1, 4, 'sara: expected error (10 simulated trials)'], [2, 4, 'score'], [3, 4, 'score: expected error (10 simulated trials)']]);
    const direct = await jf.estimate(rec.value.trial, request);
    for (let i = 0; i < 2; i++) {
      expect(r.value.results[i].accuracy).toEqual(direct.value.results[i].accuracy);
      expect(r.value.results[i].bootstrap).toEqual(direct.value.results[i].bootstrap);
    }
  });

  it('--artefact-prior: the literature prior as its own part, combined into the p95; a verdict on every result', () => {
    const none = JSON.parse(run('estimate', KNEE, ...SEG, '--json', '--accuracy', '20', '--artefact-prior', 'none').stdout);
    const typical = JSON.parse(run('estimate', KNEE, ...SEG, '--json', '--accuracy', '20').stdout);
    const high = JSON.parse(run('estimate', KNEE, ...SEG, '--json', '--accuracy', '20', '--artefact-prior', 'high').stdout);
    expect(none.accuracy.artefactPrior).toBe('none');
    expect(none.accuracy.priorEq3Mm.p95).toBe(0);
    expect(typical.accuracy.artefactPrior).toBe('typical');  // the default
    expect(typical.accuracy.observedEq3Mm.p95).toBe(none.accuracy.observedEq3Mm.p95);
    expect(typical.accuracy.priorEq3Mm.p95).toBeGreaterThan(0);
    expect(typical.accuracy.eq3Mm.p95).toBeCloseTo(Math.hypot(typical.accuracy.observedEq3Mm.p95, typical.accuracy.priorEq3Mm.p95), 9);
    expect(high.accuracy.priorEq3Mm.p95).toBeGreaterThan(typical.accuracy.priorEq3Mm.p95);
    expect(['equal', 'reference', 'moving']).toContain(typical.accuracy.collectiveSplit);
    for (const o of [none, typical, high]) expect(['good', 'fair', 'poor']).toContain(o.quality.verdict);
    expect(typical.quality.reasons[0]).toMatch(/from artefact the data cannot show \(literature prior, typical\)/);
    const text = run('estimate', KNEE, ...SEG, '--accuracy', '20').stdout;
    expect(text).toMatch(/from artefact the data cannot show \(literature prior, typical\): [0-9.]+ mm/);
    expect(text).toMatch(/\n  quality: (good|fair|poor) — /);
    // Without the expected error the verdict still comes, and says so.
    const plain = JSON.parse(run('estimate', KNEE, ...SEG, '--json').stdout);
    expect(plain.quality.reasons[0]).toMatch(/expected error was not computed/);
    expect(plain.quality.verdict).not.toBe('good');
    const bad = run('estimate', KNEE, ...SEG, '--artefact-prior', 'huge');
    expect(bad.status).toBe(2);
    expect(bad.stderr).toMatch(/--artefact-prior must be one of typical\|none\|high/);
  });

  it('a pelvis -> thigh motion mostly in flexion (Eb015, gait) is named a hip and not read as a hinge', () => {
    const o = JSON.parse(run('estimate', bundledFile('c3d/Eb015pi.c3d'), '--reference', 'PV1,PV2,pv4', '--moving', 'LTH1,LTH2,LTH3,LTH4', '--method', 'score', '--json').stdout);
    expect(o.joint).toBe('hip');
    expect(o.jointReading.ratio).toBeGreaterThan(0.2);
    expect(o.jointReading.kind).not.toBe('hinge');
  });

  it("Test_func_lhip: the default answer uses the thigh cluster and is not poor; the hip from the shank is poor", async () => {
    await jf.loadModule();
    const rec = await jf.readTrial(new Uint8Array(readFileSync(bundledFile('c3d/Test_func_lhip.c3d'))), 'Test_func_lhip.c3d');
    expect(rec.ok).toBe(true);
    const s = await jf.detectSegments(rec.value.trial, { fileName: 'Test_func_lhip.c3d' });
    expect(s.ok).toBe(true);
    expect(s.value.movingLabels.sort()).toEqual(['LTHI', 'LTHIB', 'LTHID']);
    const e = await jf.estimate(rec.value.trial, { reference: s.value.referenceLabels, moving: s.value.movingLabels, method: s.value.defaultMethod, accuracy: 20, fileName: 'Test_func_lhip.c3d' });
    expect(e.ok).toBe(true);
    const r = e.value.results[0];
    expect(r.method).toBe('fused');
    expect(r.quality.verdict).not.toBe('poor');
    // The pair the suggestion used to give (pelvis -> shank, across a knee that turns 21 deg).
    const bad = await jf.estimate(rec.value.trial, { reference: s.value.referenceLabels, moving: ['LKNEM', 'LTIBF', 'LTIBD', 'LANKM', 'LKNE', 'LTIB', 'LANK'],
      method: 'score', accuracy: 20, fileName: 'Test_func_lhip.c3d' });
    const b = bad.value.results[0];
    expect(b.quality.verdict).toBe('poor');
    expect(b.quality.reasons.join(' ')).toMatch(/residual \d+ mm RMS, far above what the markers' noise|not be one bone/);
    expect(b.quality.advice).toMatch(/may not be one bone/);
  }, 60000);

  it('the session report gives the verdict and what to do (Test_func_lhip: poor)', async () => {
    const { sessionReport, sessionRow } = await import('../../web/src/lib/session.js');
    const row = sessionRow({ file: 'Test_func_lhip.c3d', identity: { side: 'left', joint: 'hip' }, request: { reference: ['A'], moving: ['B'] },
      result: { method: 'score', kind: 'centre', status: 'ok', centre: { reference: [1, 2, 3] }, romDeg: 100, residualRmsMm: 38.8, warnings: [],
        accuracy: { trials: 30, failed: 0, centreMm: { median: 30, p95: 45.2 } },
        quality: { verdict: 'poor', reasons: ['expected error 45 mm', 'residual 39 mm RMS'], advice: 'the moving segment may not be one bone; check the segments or repeat the trial' } } });
    const text = sessionReport({ trials: [{}], rows: [row], static: null });
    expect(text).toContain('left hip: poor — expected error 45 mm, residual 39 mm: the moving segment may not be one bone; check the segments or repeat the trial');
  });

  it('words and JSON for the expected error: axis and centre', () => {
    const axis = { trials: 100, failed: 2, eq3Mm: { median: 1.94, p95: 4.06 }, angleDeg: { median: 0.554, p95: 1.204 },
      noise: { independentSdMm: new Float64Array([0.5, 0.7]), independentPhi: new Float64Array([0.1, 0.2]), collectiveSdMm: 1.5, collectivePhi: 0.9 } };
    expect(describeAccuracy(axis)).toBe('expected error (100 simulated trials, 2 failed): Eq. 3 p95 4.1 mm (median 1.9), angle p95 1.20° (median 0.55)');
    expect(describeAccuracy({ trials: 50, failed: 0, centreMm: { median: 3.04, p95: 7.25 } })).toBe('expected error (50 simulated trials): centre p95 7.3 mm (median 3.0)');
    const r = { method: 'sara', kind: 'axis', status: 'ok', framesUsed: 10, warnings: [], romDeg: 40, secondaryRomDeg: 1, singularValues: [], residualRmsMm: 1,
      axis: { lab: { point: [1, 2, 3], direction: [0, 0, 1], frame: 1 }, reference: { point: [1, 2, 3], direction: [0, 0, 1] }, moving: { point: [1, 2, 3], direction: [0, 0, 1] } },
      accuracy: axis };
    const j = jsonResult('a.c3d', r);
    expect(j.accuracy).toEqual({ trials: 100, failed: 2, eq3Mm: { median: 1.94, p95: 4.06 }, angleDeg: { median: 0.554, p95: 1.204 },
      noise: { independentSdMm: [0.5, 0.7], independentPhi: [0.1, 0.2], collectiveSdMm: 1.5, collectivePhi: 0.9 } });
    expect(JSON.parse(JSON.stringify(j)).accuracy.noise.independentSdMm).toEqual([0.5, 0.7]);
    const text = textReport({ framesUsed: 10, atFrame: 1, motion: { romDeg: 40 }, results: [r] }, { file: 'a.c3d', reference: ['A'], moving: ['B'], when: 'now' });
    expect(text).toContain('; expected error (100 simulated trials, 2 failed): Eq. 3 p95 4.1 mm');
  });
});
