// The option contract (web/src/generated/schema.json, written by wasm/tools/native_registry_json.cpp):
// it agrees with the module's own answers (defaults, ranges, names), its TypeScript unions and
// enums.json come from the same lists, and no hand-written file under web/ spells an option value
// of its own: each reads the value from the schema (web/src/lib/schema.js) or enums.json.
import { describe, it, expect, beforeAll } from 'vitest';
import { readFileSync, readdirSync, statSync } from 'node:fs';
import { join, relative } from 'node:path';
import * as jf from '../../web/src/lib/jointfit.js';
import { SCHEMA, VALUE, VALUES, optionSpec, rangeOf, checkOption } from '../../web/src/lib/schema.js';
import { OPTIONS } from '../../web/cli/options.mjs';

const read = (p) => readFileSync(new URL(`../../${p}`, import.meta.url), 'utf8');
const ENUMS = JSON.parse(read('web/src/generated/enums.json'));
const METHOD_IDS = new Set(JSON.parse(read('web/src/generated/methods.json')).map((m) => m.id));

let M;
beforeAll(async () => { M = await jf.loadModule(); });

describe('the schema', () => {
  it('lists every enum as enums.json does, each value under its constant name', () => {
    expect(Object.keys(SCHEMA.enums)).toEqual(Object.keys(ENUMS));
    for (const [name, values] of Object.entries(ENUMS)) {
      expect(VALUES[name]).toEqual(values);
      expect(Object.values(VALUE[name])).toEqual(values);
    }
    expect(VALUE.schwartzOrigin.ReferenceCentroid).toBe(ENUMS.schwartzOrigin[2]);
    expect(VALUE.angleLaw.OneSided).toBe(ENUMS.angleLaw[1]);
  });

  it('gives every option a known type, every enum option a known enum and a default among its values', () => {
    for (const [call, options] of Object.entries(SCHEMA.calls))
      for (const [key, s] of Object.entries(options)) {
        expect(['integer', 'number', 'boolean', 'enum', 'string', 'indices', 'methods', 'file'], `${call}.${key}`).toContain(s.type);
        if (s.type !== 'enum') continue;
        expect(VALUES[s.enum], `${call}.${key}`).toBeDefined();
        if (s.default != null) expect(VALUES[s.enum], `${call}.${key}`).toContain(s.default);
      }
  });

  it('options.d.ts spells the same unions, and jointfit.d.mts imports them instead of its own', () => {
    const dts = read('web/src/generated/options.d.ts');
    for (const [name, values] of Object.entries(ENUMS)) {
      const type = name[0].toUpperCase() + name.slice(1);
      expect(dts).toContain(`export type ${type} = ${values.map((v) => `'${v}'`).join(' | ')};`);
    }
    expect(read('web/src/wasm/jointfit.d.mts')).toMatch(/from '\.\.\/generated\/options\.d\.ts'/);
  });
});

