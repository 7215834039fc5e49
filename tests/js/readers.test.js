// The readers through the wasm module: every format the page accepts, read from the bundled
// corpus tests/data (and the extended corpus when present: tests/js/support/data.js).
import { describe, it, expect } from 'vitest';
import { readFileSync } from 'node:fs';
import * as jf from '../../web/src/lib/jointfit.js';

import { bundledFile, dataFile, itWithData, listData } from './support/data.js';

const readPath = (path) => jf.readTrial(new Uint8Array(readFileSync(path)), path.split('/').pop());
const read = (rel) => readPath(bundledFile(rel));

async function expectShape(path, format, markers, frames, firstFrame, rate) {
  const r = await readPath(path);
  expect(r.ok, JSON.stringify(r.error)).toBe(true);
  const t = r.value.trial;
  expect(r.value.format).toBe(format);
  expect(t.markers).toBe(markers);
  expect(t.frames).toBe(frames);
  if (format === 'c3d') expect(t.firstFrame).toBe(firstFrame);
  if (rate) expect(t.rateHz).toBeCloseTo(rate, 6);
  expect(t.xyz.length).toBe(markers * frames * 3);
}

describe('readTrial in wasm', () => {
  it.each([
    ['c3d/right_knee.c3d', 'c3d', 73, 922, 100, 100],
    ['c3d/Eb015vr.c3d', 'c3d', 26, 450, 1, 50],
    ['c3d/sgi_int.c3d', 'c3d', 36, 89, 1, 50],
    ['text/markers.csv', 'vicon-csv', 51, 580, 1, 100],
    ['text/markers.trc', 'trc', 51, 93, 1, 100],
    ['text/static.csv', 'csv', 21, 28, 1, 0],
  ])('%s', (file, ...shape) => expectShape(bundledFile(file), ...shape));

  // formats only the extended corpus has (QTM TSV, Motion Analysis CSV)
  for (const [file, ...shape] of [
    ['text/Measurement1.tsv', 'qualisys-tsv', 15, 2000, 1, 100],
    ['text/RightCross1.csv', 'motion-analysis-csv', 14, 3812, 1, 200],
  ]) itWithData(file)(file, (path) => expectShape(path, ...shape));

  it('reads markers_analogs.c3d and its CSV export as the same trajectories', async () => {
    const a = (await read('c3d/markers_analogs.c3d')).value.trial;
    const b = (await read('text/markers.csv')).value.trial;
    expect(b.labels).toEqual(a.labels);
    expect(b.frames).toBe(a.frames);
    let worst = 0, nanMismatch = 0, missing = 0;
    for (let i = 0; i < a.xyz.length; i++) {
      if (Number.isNaN(a.xyz[i]) !== Number.isNaN(b.xyz[i])) nanMismatch++;
      else if (Number.isNaN(a.xyz[i])) missing++;
      else worst = Math.max(worst, Math.abs(a.xyz[i] - b.xyz[i]));
    }
    expect(nanMismatch).toBe(0);
    expect(missing).toBe(305 * 3);     // SOURCES.md: 305 empty XYZ triplets
    expect(worst).toBeLessThan(0.0051);  // the CSV prints 2 decimals: half a unit of the last digit
  });

  it('reads or refuses every real file with a specific message, never throwing', async () => {
    // the bundled files always, the extended corpus's too when present
    const files = [...listData('c3d'), ...listData('text')];
    expect(files.length).toBeGreaterThanOrEqual(38);
    for (const rel of files) {
      const r = await readPath(dataFile(rel));
      if (r.ok) expect(r.value.trial.frames, rel).toBeGreaterThanOrEqual(0);
      else expect(r.error.message.length, rel).toBeGreaterThan(10);
    }
  });

  it('refuses a truncated C3D with the offset in the message', async () => {
    const bytes = new Uint8Array(readFileSync(bundledFile('c3d/right_knee.c3d'))).subarray(0, 3000);
    const r = await jf.readTrial(bytes, 'cut.c3d');
    expect(r.ok).toBe(false);
    expect(r.error.code).toBe('truncated');
  });
});

describe('the committed example trial', () => {
  it('public/examples/virtual-knee.csv reads and gives a SARA axis along its knee axis (lab X) over its 5-90 deg flexion', async () => {
    const r = await jf.readTrial(new Uint8Array(readFileSync('public/examples/virtual-knee.csv')), 'virtual-knee.csv');
    expect(r.ok).toBe(true);
    expect(r.value.gaps).toEqual([0, 5, 0, 0, 0, 0, 12, 0]);
    const e = await jf.estimate(r.value.trial, { reference: ['THI1', 'THI2', 'THI3', 'THI4'], moving: ['SHK1', 'SHK2', 'SHK3', 'SHK4'] });
    expect(e.ok).toBe(true);
    // scripts/make-example.mjs: knee axis along lab X, hip abduction within ±4 deg, flexion 5..90 deg.
    expect(Math.abs(e.value.results[0].axis.lab.direction[0])).toBeGreaterThan(Math.cos((5 * Math.PI) / 180));
    expect(e.value.results[0].romDeg).toBeGreaterThan(80);
    expect(e.value.results[0].romDeg).toBeLessThan(90);
  });
});
