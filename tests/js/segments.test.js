// The segment suggestion through the wasm module on every functional trial (issue 11): the pair
// by label, side, joint, default method and proposed landmarks; the result's side, joint, sign
// convention and landmark centre; the CLI's --side/--joint/--landmarks and default method.
import { describe, it, expect, beforeAll } from 'vitest';
import { readFileSync } from 'node:fs';
import { basename } from 'node:path';
import { spawnSync } from 'node:child_process';
import * as jf from '../../web/src/lib/jointfit.js';
import { bundledFile, itWithData } from './support/data.js';

beforeAll(async () => { await jf.loadModule(); });

async function read(path) {
  const r = await jf.readTrial(new Uint8Array(readFileSync(path)), basename(path));
  expect(r.ok, r.error?.message).toBe(true);
  return r.value.trial;
}
const allIn = (labels, allowed) => labels.every((l) => allowed.includes(l));
const run = (...args) => spawnSync('node', ['web/cli/jointfit.mjs', ...args], { encoding: 'utf8', maxBuffer: 1 << 28 });

const PIG_PELVIS = ['LASI', 'RASI', 'LPSI', 'RPSI', 'SACR', 'S3'];
const leg = (s) => [`${s}THI`, `${s}THIB`, `${s}THID`, `${s}KNE`, `${s}KNEM`];
const shank = (s) => [`${s}TIB`, `${s}TIBF`, `${s}TIBD`, `${s}ANK`, `${s}ANKM`];
const CASES = [
  // file, allowed reference labels, allowed moving labels, side, joint, default method
  ['c3d/Test_func_rknee.c3d', leg('R'), shank('R'), 'right', 'knee', 'sara'],
  ['c3d/Test_func_lknee.c3d', leg('L'), shank('L'), 'left', 'knee', 'sara'],
  ['c3d/Test_func_rhip.c3d', PIG_PELVIS, [...leg('R'), ...shank('R')], 'right', 'hip', 'score'],
  ['c3d/Test_func_lhip.c3d', PIG_PELVIS, [...leg('L'), ...shank('L')], 'left', 'hip', 'score'],
  ['c3d/right_knee.c3d', ['RGT', 'RLFE', 'RMFE', 'RTHI1', 'RTHI2', 'RTHI3'], ['RATT', 'RLEG1', 'RLEG2', 'RLEG3', 'RLM', 'RSPH'], 'right', 'knee', 'sara'],
];
const EXTENDED = [
  ['c3d/right_hip.c3d', ['LASIS', 'RASIS', 'LPSIS', 'RPSIS'], ['RGT', 'RTHI1', 'RTHI2', 'RTHI3'], 'right', 'hip', 'score'],
  ['text/RightBigCircle1.csv', ['RAsis', 'LAsis', 'RPsi', 'LPsi'], ['RThigh1', 'RThigh2', 'RThigh3', 'RKneeOut', 'RKneeIn'], 'right', 'hip', 'score'],
];

async function checkSuggestion(path, [, ref, mov, side, joint, method]) {
  const trial = await read(path);
  const s = await jf.detectSegments(trial, { fileName: basename(path) });
  expect(s.ok, s.error?.message).toBe(true);
  const v = s.value;
  expect(allIn(v.referenceLabels, ref), `reference ${v.referenceLabels}`).toBe(true);
  expect(allIn(v.movingLabels, mov), `moving ${v.movingLabels}`).toBe(true);
  expect(v.referenceLabels.length).toBeGreaterThanOrEqual(3);
  expect(v.movingLabels.length).toBeGreaterThanOrEqual(3);
  expect([v.side, v.joint, v.functionalMethod]).toEqual([side, joint, method]);
  // Every one of these has its pelvis landmarks (hips) or epicondyles (knees): fused by default.
  expect(v.defaultMethod).toBe('fused');
  for (const c of v.clusters) for (const l of c.labels) expect(v.stillLabels).not.toContain(l);
  return { trial, v };
}

describe('segment suggestion on the functional trials', () => {
  for (const c of CASES) it(`${c[0]}: ${c[3]} ${c[4]}, default ${c[5]}`, () => checkSuggestion(bundledFile(c[0]), c), 30000);
  for (const c of EXTENDED) itWithData(c[0])(`${c[0]}: ${c[3]} ${c[4]}, default ${c[5]}`, (p) => checkSuggestion(p, c), 30000);

  it('right_knee.c3d: the still upper body is not a cluster, and the epicondyles are proposed', async () => {
    const { v } = await checkSuggestion(bundledFile(CASES[4][0]), CASES[4]);
    for (const l of ['C7', 'SUP', 'STR']) expect(v.stillLabels).toContain(l);
    // The epicondyles are landmarks, not thigh markers.
    for (const l of ['RLFE', 'RMFE']) expect(v.referenceLabels).not.toContain(l);
    expect(v.landmarkLabels).toEqual(['RLFE', 'RMFE']);
  }, 30000);
});

