// One rule places a result in the lab at a frame (web/src/lib/placement.js, used by the page and
// the viewer): it must give what the core reports at its frame (estimators/estimate.cpp labAxisAt
// / labCentreAt), for axes and centres, on a real knee trial.
import { describe, it, expect } from 'vitest';
import { readFileSync } from 'node:fs';
import * as jf from '../../web/src/lib/jointfit.js';
import { labAt, slideToMidpoint } from '../../web/src/lib/placement.js';
import { bundledFile } from './support/data.js';

const KNEE = bundledFile('c3d/right_knee.c3d');

describe('lab placement', () => {
  it('equals the core\'s lab axis and centre at the frame the core reports, at several frames', async () => {
    const trial = (await jf.readTrial(new Uint8Array(readFileSync(KNEE)), 'right_knee.c3d')).value.trial;
    const seg = { reference: ['RTHI1', 'RTHI2', 'RTHI3'], moving: ['RLEG1', 'RLEG2', 'RLEG3'], method: ['sara', 'score'], perFrame: true };
    for (const k of [0, 300, 700]) {
      const r = await jf.estimate(trial, { ...seg, atFrame: trial.firstFrame + k });
      expect(r.ok).toBe(true);
      const [sara, score] = r.value.results;
      const i = sara.axis.lab.frame - trial.firstFrame;  // trial frame index of the reported frame
      expect(i).toBe(k);
      const a = labAt(sara, r.value, i);
      for (let k = 0; k < 3; k++) {
        expect(a.point[k]).toBeCloseTo(sara.axis.lab.point[k], 6);
        expect(a.direction[k]).toBeCloseTo(sara.axis.lab.direction[k], 9);
      }
      const c = labAt(score, r.value, i);
      for (let k = 0; k < 3; k++) expect(c.centre[k]).toBeCloseTo(score.centre.lab[k], 6);
    }
  });

  it('slides a reference-frame line to the midpoint of the two origins, and has no answer without both poses', () => {
    const I = [1, 0, 0, 0, 1, 0, 0, 0, 1];
    const ref = Float64Array.from([...I, 0, 0, 0, ...I, 0, 0, 0]);
    const mov = Float64Array.from([...I, 10, 20, 30, ...new Array(12).fill(NaN)]);
    // Line along x through (0, 5, 0): nearest point to the midpoint (5, 10, 15) is at x = 5.
    expect(slideToMidpoint({ point: [0, 5, 0], direction: [2, 0, 0] }, ref, mov, 0)).toBeCloseTo(2.5, 12);
    expect(slideToMidpoint({ point: [0, 5, 0], direction: [1, 0, 0] }, ref, mov, 1)).toBe(null);
  });
});
