#!/usr/bin/env node
// jointfit command line: the same library and WebAssembly module as the page.
//   jointfit info FILE... [--json]
//   jointfit estimate FILE... --reference A,B,C --moving D,E,F [--method sara|...|all]
//            [--frames FIRST-LAST] [--at-frame K] [--bootstrap N] [--bootstrap-mode block|frames]
//            [--accuracy K] [--artefact-prior LEVEL] [--drop-non-rigid] [--side left|right] [--joint JOINT]
//            [--landmarks A[,B]] [--prior anatomical|none] [--json | --csv]
//   jointfit segments FILE [--side left|right] [--joint JOINT] [--json]
//   jointfit convert FILE --to csv|trc [--out PATH]
//   jointfit export FILE [--reference A,B,C --moving D,E,F] [--method M] --out OUT.c3d [--to c3d|trc]
//            [--onto STATIC.c3d] [--labels L1,L2,L3] [--side left|right] [--joint JOINT] [--moving-copy]
//   jointfit session FILES... [--static FILE] --out DIR [--method M] [--accuracy K] [--artefact-prior P] [--moving-copy] [--json]
//   jointfit reproduce --trials N --seed S --out results.csv [--fit-start START]
//            [--schwartz-origin ORIGIN] [--layout LAYOUT] [--angle-law LAW] [--planes-mm MM]
//            [--global-rotation DEG] [--global-translation MM] [--sensitivity]
import { readFile, writeFile, mkdir } from 'node:fs/promises';
import { basename, join } from 'node:path';
import { cpus } from 'node:os';
import { Worker, isMainThread, parentPort, workerData } from 'node:worker_threads';
import { fileURLToPath } from 'node:url';
import { existsSync, openSync, fstatSync, readSync, closeSync } from 'node:fs';
import { OPTIONS, UsageError, parseOptions, parseTrialOverrides, JOINTS } from './options.mjs';
import ENUMS from '../src/generated/enums.json' with { type: 'json' };
import { defaultOf } from '../src/lib/schema.js';

// The WebAssembly module is a build product (`npm run build`); nothing is built or installed here.
if (!existsSync(new URL('../src/wasm/jointfit.mjs', import.meta.url))) {
  process.stderr.write('jointfit: the WebAssembly module web/src/wasm/jointfit.mjs is not built; run `npm run build` in the jointfit folder\n');
  process.exit(2);
}
const jf = await import('../src/lib/jointfit.js');
const { jsonResult, csvRow, CSV_HEADER, describeAccuracy, describeQuality, describeFusion } = await import('../src/lib/results.js');
const session = await import('../src/lib/session.js');

/** The core's default of a reproduce option (schema.json). */
const R = (key) => defaultOf('reproduce', key);

const USAGE = `usage:
  jointfit info FILE... [--json]
  jointfit estimate FILE... [--reference A,B,C[,..] --moving D,E,F[,..]] [--method NAME|all]
           [--frames FIRST-LAST] [--at-frame K] [--bootstrap N] [--bootstrap-mode ${ENUMS.bootstrapMode.join('|')}]
           [--accuracy K] [--artefact-prior ${ENUMS.artefactPrior.join('|')}] [--drop-non-rigid] [--side ${ENUMS.side.join('|')}] [--joint JOINT]
           [--landmarks A[,B]] [--prior ${ENUMS.prior.join('|')}] [--json | --csv]
           (without --reference/--moving: the suggested segments; without --method: SCoRE for a hip
           or a ball-like motion, SARA for a knee or a hinge)
  jointfit segments FILE [--side ${ENUMS.side.join('|')}] [--joint JOINT] [--json]
  jointfit convert FILE --to csv|trc [--out PATH]
  jointfit export FILE [--reference A,B,C --moving D,E,F] [--method NAME] --out OUT.c3d [--to c3d|trc]
           [--onto STATIC.c3d] [--labels L1,L2,L3] [--side ${ENUMS.side.join('|')}] [--joint JOINT] [--landmarks A[,B]] [--prior ${ENUMS.prior.join('|')}] [--moving-copy]
  jointfit session FILES... [--static FILE] --out DIR [--method NAME] [--accuracy K] [--artefact-prior P] [--moving-copy] [--json]
           [--prior ${ENUMS.prior.join('|')}] [--segments FILE:REF=A,B,C:MOV=D,E,F]... [--landmarks FILE:A,B]...
  jointfit reproduce --trials N --seed S --out results.csv [--fit-start ${ENUMS.fitStart.join('|')}]
           [--schwartz-origin ${ENUMS.schwartzOrigin.join('|')}]
           [--layout ${ENUMS.layout.join('|')}] [--angle-law ${ENUMS.angleLaw.join('|')}] [--planes-mm MM]
           [--global-rotation DEG] [--global-translation MM] [--sensitivity]
           defaults: --trials ${R('trials')} --seed ${R('seed')} --fit-start ${R('fitStart')} --schwartz-origin ${R('schwartzOrigin')}
           --layout ${R('layout')} --angle-law ${R('angleLaw')} --planes-mm ${R('planeOffsetMm')} --global-rotation ${R('globalRotationDeg')} --global-translation ${R('globalTranslationMm')};
           --sensitivity varies layout x angle law x fit start x planes (10, 80 mm), except those
           given, and writes the table of the paper's statements (markdown) to --out
  (estimate also takes --fit-start and --schwartz-origin)
methods: ${jf.ALL_METHODS.join(', ')}
joints: ${JOINTS.join(', ')}`;