describe('the module keeps to the schema', () => {
  const seg = (sim) => ({ reference: Array.from(sim.reference), moving: Array.from(sim.moving) });

  it('simulate: its defaults, each end of its ranges, every enum value and no other', async () => {
    const sim = (await jf.simulate({})).value;
    expect(sim.trial.frames).toBe(optionSpec('simulate', 'frames').default);
    expect(sim.trial.labels).toHaveLength(8);
    for (const key of ['frames', 'romDeg', 'noiseSdMm']) {
      const [lo, hi] = rangeOf('simulate', key);
      const small = key === 'frames' ? { frames: lo } : { frames: 10, [key]: lo };
      expect((await jf.simulate(small)).ok, `${key} = ${lo}`).toBe(true);
      expect((await jf.simulate({ frames: 10, [key]: key === 'frames' ? lo - 1 : lo - 0.5 })).error?.code, `${key} below ${lo}`).toBe('invalid-input');
      expect((await jf.simulate({ frames: 10, [key]: key === 'frames' ? hi + 1 : hi + 0.5 })).error?.code, `${key} above ${hi}`).toBe('invalid-input');
      if (key !== 'frames') expect((await jf.simulate({ frames: 10, [key]: hi })).ok, `${key} = ${hi}`).toBe(true);
    }
    expect((await jf.simulate({ frames: 10, globalRotationDeg: rangeOf('simulate', 'globalRotationDeg')[0] - 1 })).error?.code).toBe('invalid-input');
    for (const key of ['scenario', 'noise', 'angleLaw', 'layout']) {
      for (const v of VALUES[optionSpec('simulate', key).enum]) expect((await jf.simulate({ frames: 10, [key]: v })).ok, `${key} ${v}`).toBe(true);
      expect((await jf.simulate({ frames: 10, [key]: 'sideways' })).error?.code, key).toBe('invalid-input');
    }
  });

  it('simulate gives the core\'s direction toward the moving cluster, at the angle law\'s mean angle', async () => {
    const rom = 60;
    const at = async (layout, angleLaw) => Array.from((await jf.simulate({ frames: 10, romDeg: rom, layout, angleLaw })).value.towardMoving);
    const close = (a, b) => a.forEach((x, i) => expect(x).toBeCloseTo(b[i], 12));
    close(await at(VALUE.layout.Opposite, VALUE.angleLaw.Symmetric), [0, -1, 0]);
    close(await at(VALUE.layout.Angled, VALUE.angleLaw.Symmetric), [1, 0, 0]);
    const a = (rom / 2) * (Math.PI / 180);
    close(await at(VALUE.layout.Angled, VALUE.angleLaw.OneSided), [Math.cos(a), Math.sin(a), 0]);
    close(await at(VALUE.layout.Opposite, VALUE.angleLaw.OneSided), [Math.sin(a), -Math.cos(a), 0]);
  });

  it('the grid and scoreInDesign: the same frames range, the planes\' range', async () => {
    const [lo] = rangeOf('reproduce', 'frames');
    expect(M.reproduceCell({ frames: lo - 1, trials: 1 }, 0, 0, 1).error?.code).toBe('invalid-input');
    expect(M.reproduceCell({ frames: lo, trials: 1 }, 0, 0, 1).ok).toBe(true);
    const sim = (await jf.simulate({ frames: 50, romDeg: 45 })).value;
    const est = (await jf.estimate(sim.trial, { ...seg(sim), method: 'sara' })).value;
    const axes = [est.results[0].axis.reference];
    const shape = est.poses.reference.shape, design = sim.referenceDesign;
    const [, hi] = rangeOf('scoreInDesign', 'planeOffsetMm');
    expect((await jf.scoreInDesign(shape, design, axes, hi)).ok).toBe(true);
    expect((await jf.scoreInDesign(shape, design, axes, hi + 1)).error?.code).toBe('invalid-input');
    expect((await jf.scoreInDesign(shape, design, axes, optionSpec('scoreInDesign', 'planeOffsetMm').exclusiveMin)).error?.code).toBe('invalid-input');
  });

  it('estimate: every value of its enum options is taken, any other refused', async () => {
    const sim = (await jf.simulate({ frames: 60, romDeg: 45 })).value;
    for (const key of ['fitStart', 'schwartzOrigin', 'bootstrapMode', 'artefactPrior']) {
      for (const v of VALUES[optionSpec('estimate', key).enum]) {
        const r = await jf.estimate(sim.trial, { ...seg(sim), method: 'sara', options: { [key]: v } });
        expect(r.ok, `${key} ${v}`).toBe(true);
      }
      const bad = await jf.estimate(sim.trial, { ...seg(sim), method: 'sara', options: { [key]: 'sideways' } });
      expect(bad.error?.code, key).toBe('invalid-input');
    }
  });

  it('checkOption words a refusal and accepts what the core accepts', () => {
    expect(checkOption('simulate', 'frames', optionSpec('simulate', 'frames').default)).toBeNull();
    expect(checkOption('simulate', 'frames', 2.5)).toMatch(/^frames must be a whole number from \d+ to \d+, got 2\.5$/);
    expect(checkOption('simulate', 'noise', 'pink')).toMatch(/^noise must be .* or .*, got "pink"$/);
    expect(checkOption('reproduce', 'planeOffsetMm', 0)).toMatch(/^planeOffsetMm must be a number in \(0, \d+\], got 0$/);
  });
});

