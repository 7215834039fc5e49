// The JavaScript face of the jointfit core. The page, the worker and the command line use this
// library and nothing else talks to the WebAssembly module. Every function returns
// { ok: true, value } or { ok: false, error: { code, message } } and never throws for bad input.
//
// Conventions: lengths in mm; frame numbers are the file's own (trial.firstFrame is the number of
// the first frame); marker data is one Float64Array, frames x markers x 3, NaN = missing.
import createJointfit from '../wasm/jointfit.mjs';

let modulePromise = null;
let moduleOptions = () => ({});

/**
 * Options for creating the Emscripten module (e.g. { wasmBinary }), as a function that may
 * return a promise; called once, before the module loads. The web worker uses it to hand over
 * the wasm it unpacked itself.
 */
export function configureModule(fn) {
  moduleOptions = fn;
}

/** Loads the WebAssembly module once (memoised). */
export function loadModule() {
  if (!modulePromise) {
    modulePromise = Promise.resolve().then(moduleOptions).then((o) => createJointfit(o)).catch((e) => {
      modulePromise = null;
      throw e;
    });
  }
  return modulePromise;
}

export { AXIS_METHODS, CENTRE_METHODS, ALL_METHODS, describe, formatG, reproductionCsv } from './results.js';
import { ALL_METHODS, AXIS_METHODS, CENTRE_METHODS } from './results.js';

import { failure as fail } from './errors.js';

// Runs a bound call, turning a trap or an escaped exception into an error result.
async function call(fn) {
  let M;
  try {
    M = await loadModule();
  } catch (e) {
    return fail('module-load', `the WebAssembly module could not be loaded: ${e?.message ?? e}`);
  }
  try {
    return fn(M);
  } catch (e) {
    return fail('internal', `internal error in the core: ${e?.message ?? String(e)}`);
  }
}

// ---- format detection and reading ----------------------------------------------------------

/** Reads a C3D or text export (format detected from the content). */
export async function readTrial(bytes, fileName = '') {
  if (!(bytes instanceof Uint8Array)) {
    if (bytes instanceof ArrayBuffer) bytes = new Uint8Array(bytes);
    else return fail('invalid-input', 'readTrial expects the file bytes as a Uint8Array or ArrayBuffer');
  }
  if (bytes.length === 0) return fail('empty', `${fileName || 'the file'} is empty (0 bytes)`);
  const r = await call((M) => M.readFile(bytes, String(fileName)));
  if (!r.ok) return r;
  r.value.fileName = fileName;
  r.value.gaps = Array.from(r.value.gaps);
  return r;
}

// ---- estimation ---------------------------------------------------------------------------

function resolveMarkers(trial, list, role) {
  if (!Array.isArray(list) || list.length === 0) return { error: `the ${role} segment has no markers` };
  const out = [];
  for (const item of list) {
    if (typeof item === 'number' && Number.isInteger(item) && item >= 0 && item < trial.markers) out.push(item);
    else if (typeof item === 'string') {
      const i = trial.labels.indexOf(item);
      if (i < 0) {
        const near = trial.labels.filter((l) => l.toLowerCase().includes(item.toLowerCase())).slice(0, 5);
        return { error: `the ${role} segment's marker "${item}" is not in the file` + (near.length ? ` (did you mean ${near.join(', ')}?)` : '') };
      }
      out.push(i);
    } else return { error: `the ${role} segment's marker ${JSON.stringify(item)} is not a label or index` };
  }
  return { indices: out };
}

function parseFrames(trial, frames) {
  if (frames == null) return { first: -1, last: -1 };
  let first, last;
  if (typeof frames === 'string') {
    const m = /^\s*(\d+)\s*-\s*(\d+)\s*$/.exec(frames);
    if (!m) return { error: `frame range "${frames}" is not FIRST-LAST` };
    first = Number(m[1]); last = Number(m[2]);
  } else if (Array.isArray(frames)) [first, last] = frames;
  else ({ first, last } = frames);
  const lo = trial.firstFrame, hi = trial.firstFrame + trial.frames - 1;
  if (!Number.isInteger(first) || !Number.isInteger(last) || first > last || first < lo || last > hi)
    return { error: `frame range ${first}-${last} is outside the file's frames ${lo}-${hi}` };
  return { first: first - lo, last: last - lo };
}

