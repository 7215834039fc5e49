// Prints the benchmark JSON lines as a table, with wasm/native ratios for matching benches.
//   node scripts/bench-table.mjs LINES [--write FILE] [--write-headline FILE] [--note TEXT]
// --write also puts the table, as markdown, between the <!-- bench:begin --> and
// <!-- bench:end --> markers of FILE (scripts/bench.sh: docs/benchmarks.md). --write-headline
// does the same with the HEADLINE rows only (README.md). --note TEXT is the line above the table.
import { readFileSync, writeFileSync } from 'node:fs';
const args = process.argv.slice(3);
const opt = (name) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : undefined; };
const rows = readFileSync(process.argv[2], 'utf8').split('\n').filter((l) => l.startsWith('{')).map((l) => JSON.parse(l));
const key = (r) => [r.bench, r.of ?? '', r.method ?? '', r.frames ?? '', r.bytes ?? '', r.trials ?? '', r.resamples ?? ''].join('|');
const byKey = new Map();
for (const r of rows) byKey.set(key(r) + '|' + r.impl, r);
const fmtS = (s) => (s < 1e-3 ? `${(s * 1e6).toFixed(0)} us` : s < 1 ? `${(s * 1e3).toFixed(2)} ms` : `${s.toFixed(2)} s`);
// The README's rows: SARA against numpy and native, the grid, the readers, the page.
// The README's rows (it stays short): numpy and the page's wasm against it, the grid, the C3D read
// in wasm, the page. The native pairs and the other reads are in docs/benchmarks.md.
const HEADLINE = new Set(['sara-numpy', 'sara-vs-numpy', 'grid-trial', 'reproduce', 'read-c3d',
  'browser grid', 'app-file-size', 'app-right-knee-to-axis', 'app-large-c3d-to-axis']);
const headline = (r) => HEADLINE.has(r.bench) && !(r.impl === 'native' && (r.bench === 'sara-vs-numpy' || r.bench === 'read-c3d'));
const cells = (r) => {
  const label = [r.bench, r.method, r.frames && `${r.frames} frames`, r.bytes && `${(r.bytes / 1e6).toFixed(0)} MB`,
    r.trials && `N=${r.trials}`, r.resamples && `x${r.resamples}`].filter(Boolean).join(' ');
  // The grid's budget: issue 14's N = 1000 target, 36 000 trials in 20 s on 2 workers.
  const extra = r.numpy_over ? `${r.of}: ${r.numpy_over}x numpy` : r.bench === 'grid-trial' ? `${r.us_per_trial} us/trial (budget 1111)` :
    r.us_per_trial ? `${r.of}: ${r.us_per_trial} us/trial` : r.frames_per_s ? `${(r.frames_per_s / 1e6).toFixed(2)} M frames/s` : r.mb_per_s ? `${r.mb_per_s.toFixed(0)} MB/s` : r.status ?? '';
  let ratio = '';
  if (r.impl === 'wasm' || r.impl === 'wasm-core') {
    const n = byKey.get(key(r) + '|native');
    if (n) ratio = `${(r.median_s / n.median_s).toFixed(2)}x`;
  }
  return [label, r.impl, r.median_s === 0 && r.bytes ? '–' : fmtS(r.median_s), String(extra), ratio];
};
console.log(`${'bench'.padEnd(44)}impl      median        extra                         wasm/native`);
for (const r of rows) {
  const [label, impl, median, extra, ratio] = cells(r);
  console.log(`${label.padEnd(44)}${impl.padEnd(10)}${median.padEnd(14)}${extra.padEnd(30)}${ratio}`);
}
function writeBlock(file, list) {
  const md = (c) => `| ${c.map((x) => x.replace(/\|/g, '\\|')).join(' | ')} |`;
  const table = [md(['bench', 'impl', 'median', 'extra', 'wasm/native']), '|---|---|---|---|---|', ...list.map((r) => md(cells(r)))];
  const body = [...(opt('--note') ? [opt('--note'), ''] : []), ...table].join('\n');
  const text = readFileSync(file, 'utf8'), begin = '<!-- bench:begin -->', end = '<!-- bench:end -->';
  // The markers stand alone on their lines (a document may name them in its prose).
  const line = (m) => new RegExp(`^${m}$`, 'm');
  const i = text.search(line(begin)), j = text.search(line(end));
  if (i < 0 || j < i) { console.error(`bench-table: no ${begin} ... ${end} block in ${file}`); return; }
  writeFileSync(file, `${text.slice(0, i + begin.length)}\n${body}\n${text.slice(j)}`);
}
if (opt('--write')) writeBlock(opt('--write'), rows);
if (opt('--write-headline')) writeBlock(opt('--write-headline'), rows.filter(headline));
