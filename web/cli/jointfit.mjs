#!/usr/bin/env node
// jointfit command line: the same library and WebAssembly module as the page.
//   jointfit info FILE... [--json]
//   jointfit estimate FILE... --reference A,B,C --moving D,E,F [--method sara|...|all]
//            [--frames FIRST-LAST] [--at-frame K] [--bootstrap N] [--bootstrap-mode block|frames]
//            [--accuracy K] [--drop-non-rigid] [--json | --csv]
//   jointfit segments FILE [--json]
//   jointfit convert FILE --to csv|trc [--out PATH]
//   jointfit reproduce --trials N --seed S --out results.csv [--fit-start best|algebraic|sara]
//            [--schwartz-origin joint|midpoint|reference-centroid|moving-centroid]
import { readFile, writeFile } from 'node:fs/promises';
import { basename } from 'node:path';
import { cpus } from 'node:os';
import { Worker, isMainThread, parentPort, workerData } from 'node:worker_threads';
import { fileURLToPath } from 'node:url';
import { existsSync } from 'node:fs';
import { OPTIONS, UsageError, parseOptions } from './options.mjs';

// The WebAssembly module is a build product (`npm run build`); nothing is built or installed here.
if (!existsSync(new URL('../src/wasm/jointfit.mjs', import.meta.url))) {
  process.stderr.write('jointfit: the WebAssembly module web/src/wasm/jointfit.mjs is not built; run `npm run build` in the jointfit folder\n');
  process.exit(2);
}
const jf = await import('../src/lib/jointfit.js');
const { jsonResult, csvRow, CSV_HEADER, describeAccuracy } = await import('../src/lib/results.js');

const USAGE = `usage:
  jointfit info FILE... [--json]
  jointfit estimate FILE... --reference A,B,C[,..] --moving D,E,F[,..] [--method NAME|all]
           [--frames FIRST-LAST] [--at-frame K] [--bootstrap N] [--bootstrap-mode block|frames]
           [--accuracy K] [--drop-non-rigid] [--json | --csv]
  jointfit segments FILE [--json]
  jointfit convert FILE --to csv|trc [--out PATH]
  jointfit reproduce --trials N --seed S --out results.csv [--fit-start best|algebraic|sara]
           [--schwartz-origin joint|midpoint|reference-centroid|moving-centroid]
  (estimate also takes --fit-start and --schwartz-origin)
methods: ${jf.ALL_METHODS.join(', ')}`;

// --fit-start and --schwartz-origin (checked by the option table) as the core's option names.
function coreOptions(opts) {
  const o = {};
  if (opts['fit-start'] != null) o.fitStart = opts['fit-start'];
  if (opts['schwartz-origin'] != null) o.schwartzOrigin = opts['schwartz-origin'];
  return o;
}

async function load(path) {
  let bytes;
  try {
    bytes = new Uint8Array(await readFile(path));
  } catch (e) {
    return { ok: false, error: { code: 'io', message: `cannot read ${path}: ${e.code === 'ENOENT' ? 'no such file' : e.message}` } };
  }
  return jf.readTrial(bytes, basename(path));
}

// ---- per-file work (also run inside worker threads) ------------------------------------------
async function estimateFile(path, opts) {
  const rec = await load(path);
  if (!rec.ok) return { ok: false, message: `${path}: ${rec.error.message} [${rec.error.code}]` };
  const split = (s) => String(s).split(',').map((x) => x.trim()).filter(Boolean);
  const r = await jf.estimate(rec.value.trial, {
    reference: split(opts.reference), moving: split(opts.moving), method: opts.method ?? 'sara',
    frames: opts.frames, atFrame: opts['at-frame'] != null ? Number(opts['at-frame']) : undefined,
    bootstrap: opts.bootstrap != null ? Number(opts.bootstrap) : undefined,
    bootstrapMode: opts['bootstrap-mode'], accuracy: opts.accuracy != null ? Number(opts.accuracy) : undefined,
    options: coreOptions(opts),
    dropNonRigid: Boolean(opts['drop-non-rigid']),
  });
  if (!r.ok) return { ok: false, message: `${path}: ${r.error.message} [${r.error.code}]` };
  const results = r.value.results.map((x) => jsonResult(basename(path), x));
  const notes = [];
  for (const seg of ['reference', 'moving']) {
    const p = r.value.poses[seg];
    if (p.framesNonRigid > 0) notes.push(`${path}: ${seg} segment not rigid in ${p.framesNonRigid} frames (left out), e.g. frame ${p.nonRigidFrames[0]}`);
  }
  const names = (list) => list.map((m) => `${m.label} (${m.segment})`).join(', ');
  if (r.value.droppedMarkers.length && opts['drop-non-rigid']) notes.push(`${path}: dropped ${names(r.value.droppedMarkers)}, not rigid with their segment; estimated without them`);
  if (r.value.nonRigidMarkers.length && !opts['drop-non-rigid']) notes.push(`${path}: ${names(r.value.nonRigidMarkers)} not rigid with their segment; --drop-non-rigid re-estimates without them`);
  const failed = results.filter((x) => x.status !== 'ok');
  return { ok: failed.length === 0, results, notes, message: failed.map((x) => `${path}: ${x.method}: ${x.message} [${x.status}]`).join('\n') };
}

