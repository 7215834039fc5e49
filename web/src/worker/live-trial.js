// The worker side of teaching mode's live trial (request type "liveTrial" in
// web/src/worker/handlers.js): simulate one virtual hinge joint (paper §2.1), estimate every axis
// method on it through the same pipeline real data takes, and score each against the exact axis
// with Eq. 3 — all in one round trip, so the page only draws.
//
// The library (jointfit.js, which holds the WebAssembly module) is passed in, so this file never
// pulls the module into the page bundle.
import { AXIS_METHODS } from '../lib/results.js';
import LIMITS from '../generated/limits.json' with { type: 'json' };
import { applyRigid, angleToExactDeg, EQ3_PLANE_OFFSET_MM } from '../lib/design-frame.js';
import { checkOption, rangeOf } from '../lib/schema.js';

// Every option is first held to the core's own types, names and ranges (schema.json: simulate,
// and estimate's fitStart, scoreInDesign's planeOffsetMm); the live view then keeps within
// narrower ranges of its own: frames up to the core's long trial (limits.json), so that each
// change of a control is answered at once.
export const LIVE_LIMITS = { romDeg: [0.5, rangeOf('simulate', 'romDeg')[1]], frames: [rangeOf('simulate', 'frames')[0], LIMITS.longTrialFrames], noiseSdMm: [0, 20] };
export const PLANES_LIMITS_MM = [1, 200];
/** Further trials (seeds seed+1 …) whose SARA axes give the mean shift drawn as the bias. */
export const BIAS_TRIALS_MAX = 50;

const fail = (code, message) => ({ ok: false, error: { code, message } });

function checkOptions(o) {
  if (!o || typeof o !== 'object') return 'options missing';
  for (const k of ['scenario', 'noise', 'romDeg', 'frames', 'noiseSdMm', 'seed']) {
    const bad = checkOption('simulate', k, o[k]);
    if (bad) return bad;
  }
  for (const [k, [lo, hi]] of Object.entries(LIVE_LIMITS))
    if (o[k] < lo || o[k] > hi) return `${k} must be a number in [${lo}, ${hi}], got ${o[k]}`;
  if (o.seed > 2 ** 52) return `seed must be a whole number ≥ 0, got ${o.seed}`;
  for (const [call, k] of [['simulate', 'layout'], ['simulate', 'angleLaw'], ['estimate', 'fitStart'], ['scoreInDesign', 'planeOffsetMm']]) {
    const bad = o[k] != null && checkOption(call, k, o[k]);
    if (bad) return bad;
  }
  if (o.planeOffsetMm != null && !(o.planeOffsetMm >= PLANES_LIMITS_MM[0] && o.planeOffsetMm <= PLANES_LIMITS_MM[1]))
    return `planeOffsetMm must be a number in [${PLANES_LIMITS_MM.join(', ')}], got ${o.planeOffsetMm}`;
  if (o.biasTrials != null && !(Number.isInteger(o.biasTrials) && o.biasTrials >= 0 && o.biasTrials <= BIAS_TRIALS_MAX))
    return `biasTrials must be a whole number from 0 to ${BIAS_TRIALS_MAX}, got ${o.biasTrials}`;
  return null;
}

// The SARA axis of further trials with the same settings (seeds seed+1 … seed+n), where each
// crosses the joint's plane z = 0: their mean is the systematic shift (errors-in-variables bias:
// the axis moves toward the noisy cluster), their spread the trial-to-trial scatter. u: the unit
// vector toward the moving cluster at the angle law's mean angle, as simulate gives it (the core's
// towardMovingCluster, simulation/axis_shift.h).
async function biasOf(jf, o, n, estimateOptions, u) {
  const crossings = [];
  let failed = 0;
  for (let k = 1; k <= n; k++) {
    const sim = await jf.simulate({ ...o, seed: o.seed + k });
    if (!sim.ok) return sim;
    const { trial, reference, moving, referenceDesign } = sim.value;
    const est = await jf.estimate(trial, { reference: Array.from(reference), moving: Array.from(moving), method: ['sara'], options: estimateOptions });
    if (!est.ok) return est;
    const r = est.value.results[0];
    if (r.status !== 'ok' || !r.axis) { failed++; continue; }
    const score = await jf.scoreInDesign(est.value.poses.reference.shape, referenceDesign, [r.axis.reference]);
    if (!score.ok) return score;
    const { point: p, direction: d } = score.value.axes[0];
    if (Math.abs(d[2]) < 1e-3 * Math.hypot(d[0], d[1], d[2])) { failed++; continue; }
    const s = -p[2] / d[2];
    crossings.push([p[0] + s * d[0], p[1] + s * d[1]]);
  }
  const m = crossings.length;
  const mean = [0, 1].map((c) => (m ? crossings.reduce((a, x) => a + x[c], 0) / m : NaN));
  const along = (x, v) => x[0] * v[0] + x[1] * v[1];
  const sd = (vals) => { const mu = vals.reduce((a, b) => a + b, 0) / vals.length; return Math.sqrt(vals.reduce((a, b) => a + (b - mu) ** 2, 0) / Math.max(1, vals.length - 1)); };
  return {
    ok: true,
    value: {
      method: 'sara', trials: n, failed, crossings, meanCrossing: mean, towardMoving: [u[0], u[1]],
      towardMovingMm: along(mean, u), towardMovingSdMm: m > 1 ? sd(crossings.map((x) => along(x, u))) : NaN,
      towardReferenceMm: mean[1], towardReferenceSdMm: m > 1 ? sd(crossings.map((x) => x[1])) : NaN,
    },
  };
}