/** Most simulated trials one estimate may ask for (the expected error; about 100 is the default use). */
export const MAX_ACCURACY_TRIALS = 10000;

/**
 * Estimates the joint axis or centre.
 * @param trial    { frames, markers, labels, xyz, firstFrame }
 * @param request  { reference, moving (labels or indices), method ('sara' | ... | 'all' | [..]),
 *                   frames ('F-L' | [F, L] | {first, last}, file frame numbers), atFrame (file frame),
 *                   bootstrap (resamples), bootstrapMode ('block' (default) | 'frames'),
 *                   accuracy (simulated trials for the expected error, 0: none; see analysis/accuracy.h),
 *                   options (see EstimateOptions in the core),
 *                   perFrame (also return per-frame poses, residuals and angles, for plots and the viewer),
 *                   dropNonRigid (re-estimate without the markers that are not rigid with their segment) }
 */
export async function estimate(trial, request = {}) {
  if (!trial || !(trial.xyz instanceof Float64Array)) return fail('invalid-input', 'estimate needs a trial with Float64Array xyz');
  const ref = resolveMarkers(trial, request.reference, 'reference');
  if (ref.error) return fail('invalid-input', ref.error);
  const mov = resolveMarkers(trial, request.moving, 'moving');
  if (mov.error) return fail('invalid-input', mov.error);
  let methods = request.method ?? 'sara';
  if (methods === 'all') methods = ALL_METHODS;
  else if (methods === 'axes') methods = AXIS_METHODS;
  else if (methods === 'centres') methods = CENTRE_METHODS;
  if (!Array.isArray(methods)) methods = [methods];
  for (const m of methods)
    if (!ALL_METHODS.includes(m)) return fail('invalid-input', `unknown method "${m}" (one of ${ALL_METHODS.join(', ')}, all)`);
  const range = parseFrames(trial, request.frames);
  if (range.error) return fail('invalid-input', range.error);
  let atFrame = -1;
  if (request.atFrame != null) {
    if (!Number.isInteger(request.atFrame)) return fail('invalid-input', `--at-frame ${request.atFrame} is not a frame number`);
    if (request.atFrame < trial.firstFrame) return fail('invalid-input', `--at-frame ${request.atFrame} is before the file's first frame ${trial.firstFrame}`);
    atFrame = request.atFrame - trial.firstFrame;
  }
  const options = { ...(request.options ?? {}) };
  if (request.bootstrap != null) options.bootstrap = request.bootstrap;
  if (request.bootstrapMode != null) options.bootstrapMode = request.bootstrapMode;
  if (request.accuracy != null) options.accuracy = request.accuracy;
  if (options.bootstrapMode != null && options.bootstrapMode !== 'block' && options.bootstrapMode !== 'frames')
    return fail('invalid-input', `bootstrap mode "${options.bootstrapMode}" is not one of block, frames`);
  if (options.accuracy != null && !(Number.isInteger(options.accuracy) && options.accuracy >= 0 && options.accuracy <= MAX_ACCURACY_TRIALS))
    return fail('invalid-input', `accuracy trials must be an integer from 0 to ${MAX_ACCURACY_TRIALS}, got ${options.accuracy}`);
  for (const [k, v] of Object.entries(options))
    if (typeof v === 'number' && !Number.isFinite(v)) return fail('invalid-input', `option ${k} is not a finite number`);
  const r = await call((M) => M.analyse(trial.xyz, trial.frames, trial.markers, trial.labels,
    { reference: ref.indices, moving: mov.indices, first: range.first, last: range.last, atFrame, methods, options,
      perFrame: Boolean(request.perFrame), dropNonRigid: Boolean(request.dropNonRigid) }));
  if (!r.ok) return r;
  // Trial indices -> the file's frame numbers.
  const v = r.value;
  const off = trial.firstFrame;
  v.atFrame += off;
  if (v.frames) v.frames = Int32Array.from(v.frames, (f) => f + off);
  for (const res of v.results) {
    res.nonRigidMarkers = v.nonRigidMarkers;
    if (request.dropNonRigid) res.droppedMarkers = v.droppedMarkers;
    if (res.axis) res.axis.lab.frame += off;
    if (res.centre) res.centre.frame += off;
  }
  for (const seg of ['reference', 'moving']) {
    const p = v.poses[seg];
    p.labels = Array.from(p.markers, (i) => trial.labels[i]);
    if (p.nonRigidFrames) p.nonRigidFrames = Int32Array.from(p.nonRigidFrames, (f) => f + off);
  }
  return r;
}

