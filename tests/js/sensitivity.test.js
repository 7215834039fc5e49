// `jointfit reproduce --sensitivity` (web/cli/sensitivity.mjs): the table of the paper's §3
// statements over the open choices — its format, and its agreement with the cells it summarises
// (each verdict recomputed from the cells file; the cells equal `jointfit reproduce` with the
// variant's options). Tiny N: the verdicts at N = 2 are noise, but they must still be the
// checks of those cells. Also the new reproduce options' strict parsing and the CSV's rms_all_cm.
import { describe, it, expect, beforeAll } from 'vitest';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import {
  statements, variantsFor, variantLabel, variantArgs, verdicts, parseVerdictMatrix, parseCellsCsv, cellsCsv, DIMENSIONS,
} from '../../web/cli/sensitivity.mjs';

const run = (...args) => spawnSync('node', ['web/cli/jointfit.mjs', ...args], { encoding: 'utf8', maxBuffer: 1 << 28 });
const WORD = { agrees: 'holds', partly: 'partly', differs: 'fails' };
const TRIALS = 2, SEED = 5;
const FIXED = ['--fit-start', 'algebraic', '--angle-law', 'symmetric'];

describe('jointfit reproduce --sensitivity', () => {
  let dir, md, cells;
  beforeAll(() => {
    dir = mkdtempSync(join(tmpdir(), 'jf-sens-'));
    const r = run('reproduce', '--sensitivity', '--trials', String(TRIALS), '--seed', String(SEED), ...FIXED, '--out', join(dir, 's.md'));
    expect(r.status, r.stderr).toBe(0);
    md = readFileSync(join(dir, 's.md'), 'utf8');
    cells = readFileSync(join(dir, 's-cells.csv'), 'utf8');
  }, 600000);

  it('varies every choice not given on the command line: 2 x 2 x 3 x 2 in all, 4 here', () => {
    expect(variantsFor({})).toHaveLength(24);
    const v = variantsFor({ 'fit-start': 'algebraic', 'angle-law': 'symmetric' });
    expect(v.map(variantLabel)).toEqual(['opposite/symmetric/algebraic/10', 'opposite/symmetric/algebraic/80',
      'angled/symmetric/algebraic/10', 'angled/symmetric/algebraic/80']);
  });

  it('writes the command, a summary row per statement and a verdict matrix per variant', () => {
    const st = statements();
    expect(st.length).toBeGreaterThanOrEqual(15);  // 14 under the plots and the abstract's headline
    expect(md).toContain(`Command: \`jointfit reproduce --sensitivity --trials ${TRIALS} --seed ${SEED} --angle-law symmetric --fit-start algebraic --out ${join(dir, 's.md')}\``);
    expect(md).toContain('`s-cells.csv`');
    const summary = md.slice(md.indexOf('## Summary'), md.indexOf('## Verdicts per variant')).split('\n').filter((l) => /^\| \d+ \|/.test(l));
    expect(summary).toHaveLength(st.length);
    for (const line of summary) {
      const cols = line.split(/(?<!\\)\|/).slice(1, -1).map((c) => c.trim());
      expect(cols).toHaveLength(7);
      expect(cols[6]).toMatch(/^(robust|((layout|angle-law|fit-start|planes-mm) \d+\/\d+(, )?)+)$/);
    }
    const matrix = parseVerdictMatrix(md);
    expect([...matrix.keys()]).toEqual(variantsFor({ 'fit-start': 'algebraic', 'angle-law': 'symmetric' }).map(variantLabel));
    for (const row of matrix.values()) {
      expect(row).toHaveLength(st.length);
      for (const w of row) expect(['holds', 'partly', 'fails']).toContain(w);
    }
  });

  it('agrees with the cells it summarises: every verdict is the check of those cells', async () => {
    const matrix = parseVerdictMatrix(md);
    const parsed = parseCellsCsv(cells);
    expect(parsed).toHaveLength(4);
    for (const { variant, rows } of parsed) {
      expect(rows).toHaveLength(360);
      const words = verdicts(rows).map((v) => WORD[v.state]);
      expect(matrix.get(variantLabel(variant)), variantLabel(variant)).toEqual(words);
    }
    // The summary's counts follow from the matrix: "all 4" where a statement holds everywhere.
    const st = statements();
    const summary = md.slice(md.indexOf('## Summary'), md.indexOf('## Verdicts per variant')).split('\n').filter((l) => /^\| \d+ \|/.test(l));
    st.forEach((s, k) => {
      const holds = [...matrix.values()].filter((row) => row[k] === 'holds').length;
      const cols = summary[k].split(/(?<!\\)\|/).slice(1, -1).map((c) => c.trim());
      if (holds === 4) expect(cols[3]).toBe('all 4');
      else if (holds === 0) expect(cols[3]).toBe('–');
      else expect(cols[3]).toMatch(new RegExp(`\\(${holds}\\)$|/`));
    });
    // Round trip of the cells file.
    expect(await cellsCsv(parsed)).toBe(cells);
  });

  it('holds, for each variant, the grid `jointfit reproduce` computes with that variant\'s options', () => {
    const parsed = parseCellsCsv(cells);
    const v = parsed.find((p) => p.variant.layout === 'angled' && p.variant['planes-mm'] === 80);
    const r = run('reproduce', '--trials', String(TRIALS), '--seed', String(SEED), ...variantArgs(v.variant));
    expect(r.status, r.stderr).toBe(0);
    const prefix = DIMENSIONS.map((d) => v.variant[d.key]).join(',') + ',';
    const mine = cells.trim().split('\n').filter((l) => l.startsWith(prefix)).map((l) => l.slice(prefix.length));
    expect(mine).toEqual(r.stdout.trim().split('\n').slice(1));
  });
});