/**
 * options: { scenario, noise, romDeg, frames, noiseSdMm, seed, layout?, angleLaw? } (SimulationOptions),
 * plus fitStart? (the geometric and cylinder fits' start), planeOffsetMm? (Eq. 3 planes, default
 * 10) and biasTrials? (default 0: no bias; else that many further trials give `bias`).
 * Returns { ok, value: { options, frames, markersDesign (Float32Array frames×8×3, mm, in the
 * design frame: the reference segment's frame, so scenario B's random translation is removed),
 * angleDeg (Float64Array, the true flexion angle per frame), romDeg (measured), framesUsed,
 * methods: [{ method, status, message, warnings, eq3Mm (Infinity = failed), angleErrorDeg,
 * axis: { point, direction } in the design frame }], bias: null | { method: 'sara', trials, failed,
 * crossings [[x, y] mm at z = 0], meanCrossing, towardMoving (unit, xy), towardMovingMm (mean
 * shift toward the moving cluster) and towardMovingSdMm, towardReferenceMm / SdMm (along +y) },
 * elapsedMs } }.
 */
export async function liveTrial(jf, options) {
  const t0 = performance.now();
  const bad = checkOptions(options);
  if (bad) return fail('invalid-input', bad);
  const { fitStart, planeOffsetMm = EQ3_PLANE_OFFSET_MM, biasTrials = 0, ...simOptions } = options;
  const estimateOptions = fitStart ? { fitStart } : {};
  const sim = await jf.simulate(simOptions);
  if (!sim.ok) return sim;
  const { trial, reference, moving, referenceDesign, angleDeg, towardMoving } = sim.value;
  const est = await jf.estimate(trial, { reference: Array.from(reference), moving: Array.from(moving), method: AXIS_METHODS, perFrame: true, options: estimateOptions });
  if (!est.ok) return est;
  const a = est.value;
  const refPoses = a.poses.reference;
  // Reference local frame -> design frame and Eq. 3, by the core, exactly as the grid scores.
  const ok = a.results.filter((r) => r.status === 'ok' && r.axis);
  const score = await jf.scoreInDesign(refPoses.shape, referenceDesign, ok.map((r) => r.axis.reference), planeOffsetMm);
  if (!score.ok) return score;
  const T_design_local = { R: score.value.R, t: score.value.t };
  const scored = new Map(ok.map((r, i) => [r.method, { axis: score.value.axes[i], eq3Mm: score.value.distances[i] }]));

  // Every marker in the design frame: design <- local <- lab via the reference pose of the frame.
  const F = trial.frames, M = trial.markers;
  const markersDesign = new Float32Array(F * M * 3).fill(NaN);
  const T = refPoses.transforms;
  for (let f = 0; f < F; f++) {
    const R = T.subarray(f * 12, f * 12 + 9), t = T.subarray(f * 12 + 9, f * 12 + 12);
    if (!Number.isFinite(R[0])) continue;
    for (let m = 0; m < M; m++) {
      const i = (f * M + m) * 3;
      const d = [trial.xyz[i] - t[0], trial.xyz[i + 1] - t[1], trial.xyz[i + 2] - t[2]];
      // local = Rᵀ (lab − t)
      const local = [0, 1, 2].map((c) => R[c] * d[0] + R[3 + c] * d[1] + R[6 + c] * d[2]);
      const p = applyRigid(T_design_local, local);
      markersDesign[i] = p[0]; markersDesign[i + 1] = p[1]; markersDesign[i + 2] = p[2];
    }
  }

  const methods = a.results.map((r) => {
    const o = { method: r.method, status: r.status, message: r.message, warnings: Array.from(r.warnings ?? []), eq3Mm: Infinity, angleErrorDeg: NaN, axis: null };
    if (r.status !== 'ok' || !r.axis) return o;
    const { axis, eq3Mm } = scored.get(r.method);
    o.axis = { point: Array.from(axis.point), direction: Array.from(axis.direction) };
    o.eq3Mm = eq3Mm;
    o.angleErrorDeg = angleToExactDeg(o.axis.direction);
    if (!Number.isFinite(o.eq3Mm)) {
      o.status = 'perpendicular';
      o.message = 'the estimate is perpendicular to the true axis, so it misses the Eq. 3 planes (a failure in the paper\'s count)';
    }
    return o;
  });
  let bias = null;
  if (biasTrials > 0) {
    const b = await biasOf(jf, simOptions, biasTrials, estimateOptions, towardMoving);
    if (!b.ok) return b;
    bias = b.value;
  }
  return {
    ok: true,
    value: {
      options: { ...options, planeOffsetMm }, frames: F, markers: M, markersDesign, angleDeg: Float64Array.from(angleDeg),
      romDeg: a.motion.romDeg, framesUsed: a.framesUsed, methods, bias, elapsedMs: performance.now() - t0,
    },
  };
}
