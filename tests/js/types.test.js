// The hand-kept declarations (the module's jointfit.d.mts and the worker protocol) compile under
// strict TypeScript, and name what the module and the worker really expose.
import { describe, it, expect } from 'vitest';
import { spawnSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import createJointfit from '../../web/src/wasm/jointfit.mjs';
import { handle } from '../../web/src/worker/handlers.js';

describe('type declarations', () => {
  it('compile with tsc --strict', () => {
    const r = spawnSync('npx', ['tsc', '--noEmit', '--strict', 'web/src/worker/protocol.d.ts', 'web/src/wasm/jointfit.d.mts'], { encoding: 'utf8' });
    expect(r.stdout + r.stderr).toBe('');
    expect(r.status).toBe(0);
  });
  it('declare every bound function of the module', async () => {
    const M = await createJointfit();
    const dts = readFileSync('web/src/wasm/jointfit.d.mts', 'utf8');
    const declared = [...dts.matchAll(/^\s+(\w+)\(/gm)].map((m) => m[1]);
    for (const name of ['methods', 'errorCodes', 'readFile', 'analyse', 'simulate', 'scoreInDesign', 'reproductionGrid', 'reproduceCell', 'summariseCell', 'writeText', 'suggestSegments', 'memoryInUse', 'writeVirtualMarkers',
      'openTrial', 'releaseTrial', 'analyseKept', 'suggestSegmentsKept', 'writeTextKept', 'identityFromFileName', 'defaultMethod', 'virtualLabels', 'reproductionCsv']) {
      expect(typeof M[name]).toBe('function');
      expect(declared).toContain(name);
    }
  });
  it('list every request type the worker answers', async () => {
    const proto = readFileSync('web/src/worker/protocol.d.ts', 'utf8');
    const types = [...proto.matchAll(/^ {2}(\w+): \{ data:/gm)].map((m) => m[1]);
    expect(types.length).toBeGreaterThan(8);
    for (const t of types) {
      const step = await handle(t, {}).next();
      // Every declared type is known to the worker (bad data gives its own error, not "unknown").
      expect(JSON.stringify(step.value ?? {})).not.toMatch(/unknown worker request/);
    }
    expect((await handle('nonsense', {}).next()).value.error.message).toMatch(/unknown worker request/);
  });
});
