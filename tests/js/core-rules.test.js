// The core's rules the JavaScript side applies without a copy of them: the method when none is
// asked for (analysis/segments.h functionalMethodFor), the virtual markers' labels
// (analysis/virtual_markers.h) and the reproduction CSV (simulation/reproduction.h), each
// checking its input like every other bound call.
import { describe, it, expect } from 'vitest';
import * as jf from '../../web/src/lib/jointfit.js';

const value = (r) => {
  expect(r.ok, r.error?.message).toBe(true);
  return r.value;
};
const invalid = (r, message = /./) => {
  expect(r.ok).toBe(false);
  expect(r.error.code).toBe('invalid-input');
  expect(r.error.message).toMatch(message);
};

describe('the default method', () => {
  it('follows the joint, then the hinge-or-ball reading', async () => {
    expect(value(await jf.defaultMethod('hip', 'hinge'))).toEqual({ method: 'score', reason: 'hip' });
    expect(value(await jf.defaultMethod('wrist'))).toEqual({ method: 'score', reason: 'wrist' });
    expect(value(await jf.defaultMethod('elbow', 'ball'))).toEqual({ method: 'sara', reason: 'elbow' });
    expect(value(await jf.defaultMethod(null, 'ball'))).toEqual({ method: 'score', reason: 'ball-like motion' });
    expect(value(await jf.defaultMethod(null, 'hinge'))).toEqual({ method: 'sara', reason: 'hinge-like motion' });
    expect(value(await jf.defaultMethod(null, 'unclear'))).toEqual({ method: 'sara', reason: 'no joint named and the motion is not ball-like' });
    expect(value(await jf.defaultMethod(null))).toEqual({ method: 'sara', reason: 'no joint named and the motion is not ball-like' });
  });
  it('refuses what it cannot read', async () => {
    invalid(await jf.defaultMethod('thumb'), /joint must be/);
    invalid(await jf.defaultMethod(null, 'wobbly'), /jointKind must be/);
    invalid(await jf.defaultMethod(3), /must be a string/);
    const M = await jf.loadModule();
    invalid(M.defaultMethod(undefined));
  });
});

describe('virtual-marker labels', () => {
  it('are the core\'s defaults, or the given ones, with the moving copies after them', async () => {
    expect(value(await jf.virtualLabels({ kind: 'axis', side: 'right', joint: 'knee' }))).toEqual(['RKJC', 'RKAX_LAT', 'RKAX_MED']);
    expect(value(await jf.virtualLabels({ kind: 'centre', side: 'left', joint: 'hip' }))).toEqual(['LHJC']);
    expect(value(await jf.virtualLabels({ kind: 'centre', side: null, joint: null }))).toEqual(['JC1']);
    expect(value(await jf.virtualLabels({ kind: 'axis', side: 'left', joint: null, movingCopy: true })))
      .toEqual(['LJC1', 'LJC1_AX_LAT', 'LJC1_AX_MED', 'LJC1_MOV', 'LJC1_AX_LAT_MOV', 'LJC1_AX_MED_MOV']);
    expect(value(await jf.virtualLabels({ kind: 'centre', side: 'right', joint: 'shoulder', labels: ['SJC'], movingCopy: true }))).toEqual(['SJC', 'SJC_MOV']);
  });
  it('refuses what it cannot read', async () => {
    invalid(await jf.virtualLabels({ kind: 'line' }), /kind must be axis or centre/);
    invalid(await jf.virtualLabels({ kind: 'axis', labels: ['A', 'B'] }), /an axis needs 3 labels/);
    invalid(await jf.virtualLabels({ kind: 'axis', side: 'up' }), /side must be left or right/);
    invalid(await jf.virtualLabels({ kind: 'axis', joint: 'thumb' }), /joint must be/);
    invalid(await jf.virtualLabels({ kind: 'centre', labels: 'RKJC' }), /labels must be an array/);
    invalid(await jf.virtualLabels({ kind: 'centre', movingCopy: 'yes' }), /movingCopy/);
    invalid(await jf.virtualLabels(null));
  });
});

describe('the reproduction CSV', () => {
  const row = { scenario: 'A', noise: 'independent', romDeg: 7.5, method: 'sara', rmsCm: 0.000123456789, trials: 30, failures: 0, rmsAllCm: 1.23456789e-5, medianCm: 123456789 };
  it('writes printf %g as the native program does: exponents, inf and nan', async () => {
    const csv = value(await jf.reproductionCsv([row, { ...row, scenario: 'B', noise: 'combined', romDeg: 90, method: 'score', rmsCm: NaN, failures: 30, rmsAllCm: Infinity, medianCm: -Infinity }]));
    expect(csv).toBe('scenario,noise,rom_deg,method,rms_cm,n_trials,failures,rms_all_cm,median_cm\n' +
      'A,independent,7.5,sara,0.000123457,30,0,1.23457e-05,1.23457e+08\n' +
      'B,combined,90,score,nan,30,30,inf,-inf\n');
    expect(value(await jf.reproductionCsv([]))).toBe('scenario,noise,rom_deg,method,rms_cm,n_trials,failures,rms_all_cm,median_cm\n');
  });
  it('refuses rows it cannot read', async () => {
    invalid(await jf.reproductionCsv('rows'), /array of rows/);
    invalid(await jf.reproductionCsv([{ ...row, scenario: 'C' }]), /row 0: scenario/);
    invalid(await jf.reproductionCsv([row, { ...row, noise: 'loud' }]), /row 1: noise/);
    invalid(await jf.reproductionCsv([{ ...row, method: 'magic' }]), /unknown method/);
    invalid(await jf.reproductionCsv([{ ...row, rmsCm: '1' }]), /rmsCm must be a number/);
    invalid(await jf.reproductionCsv([{ ...row, trials: 1.5 }]), /whole numbers/);
    invalid(await jf.reproductionCsv([{ ...row, failures: 31 }]), /whole numbers/);
    invalid(await jf.reproductionCsv([null]), /not an object/);
  });
});
