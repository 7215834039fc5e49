// `jointfit export` and `jointfit session` on the bundled corpus: the written C3D reads back in
// this project's reader with the original markers unchanged and the virtual markers where the
// reference segment's pose carries the result; --onto places them on the static trial; a session
// of the four Test_func_* trials and anatomical_posture.c3d gives one row per joint.
import { describe, it, expect, beforeAll } from 'vitest';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import * as jf from '../../web/src/lib/jointfit.js';
import { trialIdentity, suggestedMethod, sessionCsvRow, SESSION_CSV_HEADER } from '../../web/src/lib/session.js';
import { bundledFile } from './support/data.js';

const KNEE = bundledFile('c3d/right_knee.c3d');
const RKNEE = bundledFile('c3d/Test_func_rknee.c3d');
const STATIC = bundledFile('c3d/anatomical_posture.c3d');
const FUNC = ['rknee', 'lknee', 'rhip', 'lhip'].map((j) => bundledFile(`c3d/Test_func_${j}.c3d`));
const SEG = ['--reference', 'RTHI1,RTHI2,RTHI3', '--moving', 'RLEG1,RLEG2,RLEG3'];
const run = (...args) => spawnSync('node', ['web/cli/jointfit.mjs', ...args], { encoding: 'utf8', maxBuffer: 1 << 28 });
const tmp = mkdtempSync(join(tmpdir(), 'jf-export-'));
const read = async (path) => {
  const r = await jf.readTrial(new Uint8Array(readFileSync(path)), path.replace(/^.*\//, ''));
  expect(r.ok, r.error?.message).toBe(true);
  return r.value;
};
const apply = (T, f, p) => [0, 1, 2].map((r) => T[12 * f + 3 * r] * p[0] + T[12 * f + 3 * r + 1] * p[1] + T[12 * f + 3 * r + 2] * p[2] + T[12 * f + 9 + r]);

describe('the fused result in words', () => {
  it('names the prior, where its landmarks came from, and the two weights', async () => {
    const { describeFusion } = await import('../../web/src/lib/results.js');
    const u = { functionalMethod: 'score', prior: 'harrington-2007', functionalWeight: 0.56, anatomicalWeight: 0.44, differenceMm: 11.4, agree: true };
    expect(describeFusion({ ...u, priorSource: 'trial' })).toBe("functional (score) 56 %, anatomical (harrington-2007, from this trial's landmarks) 44 %; they differ by 11.4 mm (agree at the 99 % level)");
    expect(describeFusion({ ...u, priorSource: 'static', agree: false })).toMatch(/from the static trial's landmarks\) 44 %.*\(disagree at the 99 % level\)$/);
    expect(describeFusion({ ...u, priorSource: 'trial', functionalScale: 3.24 })).toMatch(/\(agree at the 99 % level\); the functional spread widened 3\.2× for the difference$/);
  });
});

describe('session identity (file-name fallback)', () => {
  it('reads joint and side from the lab\'s file names by the core\'s rule', async () => {
    const named = async (n) => { const r = await jf.identityFromFileName(n); expect(r.ok, r.error?.message).toBe(true); return r.value; };
    expect(await named('Test_func_rknee.c3d')).toEqual({ side: 'right', joint: 'knee' });
    expect(await named('/x/y/Test_func_lhip.c3d')).toEqual({ side: 'left', joint: 'hip' });
    expect(await named('right_knee.c3d')).toEqual({ side: 'right', joint: 'knee' });
    expect(await named('LHip_functional.csv')).toEqual({ side: 'left', joint: 'hip' });
    expect(await named('anatomical_posture.c3d')).toEqual({ side: null, joint: null });
    expect(await named('left_elbow_flexion.c3d')).toEqual({ side: 'left', joint: 'elbow' });
    // A name with two joints names none (the JavaScript copy this replaced said knee).
    expect(await named('Test_func_rknee_hip.c3d')).toEqual({ side: 'right', joint: null });
    expect(await named('knee_and_hip.c3d')).toEqual({ side: null, joint: null });
    expect(await named('parkhip.c3d')).toEqual({ side: null, joint: 'hip' });  // "khip": the k is no side
    const bad = await jf.identityFromFileName(42);
    expect(bad.ok).toBe(false);
    expect(bad.error.code).toBe('invalid-input');
  });
  it('prefers the result\'s side and joint, then the suggestion\'s, then the name', () => {
    const byName = { side: 'right', joint: 'knee' };
    expect(trialIdentity(byName, { side: 'left', joint: 'knee' }, null)).toMatchObject({ side: 'left', sideSource: 'result' });
    expect(trialIdentity(byName, null, { side: 'left', joint: 'hip' })).toMatchObject({ side: 'left', joint: 'hip', jointSource: 'suggestion' });
    expect(trialIdentity(byName, null, null)).toMatchObject({ side: 'right', joint: 'knee', sideSource: 'file name' });
    expect(trialIdentity(null, null, null)).toEqual({ side: null, joint: null, sideSource: null, jointSource: null });
    // The core's suggestion names the method; without one the library's 'auto' asks the core.
    expect(suggestedMethod(null)).toBe('auto');
    expect(suggestedMethod({ defaultMethod: 'score' })).toBe('score');
    expect(suggestedMethod({ defaultMethod: 'att' })).toBe('att');
    // --prior none: the functional method instead of the fused default.
    expect(suggestedMethod({ defaultMethod: 'fused', functionalMethod: 'score' })).toBe('fused');
    expect(suggestedMethod({ defaultMethod: 'fused', functionalMethod: 'score' }, 'none')).toBe('score');
  });
  it('names a trial it cannot read by the core\'s reading of its file name', async () => {
    const { runSession } = await import('../../web/src/lib/session.js');
    const api = { readTrial: jf.readTrial, detectSegments: jf.detectSegments, estimate: jf.estimate, writeVirtualMarkers: jf.writeVirtualMarkers,
      identityFromFileName: jf.identityFromFileName, virtualLabels: jf.virtualLabels };
    const junk = new Uint8Array(0);  // 'empty': read fails, the name is all there is
    const r = await runSession(api, [{ name: 'Test_func_lknee_hip.c3d', bytes: junk }, { name: 'Test_func_rhip.c3d', bytes: junk }]);
    expect(r.rows.map((x) => [x.side, x.joint, x.status])).toEqual([['left', null, 'failed'], ['right', 'hip', 'failed']]);
  });
  it('writes a session row as one CSV line with the header\'s columns', () => {
    const line = sessionCsvRow({ side: 'right', joint: 'knee', file: 'a,b.c3d', method: 'sara', kind: 'axis', status: 'ok', point: [1, 2, 3], direction: [0, 1, 0],
      romDeg: 90, residualRmsMm: 0.5, expectedError: null, quality: { verdict: 'fair', reasons: ['r1', 'r2, more'] }, virtualMarkers: ['RKJC'], warnings: ['w'] });
    expect(line.split(/,(?=(?:[^"]*"[^"]*")*[^"]*$)/)).toHaveLength(SESSION_CSV_HEADER.split(',').length);
    expect(line.startsWith('right,knee,"a,b.c3d",sara,axis,ok,1,2,3,0,1,0,90,0.5,,fair,"r1; r2, more",RKJC,w')).toBe(true);
  });
});

describe('jointfit export', () => {
  let est;
  beforeAll(async () => {
    const rec = await read(KNEE);
    const r = await jf.estimate(rec.trial, { reference: ['RTHI1', 'RTHI2', 'RTHI3'], moving: ['RLEG1', 'RLEG2', 'RLEG3'], method: 'sara', perFrame: true });
    expect(r.ok).toBe(true);
    est = { rec, value: r.value };
  });

  it('writes right_knee.c3d back unchanged with RKJC, RKAX_LAT, RKAX_MED carried by the thigh to 1e-3 mm', async () => {
    const out = join(tmp, 'knee.c3d');
    const r = run('export', KNEE, ...SEG, '--out', out);
    expect(r.status, r.stderr).toBe(0);
    expect(r.stdout).toMatch(/RKJC, RKAX_LAT, RKAX_MED \(sara, right knee/);
    const a = est.rec, b = await read(out);
    expect(b.notes).toEqual(a.notes);
    expect(b.trial.frames).toBe(a.trial.frames);
    expect(b.trial.markers).toBe(a.trial.markers + 3);
    expect(b.trial.labels.slice(0, a.trial.markers)).toEqual(a.trial.labels);
    expect(b.trial.labels.slice(-3)).toEqual(['RKJC', 'RKAX_LAT', 'RKAX_MED']);
    expect(b.events).toEqual(a.events);
    expect(b.analogChannels).toBe(a.analogChannels);
    expect(b.analogRateHz).toBe(a.analogRateHz);
    expect(b.modelOutputs).toEqual(a.modelOutputs);
    const M = a.trial.markers, N = M + 3;
    for (let f = 0; f < a.trial.frames; f++)
      for (let m = 0; m < M; m++)
        for (let k = 0; k < 3; k++) {
          const x = a.trial.xyz[(f * M + m) * 3 + k], y = b.trial.xyz[(f * N + m) * 3 + k];
          if (!(Object.is(x, y) || (Number.isNaN(x) && Number.isNaN(y)))) throw new Error(`frame ${f} marker ${m}: ${x} became ${y}`);
        }
    const x = est.value.results[0], T = est.value.poses.reference.transforms;
    const c = Array.from(x.axis.reference.point), d = Array.from(x.axis.reference.direction);
    const ends = [c, c.map((v, k) => v + 50 * d[k]), c.map((v, k) => v - 50 * d[k])];
    let worst = 0, missing = 0;
    for (let f = 0; f < a.trial.frames; f++) {
      for (let j = 0; j < 3; j++) {
        const got = [0, 1, 2].map((k) => b.trial.xyz[(f * N + M + j) * 3 + k]);
        if (!Number.isFinite(T[12 * f])) { expect(got.every(Number.isNaN)).toBe(true); missing++; continue; }
        const want = apply(T, f, ends[j]);
        worst = Math.max(worst, ...want.map((w, k) => Math.abs(w - got[k])));
      }
    }
    expect(worst).toBeLessThan(1e-3);
    expect(missing).toBe(3 * (a.trial.frames - est.value.poses.reference.framesWithPose));
  });

  it('--to trc writes the markers and the virtual ones as TRC', async () => {
    const out = join(tmp, 'knee.trc');
    const r = run('export', KNEE, ...SEG, '--out', out, '--to', 'trc', '--labels', 'KC,KL,KM');
    expect(r.status, r.stderr).toBe(0);
    const b = await read(out);
    expect(b.format).toBe('trc');
    expect(b.trial.labels.slice(-3)).toEqual(['KC', 'KL', 'KM']);
    expect(b.trial.markers).toBe(est.rec.trial.markers + 3);
    const M = est.rec.trial.markers, N = M + 3, f = 10;
    const want = apply(est.value.poses.reference.transforms, f, Array.from(est.value.results[0].axis.reference.point));
    for (let k = 0; k < 3; k++) expect(Math.abs(b.trial.xyz[(f * N + M) * 3 + k] - want[k])).toBeLessThan(1e-4 + 1e-9);
  });

  it('--onto places the knee centre on the static trial at the same place in the thigh (distances to the thigh markers kept)', async () => {
    const out = join(tmp, 'static.c3d');
    const r = run('export', RKNEE, '--out', out, '--onto', STATIC, '--moving-copy');
    expect(r.status, r.stderr).toBe(0);
    const fn = await read(RKNEE), st = await read(out), orig = await read(STATIC);
    expect(st.trial.markers).toBe(orig.trial.markers + 6);
    expect(st.trial.labels.slice(-6)).toEqual(['RKJC', 'RKAX_LAT', 'RKAX_MED', 'RKJC_MOV', 'RKAX_LAT_MOV', 'RKAX_MED_MOV']);
    // The suggested thigh markers, and the centre's distance to each in both trials.
    const s = await jf.detectSegments(fn.trial);
    expect(s.ok, s.error?.message).toBe(true);
    const e = await jf.estimate(fn.trial, { reference: s.value.referenceLabels, moving: s.value.movingLabels, method: 'sara', perFrame: true });
    const x = e.value.results[0];
    const at = (trial, f, label) => { const m = trial.labels.indexOf(label); return [0, 1, 2].map((k) => trial.xyz[(f * trial.markers + m) * 3 + k]); };
    const dist = (p, q) => Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
    const f0 = e.value.atFrame - fn.trial.firstFrame;
    const cFn = apply(e.value.poses.reference.transforms, f0, Array.from(x.axis.reference.point));
    const g = Math.floor(st.trial.frames / 2);
    const cSt = at(st.trial, g, 'RKJC');
    expect(cSt.every(Number.isFinite)).toBe(true);
    for (const l of s.value.referenceLabels) {
      const a = dist(cFn, at(fn.trial, f0, l)), b = dist(cSt, at(st.trial, g, l));
      if (Number.isFinite(a) && Number.isFinite(b)) expect(Math.abs(a - b), l).toBeLessThan(5);
    }
    // The original static markers are unchanged.
    const M = orig.trial.markers, N = st.trial.markers;
    for (let m = 0; m < M; m++) for (let k = 0; k < 3; k++) {
      const u = orig.trial.xyz[(g * M + m) * 3 + k], v = st.trial.xyz[(g * N + m) * 3 + k];
      expect(Object.is(u, v) || (Number.isNaN(u) && Number.isNaN(v))).toBe(true);
    }
  });

  it('refuses a missing --out, a wrong label count and a text file written as C3D', () => {
    let r = run('export', KNEE, ...SEG);
    expect(r.status).toBe(2);
    expect(r.stderr).toMatch(/--out/);
    r = run('export', KNEE, ...SEG, '--out', join(tmp, 'x.c3d'), '--labels', 'A,B');
    expect(r.status).toBe(1);
    expect(r.stderr).toMatch(/3 labels/);
    r = run('export', bundledFile('text/markers.trc'), '--reference', 'a', '--moving', 'b', '--out', join(tmp, 'x.c3d'));
    expect(r.status).toBe(1);
  });
});

describe('jointfit session', () => {
  it('estimates the four Test_func_* trials (one row per joint, sides and joints) and writes the static trial with all virtual markers', async () => {
    const dir = join(tmp, 'session');
    const t0 = performance.now();
    const r = run('session', ...FUNC, '--static', STATIC, '--out', dir);
    const seconds = (performance.now() - t0) / 1000;
    process.stderr.write(`jointfit session of 5 files: ${seconds.toFixed(1)} s\n`);
    const json = JSON.parse(readFileSync(join(dir, 'session.json'), 'utf8'));
    // Each joint has its landmarks (epicondyles, pelvis): the fused answer by default.
    expect(json.rows.map((x) => [x.side, x.joint, x.method])).toEqual([
      ['right', 'knee', 'fused'], ['left', 'knee', 'fused'], ['right', 'hip', 'fused'], ['left', 'hip', 'fused']]);
    for (const row of json.rows.filter((x) => x.joint === 'knee')) expect(row.status, row.message).toBe('ok');
    const csv = readFileSync(join(dir, 'session.csv'), 'utf8').trim().split('\n');
    expect(csv[0]).toBe(SESSION_CSV_HEADER);
    expect(csv).toHaveLength(5);
    expect(readFileSync(join(dir, 'report.txt'), 'utf8')).toMatch(/right knee \(Test_func_rknee\.c3d\): fused/);
    expect(existsSync(join(dir, 'anatomical_posture-virtual.c3d'))).toBe(true);
    const st = await read(join(dir, 'anatomical_posture-virtual.c3d'));
    const added = st.trial.labels.slice(-json.static.labels.length);
    expect(added).toEqual(json.static.labels);
    for (const l of ['RKJC', 'RKAX_LAT', 'RKAX_MED', 'LKJC', 'LKAX_LAT', 'LKAX_MED']) expect(added).toContain(l);
    // Every joint estimated, the hips on the pelvis -> thigh cluster (not the shank), and the two
    // hip centres mirror images of each other and near the Harrington prediction in the static
    // trial's pelvis frame.
    for (const row of json.rows) expect(row.status, row.message).toBe('ok');
    expect(added).toContain('RHJC');
    expect(added).toContain('LHJC');
    expect(r.status, r.stderr).toBe(0);
    for (const [row, s] of [[json.rows[2], 'R'], [json.rows[3], 'L']]) {
      expect(row.moving.sort()).toEqual([`${s}THI`, `${s}THIB`, `${s}THID`].sort());
      expect(row.reference.length).toBeGreaterThanOrEqual(4);
    }
    // The fused rows take their prior from the static trial's landmarks.
    for (const row of json.rows) expect([row.file, row.fusion?.priorSource]).toEqual([row.file, 'static']);
    const hips = json.static.hips;
    process.stderr.write(`session hips: mirror ${hips.mirrorMm.toFixed(1)} mm, from Harrington ${hips.rightFromPredictionMm.toFixed(1)} / ${hips.leftFromPredictionMm.toFixed(1)} mm\n`);
    expect(hips.mirrorMm).toBeLessThan(10);
    expect(hips.rightFromPredictionMm).toBeLessThan(15);
    expect(hips.leftFromPredictionMm).toBeLessThan(15);
    expect(hips.warnings).toEqual([]);
    expect(readFileSync(join(dir, 'report.txt'), 'utf8')).toMatch(/RHJC and LHJC [\d.]+ mm from mirror images/);
  }, 300000);

  it('takes per-trial segments and landmarks (--segments FILE:REF=..:MOV=.., --landmarks FILE:A,B)', () => {
    const dir = join(tmp, 'session-own');
    // The left hip on the shank, as a wrong choice a user might correct (or make): the session
    // uses it, and its checks say so.
    const r = run('session', FUNC[1], FUNC[3], '--static', STATIC, '--out', dir,
      '--segments', 'Test_func_lhip.c3d:REF=LASI,RASI,LPSI,RPSI:MOV=LTIB,LTIBF,LTIBD,LANK,LANKM',
      '--landmarks', 'Test_func_lknee.c3d:LKNE,LKNEM');
    const json = JSON.parse(readFileSync(join(dir, 'session.json'), 'utf8'));
    const hip = json.rows.find((x) => x.file === 'Test_func_lhip.c3d');
    expect(hip.reference).toEqual(['LASI', 'RASI', 'LPSI', 'RPSI']);
    expect(hip.moving).toEqual(['LTIB', 'LTIBF', 'LTIBD', 'LANK', 'LANKM']);
    expect(hip.status).toBe('ok');
    // A hip computed from the shank across a bending knee is flagged.
    expect(hip.warnings.join(' ')).toMatch(/not be one bone|not be the thigh/);
    expect(r.stdout).toMatch(/warning: /);
    let bad = run('session', FUNC[3], '--out', dir, '--segments', 'Test_func_lhip.c3d:REF=A,B:MOV=C,D,E');
    expect(bad.status).toBe(2);
    expect(bad.stderr).toMatch(/FILE:REF=A,B,C:MOV=D,E,F/);
    bad = run('session', FUNC[3], '--out', dir, '--landmarks', 'other.c3d:LKNE');
    expect(bad.status).toBe(2);
    expect(bad.stderr).toMatch(/not one of the FILES/);
  }, 300000);

  it('names a missing --out', () => {
    const r = run('session', ...FUNC);
    expect(r.status).toBe(2);
    expect(r.stderr).toMatch(/--out DIR/);
  });
});
