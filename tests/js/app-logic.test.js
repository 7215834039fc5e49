// The page's plain-JS pieces: geometry between methods, the hinge reading, the report, the up
// axis of a file, and the store's events.
import { describe, it, expect } from 'vitest';
import { axisAngleDeg, lineDistanceMm, resultDistanceMm, hingeReading, textReport, csvRow, CSV_HEADER, jsonResult, parseFrameRange } from '../../web/src/lib/results.js';
import { guessUpAxis, upSign } from '../../web/src/viewer/viewer.js';
import { Store } from '../../web/src/app/store.js';

describe('geometry between methods', () => {
  it('measures the angle between axes without regard to their sign', () => {
    expect(axisAngleDeg([1, 0, 0], [-1, 0, 0])).toBeCloseTo(0, 12);
    expect(axisAngleDeg([1, 0, 0], [0, 2, 0])).toBeCloseTo(90, 12);
    expect(axisAngleDeg([1, 0, 0], [1, 1, 0])).toBeCloseTo(45, 12);
    // atan2, as the core: a 1e-9 rad angle is 5.73e-8 degrees, where acos of the dot product gives 0.
    expect(axisAngleDeg([1, 0, 0], [1, 1e-9, 0])).toBeCloseTo((1e-9 * 180) / Math.PI, 20);
  });
  it('gives the common-perpendicular distance of skew lines and the separation of parallel ones', () => {
    expect(lineDistanceMm({ point: [0, 0, 0], direction: [1, 0, 0] }, { point: [5, 3, 7], direction: [0, 0, 1] })).toBeCloseTo(3, 12);
    expect(lineDistanceMm({ point: [0, 0, 0], direction: [1, 0, 0] }, { point: [9, 3, 4], direction: [-2, 0, 0] })).toBeCloseTo(5, 12);
    expect(resultDistanceMm({ centre: { lab: [0, 4, 0] } }, { axis: { lab: { point: [7, 0, 0], direction: [1, 0, 0] } } })).toBeCloseTo(4, 12);
    expect(resultDistanceMm({ centre: { lab: [1, 2, 2] } }, { centre: { lab: [0, 0, 0] } })).toBeCloseTo(3, 12);
  });
});

describe('words for the numbers', () => {
  it('reads the SARA singular values as hinge, unclear, or ball', () => {
    // The page's words are the core's (jointReading), not a cut-off of its own.
    const reading = (kind, words) => ({ jointReading: { kind, ratio: 0.4, expectedHingeRatio: 0.38, words } });
    expect(hingeReading(reading('hinge', 'sigma6/sigma5 = 0.40; a perfect hinge gives 0.38'))).toBe('Hinge: sigma6/sigma5 = 0.40; a perfect hinge gives 0.38.');
    expect(hingeReading(reading('ball', 'x'))).toMatch(/^Ball joint: x/);
    expect(hingeReading(reading('unclear', 'y'))).toMatch(/^Unclear: y/);
    expect(hingeReading({ singularValues: [9, 8, 7, 0.1, 0.09, 0.08] })).toBe('');
    expect(hingeReading(undefined)).toBe('');
  });
  it('writes a notebook report with each method, its frames and warnings', () => {
    const analysis = {
      framesUsed: 120, atFrame: 7, motion: { romDeg: 61.25 },
      results: [
        { method: 'sara', status: 'ok', romDeg: 61.25, framesUsed: 120, residualRmsMm: 1.5, warnings: ['w1'],
          axis: { lab: { point: [1, 2, 3], direction: [0, 0, 1] }, reference: { point: [4, 5, 6], direction: [0, 1, 0] }, moving: { point: [7, 8, 9], direction: [1, 0, 0] } },
          bootstrap: { coneHalfAngleDeg: 1.234, pointSpreadMm: 2.5 } },
        { method: 'cylinder', status: 'not-converged', message: 'no convergence', warnings: [] },
      ],
    };
    const text = textReport(analysis, { file: 'a.c3d', reference: ['A', 'B', 'C'], moving: ['D', 'E', 'F'], when: 'now' });
    expect(text).toContain('file: a.c3d');
    expect(text).toContain('reference segment: A, B, C');
    expect(text).toContain('SARA: axis through (1.0, 2.0, 3.0) along (0.0000, 0.0000, 1.0000); RoM 61.3°, 120 frames, residual 1.50 mm, 95% cone 1.23° / 2.5 mm');
    expect(text).toContain('in the reference frame: (4.0, 5.0, 6.0) along (0.0000, 1.0000, 0.0000)');
    expect(text).toContain('    warning: w1');
    expect(text).toContain('cylinder axis fit: no answer — no convergence [not-converged]');
  });
  it('writes one CSV row per result with as many fields as the header', () => {
    const r = { method: 'score', kind: 'centre', status: 'ok', framesUsed: 3, warnings: ['a "quoted" one'], romDeg: 40, secondaryRomDeg: 1,
      centre: { lab: [1, 2, 3], frame: 5, reference: [4, 5, 6], moving: [7, 8, 9] }, singularValues: [], residualRmsMm: 0.5 };
    const row = csvRow(jsonResult('f.c3d', r));
    expect(row.split(',').length).toBe(CSV_HEADER.split(',').length);
    expect(row).toMatch(/^f\.c3d,score,ok,5,1,2,3,,,,4,5,6,,,,7,8,9,,,,40,3,0\.5,,,"a 'quoted' one"$/);
  });
});

