// `jointfit reproduce --sensitivity`: the paper's §3 statements (Ehrig et al. 2007) checked on
// the reproduction grid under every combination of the choices the paper leaves open —
// cluster layout × angle law × fit start × Eq. 3 planes — at a modest N.
//
// The statements and their checks are teaching mode's (web/src/teach/annotations.js: the same
// quote, the same rule, the same verdict a student sees under each plot), so the table and the
// page cannot disagree. Each variant's grid is the one `jointfit reproduce` with that variant's
// options computes (same seeds, same pool); its rows are written beside the table, so every
// verdict can be checked against the cells it summarises (tests/js/sensitivity.test.js).
import { writeFile } from 'node:fs/promises';
import { cpus } from 'node:os';
import { PANEL_NOTES, HEADLINE, indexRows } from '../src/teach/annotations.js';
import { reproductionCsv } from '../src/lib/jointfit.js';
import ENUMS from '../src/generated/enums.json' with { type: 'json' };

/** The open choices varied, in table order, with the values tried and how each is spelled. */
export const DIMENSIONS = [
  { key: 'layout', option: 'layout', core: 'layout', values: ENUMS.layout },
  { key: 'angle-law', option: 'angle-law', core: 'angleLaw', values: ENUMS.angleLaw },
  { key: 'fit-start', option: 'fit-start', core: 'fitStart', values: ENUMS.fitStart },
  { key: 'planes-mm', option: 'planes-mm', core: 'planeOffsetMm', values: [10, 80] },
];
/** The defaults of `jointfit reproduce` for the varied choices (the first value of each). */
export const DEFAULT_VARIANT = Object.fromEntries(DIMENSIONS.map((d) => [d.key, d.values[0]]));

/** Every statement: { id, panel ('A|independent', or 'all' for the abstract's), quote, check }. */
export function statements() {
  const out = [];
  for (const [panel, notes] of Object.entries(PANEL_NOTES))
    for (const n of notes) out.push({ id: out.length + 1, panel, quote: n.quote, check: n.check });
  out.push({ id: out.length + 1, panel: 'all', quote: HEADLINE.quote, check: HEADLINE.check });
  return out;
}

/** The variants to run: every combination, except that a choice given on the command line is held fixed. */
export function variantsFor(opts) {
  let list = [{}];
  for (const d of DIMENSIONS) {
    const values = opts[d.option] != null ? [opts[d.option]] : d.values;
    list = list.flatMap((v) => values.map((x) => ({ ...v, [d.key]: x })));
  }
  return list;
}

/** "opposite/symmetric/best/10" */
export const variantLabel = (v) => DIMENSIONS.map((d) => v[d.key]).join('/');
/** The variant as `jointfit reproduce` options (the core's names). */
export const variantOptions = (v) => Object.fromEntries(DIMENSIONS.map((d) => [d.core, v[d.key]]));
/** The variant as command-line arguments. */
export const variantArgs = (v) => DIMENSIONS.flatMap((d) => [`--${d.option}`, String(v[d.key])]);

/** Verdict of every statement on one variant's rows: [{ id, state, text }]. */
export function verdicts(rows) {
  const ix = indexRows(rows);
  return statements().map((s) => ({ id: s.id, ...s.check(ix) }));
}

const MARK = { agrees: 'holds', partly: 'partly', differs: 'fails', waiting: '?' };

// The smallest description of a set of variants among all variants: "all", "none", one
// choice's value ("layout = angled"), two values together, or the labels.
function describeSet(set, all) {
  if (set.length === 0) return '–';
  if (set.length === all.length) return `all ${all.length}`;
  const has = (v) => set.includes(v);
  const matches = (pred) => all.every((v) => pred(v) === has(v));
  for (const d of DIMENSIONS)
    for (const x of d.values) if (matches((v) => v[d.key] === x)) return `${d.key} = ${x} (${set.length})`;
  for (let i = 0; i < DIMENSIONS.length; i++)
    for (let j = i + 1; j < DIMENSIONS.length; j++)
      for (const x of DIMENSIONS[i].values)
        for (const y of DIMENSIONS[j].values) {
          const a = DIMENSIONS[i].key, b = DIMENSIONS[j].key;
          if (matches((v) => v[a] === x && v[b] === y)) return `${a} = ${x} and ${b} = ${y} (${set.length})`;
          if (matches((v) => v[a] === x || v[b] === y)) return `${a} = ${x} or ${b} = ${y} (${set.length})`;
        }
  return set.map(variantLabel).join(', ');
}

