// The worker side of teaching mode's live trial (request type "liveTrial" in
// web/src/worker/handlers.js): simulate one virtual hinge joint (paper §2.1), estimate every axis
// method on it through the same pipeline real data takes, and score each against the exact axis
// with Eq. 3 — all in one round trip, so the page only draws.
//
// The library (jointfit.js, which holds the WebAssembly module) is passed in, so this file never
// pulls the module into the page bundle.
import { AXIS_METHODS } from '../lib/results.js';
import { applyRigid, angleToExactDeg } from './geometry.js';

export const LIVE_LIMITS = { romDeg: [0.5, 180], frames: [10, 20000], noiseSdMm: [0, 20] };

const fail = (code, message) => ({ ok: false, error: { code, message } });

function checkOptions(o) {
  if (!o || typeof o !== 'object') return 'options missing';
  if (!['A', 'B'].includes(o.scenario)) return `scenario must be A or B, got "${o.scenario}"`;
  if (!['independent', 'collective', 'combined'].includes(o.noise)) return `noise must be independent, collective or combined, got "${o.noise}"`;
  for (const [k, [lo, hi]] of Object.entries(LIVE_LIMITS)) {
    const v = o[k];
    if (typeof v !== 'number' || !Number.isFinite(v) || v < lo || v > hi) return `${k} must be a number in [${lo}, ${hi}], got ${v}`;
  }
  if (!Number.isInteger(o.frames)) return `frames must be a whole number, got ${o.frames}`;
  if (!Number.isInteger(o.seed) || o.seed < 0 || o.seed > 2 ** 52) return `seed must be a whole number ≥ 0, got ${o.seed}`;
  return null;
}

/**
 * options: { scenario, noise, romDeg, frames, noiseSdMm, seed } (SimulationOptions).
 * Returns { ok, value: { options, frames, markersDesign (Float32Array frames×8×3, mm, in the
 * design frame: the reference segment's frame, so scenario B's random translation is removed),
 * angleDeg (Float64Array, the true flexion angle per frame), romDeg (measured), framesUsed,
 * methods: [{ method, status, message, warnings, eq3Mm (Infinity = failed), angleErrorDeg,
 * axis: { point, direction } in the design frame }], elapsedMs } }.
 */
export async function liveTrial(jf, options) {
  const t0 = performance.now();
  const bad = checkOptions(options);
  if (bad) return fail('invalid-input', bad);
  const sim = await jf.simulate(options);
  if (!sim.ok) return sim;
  const { trial, reference, moving, referenceDesign, angleDeg } = sim.value;
  const est = await jf.estimate(trial, { reference: Array.from(reference), moving: Array.from(moving), method: AXIS_METHODS, perFrame: true });
  if (!est.ok) return est;
  const a = est.value;
  const refPoses = a.poses.reference;
  // Reference local frame -> design frame and Eq. 3, by the core, exactly as the grid scores.
  const ok = a.results.filter((r) => r.status === 'ok' && r.axis);
  const score = await jf.scoreInDesign(refPoses.shape, referenceDesign, ok.map((r) => r.axis.reference));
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
  return {
    ok: true,
    value: {
      options: { ...options }, frames: F, markers: M, markersDesign, angleDeg: Float64Array.from(angleDeg),
      romDeg: a.motion.romDeg, framesUsed: a.framesUsed, methods, elapsedMs: performance.now() - t0,
    },
  };
}