if (!isMainThread) {
  const { path, opts } = workerData;
  estimateFile(path, opts).then((r) => parentPort.postMessage(r), (e) => parentPort.postMessage({ ok: false, message: `${path}: ${e.message}` }));
} else {
  main(process.argv.slice(2)).then((code) => { process.exitCode = code; }, (e) => {
    process.stderr.write(`jointfit: ${e.message}\n`);
    process.exitCode = 2;
  });
}

// Runs estimateFile for every file, in worker threads when there are several.
async function runFiles(files, opts) {
  if (files.length === 1) return [await estimateFile(files[0], opts)];
  const results = new Array(files.length);
  let next = 0;
  const self = fileURLToPath(import.meta.url);
  const worker = async () => {
    while (next < files.length) {
      const i = next++;
      results[i] = await new Promise((resolve) => {
        const w = new Worker(self, { workerData: { path: files[i], opts } });
        w.once('message', resolve);
        w.once('error', (e) => resolve({ ok: false, message: `${files[i]}: ${e.message}` }));
      });
    }
  };
  await Promise.all(Array.from({ length: Math.min(files.length, cpus().length) }, worker));
  return results;
}

const fmt = (x, d = 3) => (Number.isFinite(x) ? x.toFixed(d) : String(x));
const fmtVec = (v, d = 2) => `[${Array.from(v, (x) => fmt(x, d)).join(', ')}]`;