describe('the committed table (docs/sensitivity.md)', () => {
  it('is the checks of the committed cells, for all 24 variants, with its command', () => {
    const md = readFileSync('docs/sensitivity.md', 'utf8');
    expect(md).toMatch(/^Command: `jointfit reproduce --sensitivity --trials \d+ --seed \d+ --out docs\/sensitivity\.md`$/m);
    const matrix = parseVerdictMatrix(md);
    const parsed = parseCellsCsv(readFileSync('docs/sensitivity-cells.csv', 'utf8'));
    expect(parsed.map((p) => variantLabel(p.variant))).toEqual(variantsFor({}).map(variantLabel));
    for (const { variant, rows } of parsed) expect(matrix.get(variantLabel(variant)), variantLabel(variant)).toEqual(verdicts(rows).map((v) => WORD[v.state]));
  });
});

describe('jointfit reproduce: the open choices', () => {
  it('refuses unknown names and bad plane offsets with exit 2', () => {
    const bad = run('reproduce', '--trials', '1', '--layout', 'sideways');
    expect(bad.status).toBe(2);
    expect(bad.stderr).toMatch(/--layout must be one of opposite\|angled, got "sideways"/);
    const law = run('reproduce', '--trials', '1', '--angle-law', 'onesided');
    expect(law.status).toBe(2);
    expect(law.stderr).toMatch(/--angle-law must be one of symmetric\|one-sided/);
    const planes = run('reproduce', '--trials', '1', '--planes-mm', '0');
    expect(planes.status).toBe(2);
    expect(planes.stderr).toMatch(/--planes-mm must be more than 0, got 0/);
  });

  it.skipIf(!existsSync('build-native/jointfit_reproduce'))('gives the native program\'s numbers for the same choices, rms_all_cm >= rms_cm, equal without failures', () => {
    const dir = mkdtempSync(join(tmpdir(), 'jf-'));
    const opts = ['--trials', '2', '--seed', '9', '--layout', 'angled', '--angle-law', 'one-sided', '--planes-mm', '80', '--fit-start', 'sara', '--global-rotation', '20'];
    const w = run('reproduce', ...opts);
    expect(w.status, w.stderr).toBe(0);
    const n = spawnSync('build-native/jointfit_reproduce', [...opts, '--out', join(dir, 'n.csv')]);
    expect(n.status, String(n.stderr)).toBe(0);
    const wasm = w.stdout.trim().split('\n'), native = readFileSync(join(dir, 'n.csv'), 'utf8').trim().split('\n');
    expect(wasm[0]).toBe('scenario,noise,rom_deg,method,rms_cm,n_trials,failures,rms_all_cm,median_cm');
    expect(wasm).toHaveLength(native.length);
    for (let i = 1; i < wasm.length; i++) {
      const a = wasm[i].split(','), b = native[i].split(',');
      expect(a.slice(0, 4)).toEqual(b.slice(0, 4));
      const rms = Number(a[4]), all = a[7] === 'inf' ? Infinity : Number(a[7]);
      if (Number(a[6]) === 0) expect(all).toBe(rms); else expect(all).toBe(Infinity);
      if (a[3] === 'cylinder') continue;  // chaotic on short arcs (see cli.test.js)
      expect(a[6]).toBe(b[6]);
      expect(Math.abs(rms - Number(b[4]))).toBeLessThanOrEqual(1e-5 * Math.abs(Number(b[4])));
    }
  });
});