/** For one statement: which choices change its verdict with everything else fixed ("layout 6/12"). */
function dependsOn(variants, states) {
  const parts = [];
  for (const d of DIMENSIONS) {
    let pairs = 0, flips = 0;
    for (let i = 0; i < variants.length; i++)
      for (let j = i + 1; j < variants.length; j++) {
        const others = DIMENSIONS.every((e) => e.key === d.key || variants[i][e.key] === variants[j][e.key]);
        if (!others || variants[i][d.key] === variants[j][d.key]) continue;
        pairs++;
        if (states[i] !== states[j]) flips++;
      }
    if (flips) parts.push(`${d.key} ${flips}/${pairs}`);
  }
  return parts.length ? parts.join(', ') : 'robust';
}

/**
 * The table as markdown. results: [{ variant, rows }] in variant order. meta: { trials, seed,
 * command, cellsFile, seconds }.
 */
export function sensitivityMarkdown(results, meta) {
  const st = statements();
  const variants = results.map((r) => r.variant);
  const table = results.map((r) => verdicts(r.rows));
  const esc = (s) => String(s).replace(/\|/g, '\\|');
  const short = (q) => (q.length > 110 ? `${q.slice(0, 107)}…` : q);
  const lines = [];
  lines.push('# Which of the paper\'s §3 statements survive the choices it leaves open', '');
  lines.push(`Command: \`${meta.command}\``, '');
  lines.push(`N = ${meta.trials} trials per cell, seed ${meta.seed}; ${variants.length} variants: ` +
    DIMENSIONS.map((d) => `${d.key} {${[...new Set(variants.map((v) => v[d.key]))].join(', ')}}`).join(' × ') +
    `; the other choices at their defaults. Each variant's 36 cells are in \`${meta.cellsFile}\` ` +
    '(the `jointfit reproduce` CSV with the variant in front). Verdicts are teaching mode\'s checks ' +
    '(`web/src/teach/annotations.js`) on `rms_cm`: holds = "agrees", partly, fails = "differs". ' +
    '"Depends on" counts, for each choice, the pairs of variants differing only in it whose verdicts differ.' +
    (meta.seconds != null ? ` Ran in ${meta.seconds.toFixed(0)} s.` : ''), '');
  lines.push('## Summary', '');
  lines.push('| # | panel | paper says | holds in | partly in | fails in | depends on |', '|---|---|---|---|---|---|---|');
  for (let k = 0; k < st.length; k++) {
    const states = table.map((t) => t[k].state);
    const set = (s) => variants.filter((_, i) => states[i] === s);
    lines.push(`| ${st[k].id} | ${st[k].panel.replace('|', ', ')} | ${esc(short(st[k].quote))} | ${describeSet(set('agrees'), variants)} | ` +
      `${describeSet(set('partly'), variants)} | ${describeSet(set('differs'), variants)} | ${dependsOn(variants, states)} |`);
  }
  lines.push('', '## Verdicts per variant', '');
  lines.push(`| variant (${DIMENSIONS.map((d) => d.key).join('/')}) | ${st.map((s) => s.id).join(' | ')} |`);
  lines.push(`|---|${st.map(() => '---').join('|')}|`);
  for (let i = 0; i < variants.length; i++) lines.push(`| ${variantLabel(variants[i])} | ${table[i].map((v) => MARK[v.state]).join(' | ')} |`);
  lines.push('', '## What each check measured', '');
  for (let k = 0; k < st.length; k++) {
    lines.push(`${st[k].id}. *${esc(st[k].quote)}*`, '');
    for (let i = 0; i < variants.length; i++) lines.push(`   - ${variantLabel(variants[i])}: ${MARK[table[i][k].state]} — ${esc(table[i][k].text)}`);
    lines.push('');
  }
  return lines.join('\n');
}

/** The verdict matrix back from the markdown: Map label → [state words in statement order]. */
export function parseVerdictMatrix(markdown) {
  const out = new Map();
  const at = markdown.indexOf('## Verdicts per variant');
  if (at < 0) throw new Error('no verdict table');
  for (const line of markdown.slice(at).split('\n').slice(1)) {
    if (line.startsWith('## ')) break;
    const m = /^\| ([a-z-]+\/[a-z-]+\/[a-z-]+\/[\d.]+) \| (.*) \|$/.exec(line);
    if (m) out.set(m[1], m[2].split(' | '));
  }
  return out;
}

