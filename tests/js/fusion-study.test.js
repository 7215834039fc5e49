// Teaching mode's study of the fusion through the wasm module (lib/jointfit.js fusionStudy,
// core analysis/fusion_study.h) and the words the page builds from it (teach/fusion-study.js).
// The native suite (tests/native/fusion_study_test.cpp) checks the study's numbers against the
// truth; here: the binding returns the same figures as the native tool, rejects bad options with
// a reason, and "what to notice" says what the rows say.
import { describe, it, expect } from 'vitest';
import { existsSync } from 'node:fs';
import { spawnSync } from 'node:child_process';
import * as jf from '../../web/src/lib/jointfit.js';
import { defaultOf, rangeOf } from '../../web/src/lib/schema.js';
import { fusionNotice } from '../../web/src/teach/fusion-notice.js';

const REPRODUCE = 'build-native/jointfit_reproduce';

describe('fusion study binding', () => {
  it('sweeps the core’s RoMs and reports quartiles, weights and coverage per subject', async () => {
    const roms = await jf.fusionStudyRoms('hip');
    expect(roms.ok).toBe(true);
    expect(roms.value[0]).toBe(5);
    expect(roms.value.length).toBeGreaterThanOrEqual(5);
    const r = await jf.fusionStudy({ joint: 'hip', romDeg: 5, trials: 3, accuracyTrials: 10, seed: 4 });
    expect(r.ok).toBe(true);
    const v = r.value;
    expect(v.joint).toBe('hip');
    expect(v.scores).toHaveLength(3);
    expect(v.failures).toBe(0);
    for (const s of v.scores) {
      expect(s.message).toBe('');
      expect(s.anatomicalWeight).toBeGreaterThan(0);
      expect(s.anatomicalWeight).toBeLessThan(1);
    }
    const med = (xs) => [...xs].sort((a, b) => a - b)[1];
    expect(v.fusedMm.median).toBeCloseTo(med(v.scores.map((s) => s.fusedMm)), 9);
    expect(v.coverage).toBeCloseTo(v.scores.filter((s) => s.fusedMm <= s.fusedP95Mm).length / 3, 12);
  });

  it.skipIf(!existsSync(REPRODUCE))('gives the native tool’s figures (same seed, same subjects)', async () => {
    const out = spawnSync(REPRODUCE, ['--fusion', 'knee', '--trials', '3', '--seed', '7'], { encoding: 'utf8' });
    expect(out.status).toBe(0);
    const [head, ...lines] = out.stdout.trim().split('\n');
    const cols = head.split(',');
    const row = Object.fromEntries(cols.map((c, i) => [c, lines[0].split(',')[i]]));
    const r = await jf.fusionStudy({ joint: 'knee', romDeg: Number(row.rom_deg), trials: 3, seed: 7 });
    expect(r.ok).toBe(true);
    // %.4g in the CSV: four significant digits.
    const close = (a, b) => expect(Math.abs(a - Number(b))).toBeLessThanOrEqual(5e-4 * Math.abs(a) + 1e-9);
    close(r.value.functionalMm.median, row.functional_median_mm);
    close(r.value.anatomicalMm.median, row.anatomical_median_mm);
    close(r.value.fusedMm.median, row.fused_median_mm);
  });

  it('takes the schema\'s defaults and refuses just beyond its ranges', async () => {
    const r = await jf.fusionStudy({ trials: 1, accuracyTrials: 2, frames: rangeOf('fusionStudy', 'frames')[0] });
    expect(r.ok, r.error?.message).toBe(true);
    expect(r.value.joint).toBe(defaultOf('fusionStudy', 'joint'));
    expect(r.value.romDeg).toBe(defaultOf('fusionStudy', 'romDeg'));
    for (const key of ['trials', 'frames', 'accuracyTrials', 'artefactMm']) {
      const [lo, hi] = rangeOf('fusionStudy', key);
      for (const v of [lo - 1, hi + 1]) expect((await jf.fusionStudy({ [key]: v })).ok, `${key} ${v}`).toBe(false);
    }
    expect((await jf.fusionStudy({ romDeg: rangeOf('fusionStudy', 'romDeg')[1] + 1 })).ok).toBe(false);
  });

  it('rejects bad options with the reason', async () => {
    for (const [options, why] of [
      [{ joint: 'elbow' }, /joint must be knee or hip/],
      [{ joint: 'knees' }, /joint must be knee or hip/],
      [{ romDeg: 0 }, /romDeg/],
      [{ romDeg: Number.NaN }, /romDeg/],
      [{ trials: 0 }, /trials must be 1 to 200/],
      [{ trials: 1e6 }, /trials must be 1 to 200/],
      [{ frames: 10 }, /frames must be 50 to 5000/],
      [{ artefactMm: -1 }, /artefactMm/],
    ]) {
      const r = await jf.fusionStudy(options);
      expect(r.ok, JSON.stringify(options)).toBe(false);
      expect(r.error.code).toBe('invalid-input');
      expect(r.error.message).toMatch(why);
    }
    const r = await jf.fusionStudyRoms('ankle');
    expect(r.ok).toBe(false);
  });
});

describe('what to notice', () => {
  const q = (m) => ({ p25: m, median: m, p75: m });
  const row = (romDeg, f, a, u, w, coverage = 1) => ({ romDeg, trials: 10, failures: 0, functionalMm: q(f), anatomicalMm: q(a), fusedMm: q(u), anatomicalWeight: w, coverage });

  it('names the crossing, the worst ratio and the weights from the rows', () => {
    const text = fusionNotice('knee', [row(5, 20, 5, 5.5, 0.8), row(10, 12, 5, 4.9, 0.6, 0.9), row(20, 4, 5, 3.8, 0.4), row(45, 3, 5, 2.9, 0.2, 0.8)]);
    expect(text).toMatch(/the epicondyle line beats SARA up to 10° and SARA wins from 20°/);
    expect(text).toMatch(/within 1\.10× of the better of the two/);
    expect(text).toMatch(/better than both at 3 of 4/);
    expect(text).toMatch(/falls from 80 % at 5° to 20 % at 45°/);
    expect(text).toMatch(/covered the true error in 93 % of the 40 simulated subjects/);
  });

  it('says when one part wins throughout', () => {
    expect(fusionNotice('hip', [row(5, 60, 10, 9, 0.9), row(60, 12, 10, 8, 0.5)])).toMatch(/Harrington’s regression beats SCoRE at every RoM tried/);
    expect(fusionNotice('hip', [row(5, 6, 10, 5, 0.4)])).toMatch(/SCoRE beats Harrington’s regression at every RoM tried/);
    expect(fusionNotice('knee', [])).toBe('');
  });
});