// --fit-start and --schwartz-origin (checked by the option table) as the core's option names.
function coreOptions(opts) {
  const o = {};
  if (opts['fit-start'] != null) o.fitStart = opts['fit-start'];
  if (opts['schwartz-origin'] != null) o.schwartzOrigin = opts['schwartz-origin'];
  return o;
}

// reproduce's open choices of the virtual joint and of Eq. 3 (checked by the option table) as the core's names.
function simulationChoices(opts) {
  const o = {};
  if (opts.layout != null) o.layout = opts.layout;
  if (opts['angle-law'] != null) o.angleLaw = opts['angle-law'];
  if (opts['planes-mm'] != null) o.planeOffsetMm = opts['planes-mm'];
  if (opts['global-rotation'] != null) o.globalRotationDeg = opts['global-rotation'];
  if (opts['global-translation'] != null) o.globalTranslationMm = opts['global-translation'];
  return o;
}

// The file is pulled by the core a few MB at a time (jf.readTrial's source), so a batch of large
// files costs no whole copy of each in memory.
async function load(path) {
  let fd;
  try {
    fd = openSync(path, 'r');
  } catch (e) {
    return { ok: false, error: { code: 'io', message: `cannot read ${path}: ${e.code === 'ENOENT' ? 'no such file' : e.message}` } };
  }
  try {
    const stat = fstatSync(fd);
    if (stat.isDirectory()) return { ok: false, error: { code: 'io', message: `cannot read ${path}: it is a directory` } };
    let piece = new Uint8Array(0);
    const source = {
      size: stat.size,
      read(offset, length) {
        if (piece.length < length) piece = new Uint8Array(length);  // the core copies each piece at once
        const got = readSync(fd, piece, 0, length, offset);
        return piece.subarray(0, got);
      },
    };
    return await jf.readTrial(source, basename(path));
  } finally {
    closeSync(fd);
  }
}

async function readBytes(path) {
  try {
    return { ok: true, value: new Uint8Array(await readFile(path)) };
  } catch (e) {
    return { ok: false, error: { code: 'io', message: `cannot read ${path}: ${e.code === 'ENOENT' ? 'no such file' : e.message}` } };
  }
}