/** The cells of every variant as one CSV: layout,angle_law,fit_start,planes_mm, then the reproduce CSV's columns. */
export async function cellsCsv(results) {
  let header = null;
  const body = [];
  for (const { variant, rows } of results) {
    const csv = await reproductionCsv(rows);
    if (!csv.ok) throw new Error(`${csv.error.message} [${csv.error.code}]`);
    const [h, ...lines] = csv.value.trimEnd().split('\n');
    header = h;
    for (const l of lines) body.push(`${DIMENSIONS.map((d) => variant[d.key]).join(',')},${l}`);
  }
  return `layout,angle_law,fit_start,planes_mm,${header}\n${body.join('\n')}\n`;
}

/** Rows back from cellsCsv(): [{ variant, rows }] with the grid's row objects. */
export function parseCellsCsv(text) {
  const [head, ...lines] = text.trim().split('\n');
  const cols = head.split(',');
  const num = (s) => (s === 'inf' ? Infinity : s === '-inf' ? -Infinity : s === 'nan' ? NaN : Number(s));
  const byVariant = new Map();
  for (const line of lines) {
    const v = Object.fromEntries(line.split(',').map((x, i) => [cols[i], x]));
    const variant = { layout: v.layout, 'angle-law': v.angle_law, 'fit-start': v.fit_start, 'planes-mm': Number(v.planes_mm) };
    const key = variantLabel(variant);
    if (!byVariant.has(key)) byVariant.set(key, { variant, rows: [] });
    byVariant.get(key).rows.push({ scenario: v.scenario, noise: v.noise, romDeg: Number(v.rom_deg), method: v.method, rmsCm: num(v.rms_cm),
      trials: Number(v.n_trials), failures: Number(v.failures), rmsAllCm: num(v.rms_all_cm), medianCm: num(v.median_cm) });
  }
  return [...byVariant.values()];
}

/** The CLI's `reproduce --sensitivity`: runs every variant on one pool, writes the table and its cells. */
export async function runSensitivity(opts, { trials, seed, base }) {
  const { GridRunner } = await import('../src/worker/grid-runner.js');
  const { spawnNodeCoreWorker } = await import('./node-worker.mjs');
  const variants = variantsFor(opts);
  const out = opts.out ?? 'sensitivity.md';
  const cellsFile = out.replace(/(\.md)?$/, '-cells.csv');
  const runner = new GridRunner({ workers: cpus().length, spawn: spawnNodeCoreWorker });
  const t0 = performance.now();
  const results = [];
  try {
    for (let i = 0; i < variants.length; i++) {
      const v = variants[i];
      const r = await runner.run({ trials, seed, ...base, ...variantOptions(v) }, {
        onProgress: (done, total) => process.stderr.write(`\r[${i + 1}/${variants.length}] ${variantLabel(v)}: ${done}/${total} trials   `),
      });
      if (!r.ok) throw new Error(`${variantLabel(v)}: ${r.error.message} [${r.error.code}]`);
      results.push({ variant: v, rows: r.value });
    }
  } finally {
    runner.dispose();
  }
  const seconds = (performance.now() - t0) / 1000;
  process.stderr.write(`\nsensitivity: ${variants.length} variants in ${seconds.toFixed(1)} s\n`);
  const fixed = DIMENSIONS.filter((d) => opts[d.option] != null).map((d) => `--${d.option} ${opts[d.option]}`);
  const extra = ['schwartz-origin', 'global-rotation', 'global-translation'].filter((k) => opts[k] != null).map((k) => `--${k} ${opts[k]}`);
  const command = ['jointfit reproduce --sensitivity', `--trials ${trials}`, `--seed ${seed}`, ...fixed, ...extra, `--out ${out}`].join(' ');
  await writeFile(out, sensitivityMarkdown(results, { trials, seed, command, cellsFile: cellsFile.replace(/^.*\//, ''), seconds }) + '\n');
  await writeFile(cellsFile, await cellsCsv(results));
  process.stderr.write(`wrote ${out} and ${cellsFile}\n`);
  return 0;
}
