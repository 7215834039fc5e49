// The jointfit command line on real files from ../shared/data.
import { describe, it, expect } from 'vitest';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, writeFileSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { bundledFile } from './support/data.js';

const DATA = '../shared/data';
const KNEE = `${DATA}/c3d/right_knee.c3d`;
const run = (...args) => spawnSync('node', ['web/cli/jointfit.mjs', ...args], { encoding: 'utf8', maxBuffer: 1 << 28 });
const SEG = ['--reference', 'RTHI1,RTHI2,RTHI3', '--moving', 'RLEG1,RLEG2,RLEG3'];

describe('jointfit CLI', () => {
  it('info describes a C3D file', () => {
    const r = run('info', KNEE, '--json');
    expect(r.status).toBe(0);
    const d = JSON.parse(r.stdout);
    expect(d.format).toBe('c3d');
    expect(d.markers).toBe(73);
    expect(d.frames).toBe(922);
    expect(d.firstFrame).toBe(100);
    expect(d.rateHz).toBe(100);
  });

  it('estimate --json gives the SARA knee axis with the documented fields', () => {
    const r = run('estimate', KNEE, ...SEG, '--method', 'sara', '--json', '--bootstrap', '50');
    expect(r.status, r.stderr).toBe(0);
    const o = JSON.parse(r.stdout.trim());
    expect(o).toMatchObject({ file: 'right_knee.c3d', method: 'sara', status: 'ok', units: 'mm', framesUsed: 922 });
    expect(o.axis.lab.frame).toBe(100);
    expect(o.axis.lab.point).toHaveLength(3);
    // A knee flexion axis is roughly medio-lateral: in this lab that is the y axis.
    expect(Math.abs(o.axis.lab.direction[1])).toBeGreaterThan(0.95);
    expect(o.romDeg).toBeGreaterThan(90);
    expect(o.singularValues[5] / o.singularValues[4]).toBeLessThan(0.3);
    expect(o.bootstrap.resamples).toBe(50);
    expect(o.bootstrap.coneHalfAngleDeg).toBeGreaterThan(0);
    expect(o.bootstrap.coneHalfAngleDeg).toBeLessThan(2);
  });

  it('--at-frame moves the lab axis with the thigh, and the local axes stay put', () => {
    const a = JSON.parse(run('estimate', KNEE, ...SEG, '--json').stdout);
    const b = JSON.parse(run('estimate', KNEE, ...SEG, '--json', '--at-frame', '600').stdout);
    expect(b.axis.lab.frame).toBe(600);
    expect(b.axis.reference).toEqual(a.axis.reference);
    const moved = Math.hypot(...a.axis.lab.point.map((x, i) => x - b.axis.lab.point[i]));
    expect(moved).toBeGreaterThan(1);
  });

  it('keeps going past a bad file, reports it specifically and exits non-zero', () => {
    const dir = mkdtempSync(join(tmpdir(), 'jf-'));
    const bad = join(dir, 'broken.c3d');
    writeFileSync(bad, readFileSync(KNEE).subarray(0, 700));
    const r = run('estimate', bad, KNEE, ...SEG, '--json');
    expect(r.status).toBe(1);
    expect(r.stderr).toMatch(/broken\.c3d: .+/);
    const lines = r.stdout.trim().split('\n').map((l) => JSON.parse(l));
    expect(lines).toHaveLength(1);
    expect(lines[0].file).toBe('right_knee.c3d');
    const missing = run('info', join(dir, 'nope.c3d'));
    expect(missing.status).toBe(1);
    expect(missing.stderr).toMatch(/no such file/);
  });

  it('names the knee epicondyle markers in the thigh as not rigid, and --drop-non-rigid re-estimates without them (Test_func_rknee)', () => {
    const file = bundledFile('c3d/Test_func_rknee.c3d');
    const seg = ['--reference', 'RTHI,RTHIB,RTHID,RKNE,RKNEM', '--moving', 'RTIB,RTIBF,RTIBD', '--method', 'sara'];
    const a = run('estimate', file, ...seg, '--json');
    expect(a.status, a.stderr).toBe(0);
    const o = JSON.parse(a.stdout.trim());
    expect(o.nonRigidMarkers.map((m) => m.label).sort()).toEqual(['RKNE', 'RKNEM']);
    for (const m of o.nonRigidMarkers) {
      expect(m.segment).toBe('reference');
      expect(m.relativeTo).toEqual(['RTHI', 'RTHIB', 'RTHID']);
      expect(m.rmsMm).toBeGreaterThan(3 * m.expectedRmsMm / 2);
    }
    expect(o.warnings.filter((w) => /^RKNEM? moves \d+\.\d mm RMS relative to RTHI,RTHIB,RTHID/.test(w))).toHaveLength(2);
    expect(a.stderr).toMatch(/RKNE \(reference\), RKNEM \(reference\) not rigid with their segment; --drop-non-rigid/);
    const text = run('estimate', file, ...seg);
    expect(text.stdout).toMatch(/warning: RKNE moves/);
    const b = run('estimate', file, ...seg, '--json', '--drop-non-rigid');
    expect(b.status, b.stderr).toBe(0);
    const d = JSON.parse(b.stdout.trim());
    expect(d.droppedMarkers.map((m) => m.label).sort()).toEqual(['RKNE', 'RKNEM']);
    expect(d.nonRigidMarkers).toEqual([]);
    expect(d.warnings.join()).not.toMatch(/RKNE/);
    expect(b.stderr).toMatch(/dropped RKNE \(reference\), RKNEM \(reference\)/);
    // The axis moves by several degrees (7.2 deg natively).
    const u = o.axis.lab.direction, v = d.axis.lab.direction;
    const deg = (Math.acos(Math.min(1, Math.abs(u[0] * v[0] + u[1] * v[1] + u[2] * v[2]))) * 180) / Math.PI;
    expect(deg).toBeGreaterThan(5);
    expect(deg).toBeLessThan(10);
  });

  it('names an unknown marker and suggests near matches', () => {
    const r = run('estimate', KNEE, '--reference', 'RTHI1,RTHI2,RTHX', '--moving', 'RLEG1,RLEG2,RLEG3');
    expect(r.status).toBe(1);
    expect(r.stderr).toMatch(/RTHX/);
  });

  it('segments suggests the right thigh and shank', () => {
    const r = run('segments', KNEE, '--json');
    expect(r.status, r.stderr).toBe(0);
    const s = JSON.parse(r.stdout);
    expect(s.reference.some((l) => l.startsWith('RTHI'))).toBe(true);
    expect(s.moving.some((l) => l.startsWith('RLEG'))).toBe(true);
  });

  it('convert writes CSV that reads back as the same trial', () => {
    const dir = mkdtempSync(join(tmpdir(), 'jf-'));
    const out = join(dir, 'knee.csv');
    expect(run('convert', KNEE, '--to', 'csv', '--out', out).status).toBe(0);
    const a = JSON.parse(run('info', KNEE, '--json').stdout);
    const b = JSON.parse(run('info', out, '--json').stdout);
    expect(b.frames).toBe(a.frames);
    expect(b.labels).toEqual(a.labels);
    expect(b.firstFrame).toBe(a.firstFrame);
    const ea = JSON.parse(run('estimate', KNEE, ...SEG, '--json').stdout);
    const eb = JSON.parse(run('estimate', out, ...SEG, '--json').stdout);
    for (let i = 0; i < 3; i++) expect(Math.abs(ea.axis.lab.point[i] - eb.axis.lab.point[i])).toBeLessThan(1e-3);
  });

  it('reproduce writes the grid CSV with the documented columns, equal to the native program', () => {
    const dir = mkdtempSync(join(tmpdir(), 'jf-'));
    const r = run('reproduce', '--trials', '3', '--seed', '4', '--out', join(dir, 'w.csv'));
    expect(r.status, r.stderr).toBe(0);
    const csv = readFileSync(join(dir, 'w.csv'), 'utf8').trim().split('\n');
    expect(csv[0]).toBe('scenario,noise,rom_deg,method,rms_cm,n_trials,failures');
    expect(csv).toHaveLength(1 + 36 * 10);
    const n = spawnSync('build-native/jointfit_reproduce', ['--trials', '3', '--seed', '4', '--out', join(dir, 'n.csv')]);
    expect(n.status).toBe(0);
    const native = readFileSync(join(dir, 'n.csv'), 'utf8').trim().split('\n');
    // Same rows and the same rms to the printed 6 significant digits, except the cylinder fit,
    // whose iterations on short arcs diverge chaotically (the last bit decides; golden.test.js).
    for (let i = 1; i < csv.length; i++) {
      const w = csv[i].split(','), v = native[i].split(',');
      expect(w.slice(0, 4)).toEqual(v.slice(0, 4));
      expect(w[5]).toEqual(v[5]);
      if (w[3] === 'cylinder') continue;
      expect(w[6]).toEqual(v[6]);
      expect(Math.abs(Number(w[4]) - Number(v[4]))).toBeLessThanOrEqual(1e-5 * Math.abs(Number(v[4])));
    }
  });
});