// ---- per-file work (also run inside worker threads) ------------------------------------------
async function estimateFile(path, opts) {
  const rec = await load(path);
  if (!rec.ok) return { ok: false, message: `${path}: ${rec.error.message} [${rec.error.code}]` };
  const split = (s) => String(s).split(',').map((x) => x.trim()).filter(Boolean);
  // Without segments, the suggestion the page uses (analysis/segments.h).
  let reference = opts.reference ? split(opts.reference) : null, moving = opts.moving ? split(opts.moving) : null;
  let suggested = null;
  if (!reference) {
    const s = await jf.detectSegments(rec.value.trial, { fileName: basename(path), side: opts.side, joint: opts.joint });
    if (!s.ok) return { ok: false, message: `${path}: no segments suggested (${s.error.message}); give --reference and --moving` };
    suggested = s.value;
    ({ referenceLabels: reference, movingLabels: moving } = s.value);
  }
  const r = await jf.estimate(rec.value.trial, {
    reference, moving, method: opts.method ?? session.suggestedMethod(suggested, opts.prior),
    side: opts.side, joint: opts.joint, landmarks: opts.landmarks != null ? split(opts.landmarks) : undefined, fileName: basename(path),
    prior: opts.prior,
    frames: opts.frames, atFrame: opts['at-frame'] != null ? Number(opts['at-frame']) : undefined,
    bootstrap: opts.bootstrap != null ? Number(opts.bootstrap) : undefined,
    bootstrapMode: opts['bootstrap-mode'], accuracy: opts.accuracy != null ? Number(opts.accuracy) : undefined,
    artefactPrior: opts['artefact-prior'],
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
  if (suggested) notes.push(`${path}: suggested segments --reference ${reference.join(',')} --moving ${moving.join(',')}` +
    `${suggested.joint ? ` (${[suggested.side, suggested.joint].filter(Boolean).join(' ')})` : ''}`);
  for (const w of suggested?.warnings ?? []) notes.push(`${path}: ${w}`);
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
      if (Boolean(opts.reference) !== Boolean(opts.moving)) throw new UsageError('estimate needs both --reference and --moving, or neither (then the suggested segments)');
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
            const anat = [x.side, x.joint].filter(Boolean).join(' ') + (x.directionConvention === 'subject-right' ? ", axis to the subject's right"
              : x.directionConvention ? ', axis by its largest component' : '') + (x.centreLandmarks?.length ? `, centre by ${x.centreLandmarks.join(',')}` : '');
            process.stdout.write(`${x.file}  ${x.method}${x.defaultMethodReason ? ` (default for ${x.defaultMethodReason})` : ''}: ${where}${anat ? ` [${anat.replace(/^, /, '')}]` : ''}; RoM ${fmt(x.romDeg, 1)} deg, ${x.framesUsed} frames, residual ${fmt(x.residualRmsMm, 2)} mm${sv}${bs}${blocks}${acc}\n` +
              (x.fusion ? `  fused: ${describeFusion(x.fusion)}\n` : '') +
              (x.quality ? `  quality: ${describeQuality(x.quality)}\n` : '') +
              x.warnings.map((w) => `  warning: ${w}\n`).join(''));
          }
        }
      }
      return code;
    }
    case 'segments': {
      const r = await load(files[0]);
      if (!r.ok) { process.stderr.write(`${files[0]}: ${r.error.message} [${r.error.code}]\n`); return 1; }
      const s = await jf.detectSegments(r.value.trial, { fileName: basename(files[0]), side: opts.side, joint: opts.joint });
      const none = !s.ok && s.error.code === 'no-suggestion';  // clusters found, no joint among them
      if (!s.ok && !none) { process.stderr.write(`${files[0]}: ${s.error.message} [${s.error.code}]\n`); return 1; }
      const v = s.ok ? { ...s.value, ok: true } : { ok: false, message: s.error.message, clusters: s.error.clusters, reference: -1, moving: -1,
        referenceLabels: [], movingLabels: [], relativeRomDeg: 0, stillLabels: s.error.stillLabels ?? [], landmarkLabels: [] };
      if (opts.json) {
        process.stdout.write(JSON.stringify({ file: files[0], ok: v.ok, message: v.message, reference: v.referenceLabels, moving: v.movingLabels,
          relativeRomDeg: v.relativeRomDeg, side: v.side, sideSource: v.sideSource, joint: v.joint, jointSource: v.jointSource,
          defaultMethod: v.defaultMethod, functionalMethod: v.functionalMethod ?? null, landmarks: v.landmarkLabels, stillMarkers: v.stillLabels, jointResidualMm: v.jointResidualMm ?? null,
          explainedResidualMm: v.explainedResidualMm ?? null, warnings: v.warnings ?? [],
          clusters: v.clusters.map((c) => ({ labels: c.labels, part: c.part, side: c.side, labelled: c.labelled, rigidityMm: c.rigidityMm, visibleFraction: c.visibleFraction, subject: c.subject })) }) + '\n');
      } else {
        v.clusters.forEach((c, i) => process.stdout.write(`cluster ${i + 1}: ${c.labels.join(',')}  (${c.part && c.part !== 'other' ? `${[c.side, c.part].filter(Boolean).join(' ')}${c.labelled ? ' by its labels' : ''}, ` : ''}distances vary ${fmt(c.rigidityMm, 1)} mm, visible ${fmt(100 * c.visibleFraction, 0)}%)${i === v.reference ? '  <- reference' : ''}${i === v.moving ? '  <- moving' : ''}\n`));
        if (v.stillLabels.length) process.stdout.write(`still (not a body segment): ${v.stillLabels.join(',')}\n`);
        if (v.ok) process.stdout.write(`suggested: --reference ${v.referenceLabels.join(',')} --moving ${v.movingLabels.join(',')}  (relative RoM ${fmt(v.relativeRomDeg, 0)} deg)\n` +
          `  side ${v.side ?? 'unknown'}${v.sideSource ? ` (${v.sideSource})` : ''}, joint ${v.joint ?? 'unknown'}${v.jointSource ? ` (${v.jointSource})` : ''}, default method ${v.defaultMethod}` +
          (v.defaultMethod === 'fused' ? ` (${v.functionalMethod} with the anatomical prior)` : '') +
          (v.landmarkLabels.length ? `, landmarks ${v.landmarkLabels.join(',')} (--landmarks)` : '') + '\n' +
          (v.warnings ?? []).map((w) => `  warning: ${w}\n`).join(''));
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
    case 'export': {
      if (!opts.out) throw new UsageError('export needs --out PATH (the trial written back with the virtual markers)');
      if (Boolean(opts.reference) !== Boolean(opts.moving)) throw new UsageError('export needs both --reference and --moving, or neither (then the suggested segments)');
      const file = files[0];
      const bytes = await readBytes(file);
      if (!bytes.ok) { process.stderr.write(bytes.error.message + '\n'); return 1; }
      const rec = await jf.readTrial(bytes.value.slice(0), basename(file));
      if (!rec.ok) { process.stderr.write(`${file}: ${rec.error.message} [${rec.error.code}]\n`); return 1; }
      const trial = rec.value.trial;
      const split = (x) => String(x).split(',').map((v) => v.trim()).filter(Boolean);
      let sug = null;
      if (!opts.reference) {
        const s = await jf.detectSegments(trial, { fileName: basename(file), side: opts.side, joint: opts.joint });
        if (!s.ok) { process.stderr.write(`${file}: no segments suggested (${s.error.message}); give --reference and --moving\n`); return 1; }
        sug = s.value;
      }
      const reference = opts.reference ? split(opts.reference) : sug.referenceLabels, moving = opts.moving ? split(opts.moving) : sug.movingLabels;
      const method = opts.method ?? session.suggestedMethod(sug, opts.prior);
      const landmarks = opts.landmarks != null ? split(opts.landmarks) : undefined;
      const r = await jf.estimate(trial, { reference, moving, method, frames: opts.frames, perFrame: true, fileName: basename(file), side: opts.side, joint: opts.joint, landmarks,
        prior: opts.prior, dropNonRigid: Boolean(opts['drop-non-rigid']) });
      if (!r.ok) { process.stderr.write(`${file}: ${r.error.message} [${r.error.code}]\n`); return 1; }
      const x = r.value.results[0];
      if (x.status !== 'ok') { process.stderr.write(`${file}: ${x.method}: ${x.message} [${x.status}]\n`); return 1; }
      const named = await jf.identityFromFileName(basename(file));
      const identity = session.trialIdentity(named.ok ? named.value : null, x, sug);
      if (opts.side) identity.side = opts.side;
      if (opts.joint) identity.joint = opts.joint;
      let target = { path: file, bytes: bytes.value };
      if (opts.onto) {
        const b = await readBytes(opts.onto);
        if (!b.ok) { process.stderr.write(b.error.message + '\n'); return 1; }
        target = { path: opts.onto, bytes: b.value };
      }
      const joint = session.virtualJoint(x, r.value.poses, trial.labels, identity,
        { labels: opts.labels ? split(opts.labels) : undefined, movingCopy: Boolean(opts['moving-copy']), onto: Boolean(opts.onto) });
      const format = opts.to ?? (/\.trc$/i.test(opts.out) ? 'trc' : 'c3d');
      const w = await jf.writeVirtualMarkers(target.bytes, basename(target.path), [joint], format);
      if (!w.ok) { process.stderr.write(`${target.path}: ${w.error.message} [${w.error.code}]\n`); return 1; }
      await writeFile(opts.out, w.value.bytes);
      const missing = Array.from(w.value.missingFrames);
      process.stdout.write(`${opts.out}: ${basename(target.path)} with ${w.value.labels.join(', ')} (${x.method}, ${identity.side ?? 'side unknown'} ${identity.joint ?? 'joint unknown'}, ` +
        `carried by ${reference.join(',')})${missing.some((n) => n) ? `; frames without a reference pose (written missing): ${Math.max(...missing)} of ${w.value.frames}` : ''}\n`);
      return 0;
    }
    case 'session': {
      if (!opts.out) throw new UsageError('session needs --out DIR');
      const t0 = performance.now();
      const paths = opts.static && !files.some((f) => basename(f) === basename(opts.static)) ? [...files, opts.static] : files;
      const inputs = [];
      for (const p of paths) {
        const b = await readBytes(p);
        if (!b.ok) { process.stderr.write(b.error.message + '\n'); return 1; }
        inputs.push({ name: basename(p), bytes: b.value });
      }
      if (new Set(inputs.map((f) => f.name)).size !== inputs.length) throw new UsageError('session: two FILES have the same name');
      for (const name of Object.keys(parseTrialOverrides(opts.segments, opts.landmarks)))
        if (!inputs.some((f) => f.name === name)) throw new UsageError(`session: --segments/--landmarks name ${name}, which is not one of the FILES`);
      const api = { readTrial: jf.readTrial, detectSegments: jf.detectSegments, estimate: jf.estimate, writeVirtualMarkers: jf.writeVirtualMarkers,
        identityFromFileName: jf.identityFromFileName, virtualLabels: jf.virtualLabels, checkHipCentres: jf.checkHipCentres };
      const result = await session.runSession(api, inputs, {
        static: opts.static ? basename(opts.static) : undefined, method: opts.method, accuracy: opts.accuracy ?? 0, artefactPrior: opts['artefact-prior'], movingCopy: Boolean(opts['moving-copy']),
        overrides: parseTrialOverrides(opts.segments, opts.landmarks), prior: opts.prior,
        onProgress: (done, total, text) => process.stderr.write(`[${done}/${total}] ${text}\n`),
      });
      await mkdir(opts.out, { recursive: true });
      const st = result.static;
      const json = { rows: result.rows, static: st ? { file: st.file, labels: st.labels ?? [], missingSamples: st.missing ?? null, error: st.error ?? null, hips: st.hips ?? null } : null };
      await writeFile(join(opts.out, 'session.json'), JSON.stringify(json, null, 1) + '\n');
      await writeFile(join(opts.out, 'session.csv'), [session.SESSION_CSV_HEADER, ...result.rows.map(session.sessionCsvRow)].join('\n') + '\n');
      const report = session.sessionReport(result);
      await writeFile(join(opts.out, 'report.txt'), report);
      const written = ['session.json', 'session.csv', 'report.txt'];
      if (st?.bytes) {
        const name = st.file.replace(/\.[^.]+$/, '') + `-virtual.${st.format}`;
        await writeFile(join(opts.out, name), st.bytes);
        written.push(name);
      }
      process.stdout.write(opts.json ? JSON.stringify(json) + '\n' : report);
      process.stderr.write(`wrote ${written.map((n) => join(opts.out, n)).join(', ')} in ${((performance.now() - t0) / 1000).toFixed(1)} s\n`);
      return result.rows.every((r) => r.status === 'ok') && !st?.error ? 0 : 1;  // warnings (hips, plausibility) are in the report
    }
    case 'reproduce': {
      const trials = opts.trials ?? 1000, seed = opts.seed ?? 1;
      if (opts.sensitivity) {
        const { runSensitivity } = await import('./sensitivity.mjs');
        return runSensitivity(opts, { trials, seed, base: { ...coreOptions(opts), ...simulationChoices(opts) } });
      }
      const { reproduceOnThreads } = await import('./node-worker.mjs');
      const t0 = performance.now();
      const rows = await reproduceOnThreads({ trials, seed, ...coreOptions(opts), ...simulationChoices(opts) }, (done, total) => {
        const w = 30, k = Math.round((w * done) / total);
        process.stderr.write(`\r[${'#'.repeat(k)}${'.'.repeat(w - k)}] ${done}/${total} cells`);
      });
      process.stderr.write(`\nreproduced in ${((performance.now() - t0) / 1000).toFixed(1)} s\n`);
      const csv = await jf.reproductionCsv(rows);
      if (!csv.ok) { process.stderr.write(`${csv.error.message} [${csv.error.code}]\n`); return 1; }
      if (opts.out) await writeFile(opts.out, csv.value); else process.stdout.write(csv.value);
      return 0;
    }
    default:
      throw new Error(`unknown command "${command}"\n${USAGE}`);
  }
}
