// The worker's side of the one message protocol (types: protocol.d.ts): a request { id, type, data } yields progress
// messages { id, type: 'progress', done, total, stage } and then exactly one
// { id, type: 'result', ok, value | error }. Every core call goes through the jointfit library,
// which never throws for bad input; anything that does throw here is reported, not lost.
import * as jf from '../lib/jointfit.js';
import { buffersOf } from './transfer.js';
import { liveTrial } from './live-trial.js';

// The trial this worker keeps in its module (openTrial): one per worker, released when the next
// file replaces it. The page then sends { handle, frames, markers, labels, firstFrame } instead
// of the trial's marker data.
let keptHandle = null;

async function openTrial({ bytes, fileName }) {
  // The new file first: a file that cannot be read leaves the loaded trial open (the page keeps
  // showing it and estimating on it).
  const r = await jf.openTrial(new Uint8Array(bytes), fileName);
  if (!r.ok) return r;
  if (keptHandle !== null) await jf.releaseTrial(keptHandle);
  keptHandle = r.value.handle;
  // The page cannot see this worker's memory, so it gets its own copy of the marker data, to
  // draw with (every computation refers to the kept trial): float32, half the bytes of the kept
  // doubles, far below what a drawing resolves (C3D float storage is float32 to begin with).
  const t = r.value.trial;
  r.value.trial = { frames: t.frames, markers: t.markers, labels: t.labels, rateHz: t.rateHz, firstFrame: t.firstFrame,
    handle: t.handle, xyz: new Float32Array(t.xyz) };
  return r;
}

// The core's hot code, warmed on a short simulated trial while the page waits for a file. V8
// runs a WebAssembly function in its baseline tier until it has been called often enough, and a
// long call stays in the tier it started in: a large trial's first cluster search took about
// 1.5 times as long as its second (1.0 s against 0.65 s on the 208 MB C3D in Node). The trial is
// opened under its own handle and released; the trial the page keeps is not touched.
async function warmUp() {
  const sim = await jf.simulate({ scenario: 'B', frames: 3000, noiseSdMm: 0.5, seed: 1 });
  if (!sim.ok) return sim;
  const csv = await jf.convert(sim.value.trial, 'csv');
  if (!csv.ok) return csv;
  const bytes = new TextEncoder().encode(csv.value);
  for (let i = 0; i < 2; i++) {
    const o = await jf.openTrial(bytes, 'warm-up.csv');
    if (!o.ok) return o;
    const s = await jf.detectSegments(o.value.trial);
    const e = s.ok ? await jf.estimate(o.value.trial, { reference: s.value.referenceLabels, moving: s.value.movingLabels, method: 'sara', bootstrap: 0, accuracy: 0 }) : s;
    await jf.releaseTrial(o.value.handle);
    if (!e.ok) return e;
  }
  return { ok: true, value: 'warm' };
}

// The grid's hot code, warmed on two trials of one cell (teaching mode asks for it when it opens,
// before the user runs the experiment). A chunk of the grid is one long core call, so the first
// chunk a worker runs would otherwise start every function in the baseline tier: a cold worker's
// first 25 trials took about 3 times as long as the next 25 (0.4-0.5 s against 0.15 in Node).
async function warmGrid() {
  const r = await jf.reproduceCell({ trials: 2, seed: 1 }, 0, 0, 2);
  return r.ok ? { ok: true, value: 'warm' } : r;
}

// A kept trial: every method in one call (the poses computed once), with progress per method
// reported from inside it. A trial sent whole (stateless): one method at a time, so that the page
// still sees progress; the results are the same (each method sees the same poses).
async function* estimate({ trial, request }, progress) {
  if (!trial || !request) return { ok: false, error: { code: 'invalid-input', message: 'estimate needs { trial, request }' } };
  if (Number.isInteger(trial.handle))
    return jf.estimate(trial, request, (done, total, stage) => progress?.({ done, total, stage }));
  const methods = request.method === 'all' ? jf.ALL_METHODS : request.method === 'axes' ? jf.AXIS_METHODS
    : request.method === 'centres' ? jf.CENTRE_METHODS : Array.isArray(request.method) ? request.method : [request.method ?? 'sara'];
  // The expected error (request.accuracy simulated trials) is a second step per method, so that
  // progress moves while it runs: the method with its bootstrap, then its simulation alone.
  const accuracy = request.accuracy ?? request.options?.accuracy ?? 0;
  const steps = accuracy > 0 ? 2 : 1, total = methods.length * steps;
  let first = null;
  for (let i = 0; i < methods.length; i++) {
    yield { progress: { done: i * steps, total, stage: methods[i] } };
    const r = await jf.estimate(trial, { ...request, method: methods[i], accuracy: 0, perFrame: i === 0 && request.perFrame });
    if (!r.ok) return r;
    if (accuracy > 0 && r.value.results[0].status === 'ok') {
      yield { progress: { done: i * steps + 1, total, stage: `${methods[i]}: expected error (${accuracy} simulated trials)` } };
      const a = await jf.estimate(trial, { ...request, method: methods[i], bootstrap: 0, accuracy, perFrame: false });
      if (!a.ok) return a;
      if (a.value.results[0].accuracy) r.value.results[0].accuracy = a.value.results[0].accuracy;
    }
    if (!first) first = r;
    else first.value.results.push(...r.value.results);
  }
  return first;
}

