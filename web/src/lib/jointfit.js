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

export { AXIS_METHODS, CENTRE_METHODS, ALL_METHODS, SURVEY_METHODS, describe } from './results.js';
import { ALL_METHODS, AXIS_METHODS, CENTRE_METHODS, SURVEY_METHODS, parseFrameRange } from './results.js';

import { failure as fail } from './errors.js';
import { valuesOf } from './schema.js';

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

// readFile and openTrial: the bytes checked, read by the core, the answer completed.
async function readWith(bound, bytes, fileName) {
  let source = bytes;
  if (isByteSource(bytes)) source = guardedSource(bytes);
  else if (!(bytes instanceof Uint8Array)) {
    if (bytes instanceof ArrayBuffer) source = bytes = new Uint8Array(bytes);
    else return fail('invalid-input', `${bound === 'readFile' ? 'readTrial' : bound} expects the file bytes as a Uint8Array or ArrayBuffer, or a source { size, read(offset, length) }`);
  }
  if ((source.length ?? source.size) === 0) return fail('empty', `${fileName || 'the file'} is empty (0 bytes)`);
  const r = await call((M) => {
    const out = M[bound](source, String(fileName));
    if (!out.ok && out.error.code === 'io' && source.failure) out.error.message += `: ${source.failure.message ?? source.failure}`;
    if (out.ok && Number.isInteger(out.value.handle)) keepView(M, out.value.trial, out.value.handle);
    return out;
  });
  if (!r.ok) return r;
  r.value.fileName = fileName;
  r.value.gaps = Array.from(r.value.gaps);
  return r;
}

// A file read a piece at a time: { size, read(offset, length) -> Uint8Array of that length }.
const isByteSource = (b) => typeof b?.read === 'function' && Number.isSafeInteger(b?.size) && b.size >= 0;

// The caller's source as the core pulls it: a piece that is not a Uint8Array of the length asked
// for, or a read that throws, becomes null (the core then stops with an 'io' error naming the
// offset), so that no exception ever unwinds through the module.
function guardedSource(src) {
  const g = {
    size: src.size,
    failure: null,
    read(offset, length) {
      try {
        const piece = src.read(offset, length);
        if (piece instanceof Uint8Array && piece.length === length) return piece;
        g.failure = new Error(`the source gave ${piece?.length ?? 'no'} bytes for ${length} at ${offset}`);
      } catch (e) {
        g.failure = e;
      }
      return null;
    },
  };
  return g;
}

// Handles of the trials kept by openTrial and not yet released.
const openHandles = new Set();

// A kept trial's xyz is a view of its marker data in the module's memory, not a copy. Growing
// that memory replaces its buffer (older views then read as empty), so the view is rebuilt from
// the current buffer on each access; after releaseTrial the data is gone and reading it throws.
function keepView(M, trial, handle) {
  const { byteOffset, length } = trial.xyz;
  openHandles.add(handle);
  trial.handle = handle;
  let view = trial.xyz;
  Object.defineProperty(trial, 'xyz', {
    enumerable: false,  // not cloned or transferred with the trial (postMessage): send a copy
    get() {
      if (!openHandles.has(handle)) throw new Error(`trial handle ${handle} was released: its marker data is gone`);
      if (view.buffer !== M.HEAPF64.buffer) view = new Float64Array(M.HEAPF64.buffer, byteOffset, length);
      return view;
    },
  });
}

/**
 * Reads a C3D or text export (format detected from the content). bytes: a Uint8Array or
 * ArrayBuffer, or a source { size, read(offset, length) -> Uint8Array } pulled a few MB at a
 * time, so that the whole file need never be in memory (the command line reads files so); a
 * source that fails gives the error 'io'.
 */
export function readTrial(bytes, fileName = '') {
  return readWith('readFile', bytes, fileName);
}

/**
 * Reads a file like readTrial and keeps the decoded trial in the module's memory for the
 * session: the value is readTrial's plus `handle`. Its trial.xyz is a view of the kept data
 * (no copy; not enumerable, so postMessage leaves it out: copy it to send it), readable until
 * releaseTrial. Pass { handle, frames, markers, labels,
 * firstFrame } (or value.trial with `handle` set, as here) to estimate, detectSegments and convert
 * instead of the whole trial: nothing is copied in again. releaseTrial(handle) frees it.
 */
export function openTrial(bytes, fileName = '') {
  return readWith('openTrial', bytes, fileName);
}

/** Frees a trial kept by openTrial; value: whether it was open. */
export function releaseTrial(handle) {
  openHandles.delete(handle);
  return call((M) => M.releaseTrial(handle));
}