describe('the CLI reads its bounds from the schema', () => {
  it('reproduce --trials, --planes-mm and the global motion carry the core\'s ranges', () => {
    const spec = (name) => OPTIONS.reproduce.find((o) => o.name === name);
    const [lo, hi] = rangeOf('reproduce', 'trials');
    expect(spec('trials')).toMatchObject({ min: lo, max: hi });
    expect(spec('planes-mm')).toMatchObject({ exclusiveMin: optionSpec('reproduce', 'planeOffsetMm').exclusiveMin, max: optionSpec('reproduce', 'planeOffsetMm').max });
    expect(spec('global-rotation').min).toBe(optionSpec('reproduce', 'globalRotationDeg').min);
  });
});

// An option value is written once, by the core. Hand-written files under web/ name a value through
// schema.js (VALUE.layout.Angled, VALUES.noise, defaultOf) or enums.json, never as a literal. The
// values checked are those no ordinary text or other identifier would use: every value of enums.json
// except a method id (methods.json: the method registry's own names, e.g. the algebraic fit) and the
// plain words below (scenario letters, sides, joints, and words such as "none" or "frames" that are
// every file's vocabulary).
const PLAIN = new Set(['A', 'B', 'best', 'joint', 'block', 'frames', 'left', 'right', 'knee', 'hip', 'ankle', 'shoulder', 'elbow', 'wrist', 'none', 'anatomical']);
const DISTINCTIVE = [...new Set(Object.values(ENUMS).flat())].filter((v) => !PLAIN.has(v) && !METHOD_IDS.has(v));

/** The hand-written sources under `dir`: not web/src/generated/, nor the built module web/src/wasm/jointfit.mjs. */
function handWritten(dir) {
  const out = [];
  for (const name of readdirSync(dir)) {
    const p = join(dir, name);
    if (statSync(p).isDirectory()) {
      if (name !== 'generated') out.push(...handWritten(p));
    } else if (/\.(m?js|m?ts|html|css)$/.test(name) && !p.endsWith(join('src', 'wasm', 'jointfit.mjs'))) out.push(p);
  }
  return out;
}

describe('no hand-written file under web/ spells an option value', () => {
  const root = new URL('../../', import.meta.url).pathname;
  const files = handWritten(join(root, 'web'));

  it('checks the distinctive values and the files that would hold them', () => {
    expect(DISTINCTIVE).toEqual(expect.arrayContaining(['reference-centroid', 'moving-centroid', 'midpoint', 'one-sided', 'symmetric',
      'opposite', 'angled', 'independent', 'collective', 'combined', 'typical', 'high']));
    for (const f of ['web/index.html', 'web/src/teach/teach.js', 'web/src/worker/live-trial.js', 'web/cli/options.mjs', 'web/src/wasm/jointfit.d.mts'])
      expect(files.map((p) => relative(root, p))).toContain(f);
  });

  it('as a string literal, an HTML attribute or an object key', () => {
    const found = [];
    for (const p of files) {
      const text = readFileSync(p, 'utf8');
      for (const v of DISTINCTIVE) {
        const e = v.replace(/[-]/g, '\\-');
        const re = new RegExp(`(['"\`])${e}\\1|[{,]\\s*${e}\\s*:`, 'g');
        for (const m of text.matchAll(re)) found.push(`${relative(root, p)}:${text.slice(0, m.index).split('\n').length}: ${m[0]}`);
      }
    }
    expect(found).toEqual([]);
  });
});