describe('side, joint, sign and landmark centre in the result', () => {
  it('Test_func_rknee and Test_func_lknee axes both point to the subject\'s right, centred by the epicondyles', async () => {
    for (const [file, s] of [['c3d/Test_func_rknee.c3d', 'R'], ['c3d/Test_func_lknee.c3d', 'L']]) {
      const trial = await read(bundledFile(file));
      const r = await jf.estimate(trial, { reference: [`${s}THI`, `${s}THIB`, `${s}THID`], moving: shank(s), method: 'sara', fileName: basename(file) });
      expect(r.ok, r.error?.message).toBe(true);
      const x = r.value.results[0];
      expect(x.status).toBe('ok');
      expect(x).toMatchObject({ side: s === 'R' ? 'right' : 'left', sideSource: 'labels', joint: 'knee', directionConvention: 'subject-right', subjectRightFrom: 'epicondyles' });
      expect(x.centreLandmarks).toEqual([`${s}KNE`, `${s}KNEM`]);
      // The subject's right in the lab at the result's frame: RASI - LASI.
      const f = x.axis.lab.frame - trial.firstFrame;
      const at = (label) => { const m = trial.labels.indexOf(label); return [0, 1, 2].map((k) => trial.xyz[(f * trial.markers + m) * 3 + k]); };
      const right = at('RASI').map((v, k) => v - at('LASI')[k]);
      const dot = right.reduce((a, v, k) => a + v * x.axis.lab.direction[k], 0) / Math.hypot(...right);
      expect(dot).toBeGreaterThan(0.5);
    }
  }, 30000);

  it('names the old rule when no side can be known, and checks side, joint and landmarks', async () => {
    const trial = await read(bundledFile('c3d/Test_func_rknee.c3d'));
    const idx = (l) => trial.labels.indexOf(l);
    const anon = { ...trial, labels: trial.labels.map((_, i) => `M${i + 1}`) };
    const r = await jf.estimate(anon, { reference: ['RTHI', 'RTHIB', 'RTHID'].map(idx), moving: shank('R').map(idx), method: 'sara' });
    expect(r.ok).toBe(true);
    expect(r.value.results[0]).toMatchObject({ side: null, joint: null, directionConvention: 'largest-component', centreLandmarks: [] });
    expect(r.value.results[0].directionNote).toMatch(/no side known/);
    const bad = [[{ side: 'up' }, /side "up"/], [{ joint: 'neck' }, /joint must be knee, hip, ankle, shoulder, elbow or wrist/], [{ landmarks: ['RKNE', 'RKNEM', 'RTHI'] }, /one or two landmarks/],
      [{ landmarks: ['NOPE'] }, /landmark "NOPE" is not in the file/]];
    for (const [extra, msg] of bad) {
      const e = await jf.estimate(trial, { reference: ['RTHI', 'RTHIB', 'RTHID'], moving: shank('R'), method: 'sara', ...extra });
      expect(e.ok).toBe(false);
      expect(e.error.code).toBe('invalid-input');
      expect(e.error.message).toMatch(msg);
    }
  }, 30000);
});

describe('CLI: the default method follows the joint; --side, --joint, --landmarks', () => {
  const RHIP = bundledFile('c3d/Test_func_rhip.c3d');
  it('estimate without --method uses SCoRE on a hip and SARA on a knee', () => {
    const hip = run('estimate', RHIP, '--reference', 'LASI,RASI,LPSI,RPSI', '--moving', 'RKNE,RKNEM,RTIB,RTIBF,RANK', '--json');
    expect(hip.status, hip.stderr).toBe(0);
    const h = JSON.parse(hip.stdout.trim());
    expect(h).toMatchObject({ method: 'score', status: 'ok', side: 'right', joint: 'hip', defaultMethodReason: 'hip' });
    const knee = run('estimate', bundledFile('c3d/Test_func_rknee.c3d'), '--reference', 'RTHI,RTHIB,RTHID', '--moving', 'RTIB,RTIBF,RTIBD,RANK', '--json');
    expect(knee.status, knee.stderr).toBe(0);
    const k = JSON.parse(knee.stdout.trim());
    expect(k).toMatchObject({ method: 'sara', joint: 'knee', side: 'right', directionConvention: 'subject-right', defaultMethodReason: 'knee' });
    expect(k.centreLandmarks).toEqual(['RKNE', 'RKNEM']);
  }, 60000);

  it('--landmarks moves the centre to the axis point nearest the landmark; --side is reported as the user\'s', () => {
    const K = bundledFile('c3d/Test_func_rknee.c3d');
    const base = ['estimate', K, '--reference', 'RTHI,RTHIB,RTHID', '--moving', 'RTIB,RTIBF,RTIBD,RANK', '--method', 'sara', '--json'];
    const a = JSON.parse(run(...base, '--landmarks', 'RKNE').stdout.trim());
    const b = JSON.parse(run(...base, '--landmarks', 'RKNEM', '--side', 'right').stdout.trim());
    expect(a.centreLandmarks).toEqual(['RKNE']);
    expect(b.centreLandmarks).toEqual(['RKNEM']);
    expect(b.sideSource).toBe('user');
    // The two points lie on the same axis, about a knee's width (80-130 mm) apart.
    const d = Math.hypot(...a.axis.reference.point.map((v, i) => v - b.axis.reference.point[i]));
    expect(d).toBeGreaterThan(60);
    expect(d).toBeLessThan(150);
    const bad = run(...base, '--side', 'up');
    expect(bad.status).toBe(2);
    expect(bad.stderr).toMatch(/--side must be one of left\|right/);
  }, 60000);

  it('segments prints side, joint and default method', () => {
    const r = run('segments', RHIP);
    expect(r.status, r.stderr).toBe(0);
    expect(r.stdout).toMatch(/side right \(labels\), joint hip \(labels\), default method fused \(score with the anatomical prior\)/);
    const j = JSON.parse(run('segments', RHIP, '--json').stdout);
    expect(j).toMatchObject({ side: 'right', joint: 'hip', defaultMethod: 'fused', functionalMethod: 'score' });
  }, 60000);
});