async function main(argv) {
  const [command, ...rest] = argv;
  if (!command || command === '--help' || command === '-h' || command === 'help') { process.stdout.write(USAGE + '\n'); return command ? 0 : 2; }
  if (!OPTIONS[command]) throw new UsageError(`unknown command "${command}"\n${USAGE}`);
  const { files, opts } = parseOptions(command, rest);
  if (opts.help) { process.stdout.write(USAGE + '\n'); return 0; }
  switch (command) {
    case 'info': {
      let code = 0;
      for (const f of files) {
        const r = await load(f);
        if (!r.ok) { process.stderr.write(`${f}: ${r.error.message} [${r.error.code}]\n`); code = 1; continue; }
        const d = jf.describe(r.value);
        d.file = f;
        if (opts.json) { process.stdout.write(JSON.stringify(d) + '\n'); continue; }
        const gaps = Object.entries(d.gaps).filter(([, n]) => n > 0);
        process.stdout.write(`${f}\n  format ${d.format}, ${d.markers} markers, frames ${d.firstFrame}-${d.lastFrame} (${d.frames}) at ${d.rateHz} Hz, mm` +
          (d.sourceUnits && d.sourceUnits !== 'mm' ? ` (file: ${d.sourceUnits})` : '') + '\n' +
          (d.subjects.length ? `  subjects: ${d.subjects.join(', ')}\n` : '') +
          `  markers: ${d.labels.join(' ')}\n` +
          `  gaps: ${gaps.length ? gaps.map(([l, n]) => `${l} ${n}`).join(', ') : 'none'}\n` +
          `  events: ${d.events.length ? d.events.map((e) => `${e.context ? e.context + ' ' : ''}${e.label} @${e.frame}`).join(', ') : 'none'}\n` +
          (d.modelOutputs.length ? `  model outputs (not markers): ${d.modelOutputs.length}\n` : '') +
          d.notes.map((n) => `  note: ${n}\n`).join(''));
      }
      return code;
    }
    case 'estimate': {
      if (!opts.reference || !opts.moving) throw new UsageError('estimate needs --reference and --moving marker lists');
      const all = await runFiles(files, opts);
      let code = 0;
      if (opts.csv) process.stdout.write(CSV_HEADER + '\n');
      for (const r of all) {
        for (const n of r.notes ?? []) process.stderr.write(`note: ${n}\n`);
        if (!r.ok) { process.stderr.write(r.message + '\n'); code = 1; }
        for (const x of r.results ?? []) {
          if (opts.json) process.stdout.write(JSON.stringify(x) + '\n');
          else if (opts.csv) process.stdout.write(csvRow(x) + '\n');
          else if (x.status !== 'ok') process.stdout.write(`${x.file}  ${x.method}: ${x.status}: ${x.message}\n`);
          else {
            const where = x.axis ? `axis at frame ${x.axis.lab.frame}: point ${fmtVec(x.axis.lab.point)} mm, direction ${fmtVec(x.axis.lab.direction, 4)}`
              : `centre at frame ${x.centre.frame}: ${fmtVec(x.centre.lab)} mm`;
            const sv = x.singularValues.length ? `, sigma6/sigma5 ${fmt(x.singularValues[5] / x.singularValues[4], 3)}` : '';
            const bs = !x.bootstrap ? '' : x.axis ? `, 95% cone ${fmt(x.bootstrap.coneHalfAngleDeg, 2)} deg, spread ${fmt(x.bootstrap.pointSpreadMm, 1)} mm`
              : `, 95% spread ${fmt(x.bootstrap.pointSpreadMm, 1)} mm`;
            const blocks = x.bootstrap ? (x.bootstrap.mode === 'frames' ? ' (frame-wise bootstrap)' : ` (blocks of ${x.bootstrap.blockLength} frames)`) : '';
            const acc = x.accuracy ? `; ${describeAccuracy(x.accuracy, ' deg')}` : '';
            process.stdout.write(`${x.file}  ${x.method}: ${where}; RoM ${fmt(x.romDeg, 1)} deg, ${x.framesUsed} frames, residual ${fmt(x.residualRmsMm, 2)} mm${sv}${bs}${blocks}${acc}\n` +
              x.warnings.map((w) => `  warning: ${w}\n`).join(''));
          }
        }
      }
      return code;
    }
    case 'segments': {
      const r = await load(files[0]);
      if (!r.ok) { process.stderr.write(`${files[0]}: ${r.error.message} [${r.error.code}]\n`); return 1; }
      const s = await jf.detectSegments(r.value.trial);
      const none = !s.ok && s.error.code === 'no-suggestion';  // clusters found, no joint among them
      if (!s.ok && !none) { process.stderr.write(`${files[0]}: ${s.error.message} [${s.error.code}]\n`); return 1; }
      const v = s.ok ? { ...s.value, ok: true } : { ok: false, message: s.error.message, clusters: s.error.clusters, reference: -1, moving: -1,
        referenceLabels: [], movingLabels: [], relativeRomDeg: 0 };
      if (opts.json) {
        process.stdout.write(JSON.stringify({ file: files[0], ok: v.ok, message: v.message, reference: v.referenceLabels, moving: v.movingLabels,
          relativeRomDeg: v.relativeRomDeg, clusters: v.clusters.map((c) => ({ labels: c.labels, rigidityMm: c.rigidityMm, visibleFraction: c.visibleFraction, subject: c.subject })) }) + '\n');
      } else {
        v.clusters.forEach((c, i) => process.stdout.write(`cluster ${i + 1}: ${c.labels.join(',')}  (distances vary ${fmt(c.rigidityMm, 1)} mm, visible ${fmt(100 * c.visibleFraction, 0)}%)${i === v.reference ? '  <- reference' : ''}${i === v.moving ? '  <- moving' : ''}\n`));
        if (v.ok) process.stdout.write(`suggested: --reference ${v.referenceLabels.join(',')} --moving ${v.movingLabels.join(',')}  (relative RoM ${fmt(v.relativeRomDeg, 0)} deg)\n`);
        else process.stdout.write(`no suggestion: ${v.message}\n`);
      }
      return v.ok ? 0 : 1;
    }
    case 'convert': {
      if (!opts.to) throw new UsageError('convert needs --to csv or --to trc');
      const r = await load(files[0]);
      if (!r.ok) { process.stderr.write(`${files[0]}: ${r.error.message} [${r.error.code}]\n`); return 1; }
      const c = await jf.convert(r.value.trial, opts.to);
      if (!c.ok) { process.stderr.write(`${files[0]}: ${c.error.message}\n`); return 1; }
      if (opts.out) await writeFile(opts.out, c.value); else process.stdout.write(c.value);
      return 0;
    }
    case 'reproduce': {
      const trials = opts.trials ?? 1000, seed = opts.seed ?? 1;
      const { reproduceOnThreads } = await import('./node-worker.mjs');
      const t0 = performance.now();
      const rows = await reproduceOnThreads({ trials, seed, ...coreOptions(opts) }, (done, total) => {
        const w = 30, k = Math.round((w * done) / total);
        process.stderr.write(`\r[${'#'.repeat(k)}${'.'.repeat(w - k)}] ${done}/${total} cells`);
      });
      process.stderr.write(`\nreproduced in ${((performance.now() - t0) / 1000).toFixed(1)} s\n`);
      const csv = jf.reproductionCsv(rows);
      if (opts.out) await writeFile(opts.out, csv); else process.stdout.write(csv);
      return 0;
    }
    default:
      throw new Error(`unknown command "${command}"\n${USAGE}`);
  }
}