const simple = {
  readTrial: ({ bytes, fileName }) => jf.readTrial(new Uint8Array(bytes), fileName),
  openTrial,
  detectSegments: ({ trial, options }) => (trial?.xyz instanceof Float64Array || Number.isInteger(trial?.handle) ? jf.detectSegments(trial, options)
    : { ok: false, error: { code: 'invalid-input', message: 'detectSegments needs a trial with Float64Array xyz' } }),
  simulate: ({ options }) => jf.simulate(options),
  reproductionGrid: () => jf.reproductionGrid(),
  reproduceCell: ({ options, cell, begin, end }) => jf.reproduceCell(options, cell, begin, end),
  summariseCell: ({ cell, distances, trials }) => jf.summariseCell(cell, distances, trials),
  convert: ({ trial, format }) => jf.convert(trial, format),
  writeVirtualMarkers: ({ bytes, fileName, joints, format }) => jf.writeVirtualMarkers(new Uint8Array(bytes), fileName, joints, format),
  checkHipCentres: ({ bytes, fileName, right, left }) => jf.checkHipCentres(new Uint8Array(bytes), fileName, right, left),
  // The core's rules the page applies: side and joint from a file name, virtual-marker labels,
  // the reproduction CSV.
  identityFromFileName: ({ fileName }) => jf.identityFromFileName(fileName),
  virtualLabels: ({ query }) => jf.virtualLabels(query),
  reproductionCsv: ({ rows }) => jf.reproductionCsv(rows),
  // Teaching mode (web/src/worker/live-trial.js): one virtual-joint trial, every axis method, each
  // scored by Eq. 3 in the design frame, in one round trip.
  liveTrial: ({ options }) => liveTrial(jf, options),
  // Teaching mode's third section: the fusion study at one RoM (analysis/fusion_study.h).
  fusionStudy: ({ options }) => jf.fusionStudy(options),
  fusionStudyRoms: ({ joint }) => jf.fusionStudyRoms(joint),
  ping: async () => { await jf.loadModule(); return { ok: true, value: 'ready' }; },
  warmUp,
  warmGrid,
};

/**
 * Runs one request; yields progress objects and returns the outcome. progress({ done, total,
 * stage }), when given, receives the progress a request reports from inside one core call.
 */
export async function* handle(type, data, progress = undefined) {
  if (type === 'estimate') return yield* estimate(data, progress);
  const fn = simple[type];
  if (!fn) return { ok: false, error: { code: 'invalid-input', message: `unknown worker request "${type}"` } };
  return await fn(data ?? {});
}

/** Wires the protocol to a port ({ postMessage }); returns the onmessage handler. */
export function serve(port) {
  return async ({ data: msg }) => {
    const { id, type, data } = msg ?? {};
    let outcome;
    try {
      const it = handle(type, data, (p) => port.postMessage({ id, type: 'progress', ...p }));
      for (;;) {
        const step = await it.next();
        if (step.done) { outcome = step.value; break; }
        port.postMessage({ id, type: 'progress', ...step.value.progress });
      }
    } catch (e) {
      outcome = { ok: false, error: { code: 'internal', message: `worker error: ${e?.message ?? e}` } };
    }
    const reply = outcome.ok ? { id, type: 'result', ok: true, value: outcome.value } : { id, type: 'result', ok: false, error: outcome.error };
    // After an internal error (a trap in the core) the module's state cannot be trusted: ask the
    // page to replace this worker.
    if (!outcome.ok && outcome.error.code === 'internal') reply.fatal = true;
    port.postMessage(reply, [...buffersOf(outcome.value)]);
  };
}
