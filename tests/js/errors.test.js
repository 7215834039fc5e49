// One list of error codes (wasm/core/util/error_codes.h): the committed error-codes.json equals
// the wasm module's bound errorCodes(), and every code the JavaScript side writes is in it.
import { describe, it, expect, beforeAll } from 'vitest';
import { readFileSync, readdirSync, statSync } from 'node:fs';
import { join } from 'node:path';
import * as jf from '../../web/src/lib/jointfit.js';
import { ERROR_CODES } from '../../web/src/lib/errors.js';

const committed = JSON.parse(readFileSync(new URL('../../web/src/generated/error-codes.json', import.meta.url), 'utf8'));
const listed = new Set(committed.map((e) => e.code));

function sources(dir) {
  const out = [];
  for (const name of readdirSync(dir)) {
    const p = join(dir, name);
    if (statSync(p).isDirectory()) { if (name !== 'generated' && name !== 'wasm') out.push(...sources(p)); }
    else if (/\.(m?js)$/.test(name)) out.push(p);
  }
  return out;
}

let M;
beforeAll(async () => { M = await jf.loadModule(); });

describe('error codes', () => {
  it('the committed error-codes.json equals the bound errorCodes() of the wasm module', () => {
    expect(committed).toEqual(M.errorCodes().map((e) => ({ ...e })));
    expect(ERROR_CODES).toEqual(committed);
    expect(listed.size).toBe(committed.length);
  });

  it('lists every code written in web/ (library, worker, CLI, app, teaching mode)', () => {
    const patterns = [/code: '([a-z][a-z0-9-]*)'/g, /\bfail(?:ure)?\('([a-z][a-z0-9-]*)'/g, /\.code === '([a-z][a-z0-9-]*)'/g, /\.status = '([a-z][a-z0-9-]*)'/g];
    const found = new Map();
    for (const file of [...sources('web/src'), ...sources('web/cli')]) {
      const text = readFileSync(file, 'utf8');
      for (const re of patterns) for (const m of text.matchAll(re)) found.set(m[1], file);
    }
    expect(found.size).toBeGreaterThan(4);  // the scan sees the codes ('invalid-input', 'internal', ...)
    for (const [code, file] of found) expect(listed.has(code), `${code} (${file})`).toBe(true);
  });

  it('reserves internal for traps: the module reports a caught bad request as invalid-input, never internal', async () => {
    const r = await jf.simulate({ scenario: 'C' });
    expect(r.ok).toBe(false);
    expect(r.error.code).toBe('invalid-input');
    expect(r.error.message).toMatch(/scenario must be A or B/);
    const noise = await jf.simulate({ noise: 'colective' });
    expect(noise.error.code).toBe('invalid-input');
  });
});