describe('the up axis of a file', () => {
  const trial = (spread) => {
    const xyz = new Float64Array(2 * 2 * 3);
    xyz.set([0, 0, 0, 100, spread[0], spread[1], 0, 0, 0, 100, spread[0], spread[1]]);
    return { xyz, frames: 2, markers: 2 };
  };
  it('follows the format convention: TRC and OptiTrack Y up, C3D and Qualisys Z up', () => {
    expect(guessUpAxis(trial([10, 900]), 'trc')).toBe('y');
    expect(guessUpAxis(trial([900, 10]), 'optitrack-csv')).toBe('y');
    expect(guessUpAxis(trial([900, 10]), 'c3d')).toBe('z');
    expect(guessUpAxis(trial([900, 10]), 'qualisys-tsv')).toBe('z');
  });
  it('takes the longer of Y and Z for a bare CSV', () => {
    expect(guessUpAxis(trial([900, 10]), 'csv')).toBe('y');
    expect(guessUpAxis(trial([10, 900]), 'csv')).toBe('z');
  });
});

describe('the sign of up', () => {
  // Two markers per segment, one frame: reference at height h, moving at 0 (along Y or Z).
  const trial = (axis, h) => {
    const k = axis === 'y' ? 1 : 2;
    const xyz = new Float64Array(4 * 3);
    for (const m of [0, 1]) xyz[m * 3 + k] = h;
    return { xyz, frames: 1, markers: 4 };
  };
  it('puts the reference (proximal) segment above the moving one, for +Z, -Z (as in some C3D files), +Y and -Y', () => {
    expect(upSign(trial('z', 400), 'z', [0, 1], [2, 3])).toBe(1);
    expect(upSign(trial('z', -400), 'z', [0, 1], [2, 3])).toBe(-1);
    expect(upSign(trial('y', 400), 'y', [0, 1], [2, 3])).toBe(1);
    expect(upSign(trial('y', -400), 'y', [0, 1], [2, 3])).toBe(-1);
  });
  it('keeps +1 until both segments are chosen', () => {
    expect(upSign(trial('z', -400), 'z', [], [2, 3])).toBe(1);
  });
});

describe('the store', () => {
  it('announces each change once and clamps the frame to the trial', () => {
    const s = new Store();
    const seen = [];
    for (const e of ['trialLoaded', 'segmentsChanged', 'frameChanged', 'resultReady']) s.on(e, () => seen.push(e));
    s.setRecording({ trial: { frames: 10 } }, null);
    s.setSegments(['a'], ['b']);
    s.setFrame(99);
    s.setFrame(99);
    expect(s.frame).toBe(9);
    s.setAnalysis({}, {});
    expect(seen).toEqual(['trialLoaded', 'segmentsChanged', 'frameChanged', 'resultReady']);
  });
});

describe('the store: every page state change is an event', () => {
  it('announces the range, the highlight, the methods shown and the session', () => {
    const s = new Store();
    const seen = [];
    for (const e of ['rangeChanged', 'highlightChanged', 'methodsShownChanged', 'sessionChanged']) s.on(e, () => seen.push(e));
    s.setRange([10, 20]);
    s.setHighlight('att');
    s.setMethodShown('att', false);
    expect(s.hidden.has('att')).toBe(true);
    s.setMethodShown('att', true);
    expect(s.hidden.has('att')).toBe(false);
    s.setSession({ files: ['a.c3d'] });
    expect([s.range, s.highlight, s.session.files]).toEqual([[10, 20], 'att', ['a.c3d']]);
    expect(seen).toEqual(['rangeChanged', 'highlightChanged', 'methodsShownChanged', 'methodsShownChanged', 'sessionChanged']);
  });
  it('parses a typed frame range the one way the library does', () => {
    expect(parseFrameRange(' 12 - 40 ')).toEqual([12, 40]);
    expect(parseFrameRange('12')).toBeNull();
    expect(parseFrameRange('a-b')).toBeNull();
  });
});