const isKept = (trial) => Number.isInteger(trial?.handle);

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
    const m = parseFrameRange(frames);
    if (!m) return { error: `frame range "${frames}" is not FIRST-LAST` };
    [first, last] = m;
  } else if (Array.isArray(frames)) [first, last] = frames;
  else ({ first, last } = frames);
  const lo = trial.firstFrame, hi = trial.firstFrame + trial.frames - 1;
  if (!Number.isInteger(first) || !Number.isInteger(last) || first > last || first < lo || last > hi)
    return { error: `frame range ${first}-${last} is outside the file's frames ${lo}-${hi}` };
  return { first: first - lo, last: last - lo };
}

/**
 * The method when none is asked for, by the core's rule (analysis/segments.h functionalMethodFor,
 * the segment suggestion's too): SCoRE for a hip, shoulder or wrist, SARA for a knee, ankle or
 * elbow; with no joint named, SCoRE for a ball-like motion, else SARA. joint: a joint's name or
 * null; jointKind: the hinge-or-ball reading's kind ('hinge' | 'ball' | 'unclear') or null.
 * Value: { method, reason }.
 */
export function defaultMethod(joint, jointKind = null) {
  return call((M) => M.defaultMethod({ joint: joint ?? null, jointKind: jointKind ?? null }));
}

/**
 * Side and joint named by a file name, by the core's rule (analysis/anatomy.h sideFromFileName,
 * jointFromFileName): "Test_func_rknee.c3d" -> { side: 'right', joint: 'knee' }; null where the
 * name says none, and for the joint when it names two ("knee_and_hip.c3d").
 */
export function identityFromFileName(fileName) {
  return call((M) => M.identityFromFileName(fileName));
}

/**
 * The labels virtual markers get (core: analysis/virtual_markers.h defaultVirtualLabels): side
 * letter + joint letter + JC / AX_LAT / AX_MED (RKJC, RKAX_LAT, RKAX_MED; RHJC), the neutral JC1
 * for a joint of unknown kind; `labels` instead, checked (3 for an axis, 1 for a centre); with
 * movingCopy the moving segment's copies after them. query: { kind: 'axis' | 'centre', side,
 * joint, labels, movingCopy }. Value: the labels, in the order writeVirtualMarkers writes them.
 */
export function virtualLabels(query) {
  return call((M) => M.virtualLabels(query));
}

/** Most simulated trials one estimate may ask for (the expected error; about 100 is the default use). */
export const MAX_ACCURACY_TRIALS = 10000;

/**
 * Estimates the joint axis or centre.
 * @param trial    { frames, markers, labels, xyz, firstFrame }
 * @param request  { reference, moving (labels or indices), method ('sara' | ... | 'all' | 'auto' (follows the joint) | [..]),
 *                   frames ('F-L' | [F, L] | {first, last}, file frame numbers), atFrame (file frame),
 *                   bootstrap (resamples), bootstrapMode (schema.json's enums.bootstrapMode, the first the default),
 *                   accuracy (simulated trials for the expected error, 0: none; see analysis/accuracy.h),
 *                   artefactPrior (enums.artefactPrior, the first the default: the angle-locked artefact the
 *                   expected error adds as a literature prior),
 *                   options (see EstimateOptions in the core),
 *                   perFrame (also return per-frame poses, residuals and angles, for plots and the viewer),
 *                   dropNonRigid (re-estimate without the markers that are not rigid with their segment),
 *                   side ('left' | 'right'; else from the labels or fileName), joint ('knee' | 'hip'),
 *                   landmarks (one or two labels or indices: the axis point nearest their midpoint),
 *                   fileName (its side/joint words are used when the labels name none) }
 */
