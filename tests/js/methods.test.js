// The method registry crosses once: the core's table (wasm/core/estimators/method_registry.cpp),
// written by the native build into web/src/generated/methods.json, is what every JS list reads.
// The committed file must equal what the wasm module's bound methods() reports, line for line.
import { describe, it, expect, beforeAll } from 'vitest';
import { readFileSync } from 'node:fs';
import * as jf from '../../web/src/lib/jointfit.js';
import { METHODS, AXIS_METHODS, CENTRE_METHODS, METHOD_NAMES, METHOD_COLOURS } from '../../web/src/lib/results.js';
import { METHODS as TEACH_METHODS } from '../../web/src/teach/methods.js';
import { OPTIONS } from '../../web/cli/options.mjs';

const committed = JSON.parse(readFileSync(new URL('../../web/src/generated/methods.json', import.meta.url), 'utf8'));

let M;
beforeAll(async () => { M = await jf.loadModule(); });

describe('method registry', () => {
  it('the committed methods.json equals the bound methods() of the wasm module', () => {
    const bound = M.methods().map((m) => ({ ...m }));
    expect(committed).toEqual(bound);
    expect(bound.length).toBe(15);  // the survey's ten axis methods, four centre methods, fused
  });

  it('gives every method a distinct id and a distinct #rrggbb colour', () => {
    expect(new Set(committed.map((m) => m.id)).size).toBe(committed.length);
    expect(new Set(committed.map((m) => m.colour)).size).toBe(committed.length);
    for (const m of committed) expect(m.colour, m.id).toMatch(/^#[0-9a-f]{6}$/);
  });

  it('is the only list: results.js, teaching mode and the CLI derive theirs from it', () => {
    expect(METHODS).toEqual(committed);
    expect(AXIS_METHODS).toEqual(committed.filter((m) => m.kind === 'axis').map((m) => m.id));
    expect(CENTRE_METHODS).toEqual(committed.filter((m) => m.kind === 'centre').map((m) => m.id));
    for (const m of committed) {
      expect(METHOD_NAMES[m.id]).toBe(m.name);
      expect(METHOD_COLOURS[m.id]).toBe(m.colour);
    }
    expect(TEACH_METHODS.map((m) => [m.id, m.short, m.colour, m.group]))
      .toEqual(committed.filter((m) => m.kind === 'axis').map((m) => [m.id, m.short, m.colour, m.family === 'fit' ? 'fitting' : 'transformation']));
    const method = OPTIONS.estimate.find((o) => o.name === 'method');
    expect(method.values.slice(0, committed.length)).toEqual(committed.map((m) => m.id));
  });

  it('the fits are exactly the methods that need the moving markers', () => {
    for (const m of committed) expect(m.needsMarkers, m.id).toBe(m.family === 'fit');
  });
});

// The core's thresholds the page applies too cross the same way (web/src/generated/limits.json).
describe('core limits', () => {
  const limits = JSON.parse(readFileSync(new URL('../../web/src/generated/limits.json', import.meta.url), 'utf8'));
  it('the committed limits.json equals the bound limits() of the wasm module', () => {
    expect(limits).toEqual({ ...M.limits() });
    expect(limits.longTrialFrames).toBe(20000);
  });

  it('the page stages its answer by that threshold, and keeps no number of its own', () => {
    const page = readFileSync(new URL('../../web/src/app/panels/estimate.js', import.meta.url), 'utf8');
    expect(page).toMatch(/STAGED_FRAMES = LIMITS\.longTrialFrames/);
    expect(page).not.toMatch(/\b20000\b|\b20 000\b/);
  });
});