/**
 * Suggested rigid clusters and the two segments of the joint, with labels. When no pair is found:
 * the error 'no-suggestion', with the clusters found (labelled) in error.clusters.
 */
export async function detectSegments(trial) {
  const r = await call((M) => M.suggestSegments(trial.xyz, trial.frames, trial.markers, trial.labels));
  const label = (clusters) => { for (const c of clusters ?? []) c.labels = Array.from(c.markers, (i) => trial.labels[i]); };
  // No suggestion is an error ('no-suggestion') that still lists the clusters found.
  if (!r.ok) { label(r.error.clusters); return r; }
  const v = r.value;
  label(v.clusters);
  v.referenceLabels = v.reference >= 0 ? v.clusters[v.reference].labels : [];
  v.movingLabels = v.moving >= 0 ? v.clusters[v.moving].labels : [];
  return r;
}

// ---- simulation and the paper's experiment -----------------------------------------------

/** One virtual hinge joint trial (paper §2.1); options as SimulationOptions in the core. */
export function simulate(options = {}) {
  return call((M) => M.simulate(options));
}

/**
 * Scores axes found on a simulated trial as the reproduction grid does: the reference segment's
 * shape (local frame, from estimate()'s poses) is fitted onto the design markers, each axis
 * ({point, direction} in the local frame) is mapped into the design frame and scored by Eq. 3
 * against the exact axis. Returns { R (row-major), t, axes (design frame), distances (mm;
 * Infinity = perpendicular, a failure) }.
 */
export function scoreInDesign(shapeLocal, referenceDesign, axes) {
  return call((M) => M.scoreInDesign(shapeLocal, referenceDesign, axes));
}

/** The reproduction grid: 36 cells and the ten axis methods. */
export function reproductionGrid() {
  return call((M) => M.reproductionGrid());
}

/** Eq. 3 distances (mm) of trials [begin, end) of one cell, [trial][method]; Infinity = failure. */
export function reproduceCell(options, cell, begin, end) {
  return call((M) => M.reproduceCell(options, cell, begin, end));
}

/** One row per method for a cell from all its trials' distances. */
export function summariseCell(cell, distances, trials) {
  return call((M) => M.summariseCell(cell, distances, trials));
}

/**
 * The whole grid in this thread. options: { trials, seed, ... }; onProgress(done, total).
 * Returns rows { scenario, noise, romDeg, method, rmsCm, trials, failures }.
 */
export async function reproduce(options = {}, onProgress = () => {}) {
  const trials = options.trials ?? 1000;
  if (!Number.isInteger(trials) || trials < 1) return fail('invalid-input', 'trials must be a positive integer');
  const grid = await reproductionGrid();
  if (!grid.ok) return grid;
  const cells = grid.value.cells.length;
  const rows = [];
  for (let c = 0; c < cells; c++) {
    const d = await reproduceCell({ ...options, trials }, c, 0, trials);
    if (!d.ok) return d;
    const s = await summariseCell(c, d.value, trials);
    if (!s.ok) return s;
    rows.push(...s.value);
    onProgress(c + 1, cells);
  }
  return { ok: true, value: rows };
}

// ---- conversion -----------------------------------------------------------------------------

/** The trial's markers as Vicon-style CSV or OpenSim TRC text (mm, missing samples empty). */
export function convert(trial, format) {
  return call((M) => M.writeText(trial.xyz, trial.frames, trial.markers, trial.labels, trial.rateHz ?? 0,
    trial.firstFrame ?? 1, format));
}