export async function estimate(trial, request = {}, onProgress = undefined) {
  if (!trial || !(isKept(trial) || trial.xyz instanceof Float64Array)) return fail('invalid-input', 'estimate needs a trial with Float64Array xyz (or the handle of one kept by openTrial)');
  const ref = resolveMarkers(trial, request.reference, 'reference');
  if (ref.error) return fail('invalid-input', ref.error);
  const mov = resolveMarkers(trial, request.moving, 'moving');
  if (mov.error) return fail('invalid-input', mov.error);
  let methods = request.method ?? 'sara';
  if (methods === 'auto') {
    // The default method follows the joint: one cheap SARA pass tells the joint (labels, file
    // name, --joint) and the hinge-or-ball reading; then SCoRE for a hip or a ball-like motion,
    // SARA for a knee, a hinge or an unclear motion.
    const probe = await estimate(trial, { reference: request.reference, moving: request.moving, method: 'sara', frames: request.frames,
      side: request.side, joint: request.joint, fileName: request.fileName, options: request.options, dropNonRigid: request.dropNonRigid });
    if (!probe.ok) return probe;
    const x = probe.value.results[0];
    const pick = await defaultMethod(x.joint, x.jointReading?.kind);
    if (!pick.ok) return pick;
    const r = await estimate(trial, { ...request, method: pick.value.method });
    if (r.ok) for (const res of r.value.results) res.defaultMethodReason = pick.value.reason;
    return r;
  }
  if (methods === 'all') methods = SURVEY_METHODS;  // the survey's and the centres: fused on request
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
  let landmarks;
  if (request.landmarks != null) {
    const lm = resolveMarkers(trial, request.landmarks, 'landmark');
    if (lm.error) return fail('invalid-input', lm.error.replace('the landmark segment has no markers', 'no landmarks given').replace("the landmark segment's marker", 'the landmark'));
    if (lm.indices.length > 2) return fail('invalid-input', `give one or two landmarks, got ${lm.indices.length}`);
    landmarks = lm.indices;
  }
  if (request.side != null && request.side !== 'left' && request.side !== 'right') return fail('invalid-input', `side "${request.side}" is not one of left, right`);
  // The joint's name is checked by the core (analysis/anatomy.h jointFromName).
  const anatomy = {};
  if (request.side != null) anatomy.side = request.side;
  if (request.joint != null) anatomy.joint = request.joint;
  if (landmarks) anatomy.landmarks = landmarks;
  if (request.fileName ?? trial.fileName) anatomy.fileName = String(request.fileName ?? trial.fileName);
  // A static trial ({ bytes, fileName }) whose landmarks give the prior (the session's).
  if (request.priorTrial != null) {
    if (!(request.priorTrial.bytes instanceof Uint8Array)) return fail('invalid-input', 'priorTrial needs { bytes: Uint8Array, fileName }');
    anatomy.priorTrial = { bytes: request.priorTrial.bytes, fileName: String(request.priorTrial.fileName ?? '') };
  }
  // The anatomical prior of the `fused` method (analysis/fusion.h): 'anatomical' (default) or 'none'.
  if (request.prior != null) {
    if (request.prior !== 'none' && request.prior !== 'anatomical') return fail('invalid-input', `prior "${request.prior}" is not one of anatomical, none`);
    anatomy.prior = request.prior;
  }
  const options = { ...(request.options ?? {}) };
  if (request.bootstrap != null) options.bootstrap = request.bootstrap;
  if (request.bootstrapMode != null) options.bootstrapMode = request.bootstrapMode;
  if (request.accuracy != null) options.accuracy = request.accuracy;
  if (request.artefactPrior != null) options.artefactPrior = request.artefactPrior;
  for (const [key, what] of [['artefactPrior', 'artefact prior'], ['bootstrapMode', 'bootstrap mode']])
    if (options[key] != null && !valuesOf('estimate', key).includes(options[key]))
      return fail('invalid-input', `${what} "${options[key]}" is not one of ${valuesOf('estimate', key).join(', ')}`);
  if (options.accuracy != null && !(Number.isInteger(options.accuracy) && options.accuracy >= 0 && options.accuracy <= MAX_ACCURACY_TRIALS))
    return fail('invalid-input', `accuracy trials must be an integer from 0 to ${MAX_ACCURACY_TRIALS}, got ${options.accuracy}`);
  for (const [k, v] of Object.entries(options))
    if (typeof v === 'number' && !Number.isFinite(v)) return fail('invalid-input', `option ${k} is not a finite number`);
  const args = { reference: ref.indices, moving: mov.indices, first: range.first, last: range.last, atFrame, methods, options,
    perFrame: Boolean(request.perFrame), dropNonRigid: Boolean(request.dropNonRigid), ...anatomy };
  // A kept trial: one call for every method, the poses computed once, onProgress(done, total,
  // stage) called from inside it before each method (and before each expected error).
  const r = await call((M) => (isKept(trial) ? M.analyseKept(trial.handle, args, onProgress)
    : M.analyse(trial.xyz, trial.frames, trial.markers, trial.labels, args)));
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
    res.centreLandmarks = Array.from(res.centreLandmarks ?? [], (i) => trial.labels[i]);
  }
  for (const seg of ['reference', 'moving']) {
    const p = v.poses[seg];
    p.labels = Array.from(p.markers, (i) => trial.labels[i]);
    if (p.nonRigidFrames) p.nonRigidFrames = Int32Array.from(p.nonRigidFrames, (f) => f + off);
  }
  return r;
}

/**
 * Suggested rigid clusters and the two segments of the joint, with labels; also the side, joint,
 * default method and proposed landmarks (analysis/segments.h). options: { fileName, side, joint }.
 * When no pair is found: the error 'no-suggestion', with the clusters (labelled) and the still
 * markers found in error.clusters and error.stillLabels.
 */
export async function detectSegments(trial, options = {}) {
  const o = {};
  const fileName = options.fileName ?? trial.fileName;
  if (fileName) o.fileName = String(fileName);
  if (options.side != null) o.side = options.side;
  if (options.joint != null) o.joint = options.joint;
  const r = await call((M) => (isKept(trial) ? M.suggestSegmentsKept(trial.handle, o)
    : M.suggestSegments(trial.xyz, trial.frames, trial.markers, trial.labels, o)));
  const label = (clusters) => { for (const c of clusters ?? []) c.labels = Array.from(c.markers, (i) => trial.labels[i]); };
  // No suggestion is an error ('no-suggestion') that still lists the clusters found.
  if (!r.ok) {
    label(r.error.clusters);
    if (r.error.stillMarkers) r.error.stillLabels = Array.from(r.error.stillMarkers, (i) => trial.labels[i]);
    return r;
  }
  const v = r.value;
  label(v.clusters);
  v.landmarkLabels = Array.from(v.landmarks, (i) => trial.labels[i]);
  v.stillLabels = Array.from(v.stillMarkers, (i) => trial.labels[i]);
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
 * against the exact axis, its planes at ±planeOffsetMm (default 10, the paper's). Returns { R
 * (row-major), t, axes (design frame), distances (mm; Infinity = perpendicular, a failure) }.
 */
export function scoreInDesign(shapeLocal, referenceDesign, axes, planeOffsetMm = 10) {
  return call((M) => M.scoreInDesign(shapeLocal, referenceDesign, axes, planeOffsetMm));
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
 * The reproduction CSV of summariseCell's rows, byte for byte as the native program writes it
 * (core: simulation/reproduction.h reproductionCsv). Value: the text.
 */
export function reproductionCsv(rows) {
  return call((M) => M.reproductionCsv(rows));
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
  if (isKept(trial)) return call((M) => M.writeTextKept(trial.handle, format));
  return call((M) => M.writeText(trial.xyz, trial.frames, trial.markers, trial.labels, trial.rateHz ?? 0,
    trial.firstFrame ?? 1, format));
}

// ---- teaching mode ---------------------------------------------------------------------------

/**
 * Teaching mode's study of the fusion at one RoM (core: analysis/fusion_study.h): simulated
 * subjects of a virtual knee (the paper's hinge with palpated epicondyles) or hip (a pelvis with
 * Harrington's regression), each analysed with `fused` and scored against the truth. options:
 * { joint: 'knee' | 'hip', romDeg, trials, frames, artefactMm, accuracyTrials, seed }. Value: {
 * romDeg, trials, failures, functionalMm / anatomicalMm / fusedMm: { p25, median, p75 },
 * coverage (share of subjects whose fused p95 covers the true error), anatomicalWeight (median),
 * disagreements, scores: per subject }.
 */
export function fusionStudy(options = {}) {
  return call((M) => M.fusionStudy(options));
}

/** The RoMs teaching mode sweeps for 'knee' or 'hip' (from the core). */
export async function fusionStudyRoms(joint) {
  const r = await call((M) => M.fusionStudyRoms(String(joint)));
  return r.ok ? { ok: true, value: Array.from(r.value) } : r;
}

// ---- virtual markers ------------------------------------------------------------------------

/**
 * The file `bytes` written back with virtual markers (core: analysis/virtual_markers.h):
 * 'c3d' keeps the original C3D unchanged and appends the points; 'trc' / 'csv' write its markers
 * plus the virtual ones. joints: see virtualJoint() in ./session.js. Value: { bytes (Uint8Array),
 * labels, missingFrames (per added marker), frames }.
 */
export async function writeVirtualMarkers(bytes, fileName, joints, format = 'c3d') {
  if (bytes instanceof ArrayBuffer) bytes = new Uint8Array(bytes);
  if (!(bytes instanceof Uint8Array)) return fail('invalid-input', 'writeVirtualMarkers expects the file bytes as a Uint8Array or ArrayBuffer');
  if (!Array.isArray(joints) || joints.length === 0) return fail('invalid-input', 'writeVirtualMarkers needs at least one joint');
  return call((M) => M.writeVirtualMarkers(bytes, String(fileName), joints, format));
}

/**
 * Two hip centres written into a file (a session's static trial with RHJC and LHJC) compared in
 * its pelvis frame (core: analysis/prior.h checkHipCentres): { frames, right, left,
 * predictedRight, predictedLeft (mm), mirrorMm (right against the mirrored left),
 * rightFromPredictionMm, leftFromPredictionMm (against Harrington et al. 2007) }.
 */
export async function checkHipCentres(bytes, fileName, rightLabel, leftLabel) {
  if (bytes instanceof ArrayBuffer) bytes = new Uint8Array(bytes);
  if (!(bytes instanceof Uint8Array)) return fail('invalid-input', 'checkHipCentres expects the file bytes as a Uint8Array or ArrayBuffer');
  return call((M) => M.checkHipCentres(bytes, String(fileName), String(rightLabel), String(leftLabel)));
}

