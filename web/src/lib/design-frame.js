// Plain-JavaScript geometry of the virtual joint's design frame, shared by the worker's live trial
// (web/src/worker/live-trial.js) and teaching mode's view: applying the local -> design map the
// core computed (jointfit.scoreInDesign, the grid's own fit and Eq. 3), the tilt of an axis, and
// where an axis crosses the Eq. 3 planes. No WebAssembly, no DOM.
import { defaultOf } from './schema.js';

/** Ehrig et al. 2007 §2.3: the two planes sit 1 cm either side of the joint centre (the core's default; the live trial may choose others). */
export const EQ3_PLANE_OFFSET_MM = defaultOf('reproduce', 'planeOffsetMm');

const norm = (a) => Math.hypot(a[0], a[1], a[2]);

/** R·p + t for row-major R. */
export function applyRigid({ R, t }, p) {
  return [0, 1, 2].map((r) => R[3 * r] * p[0] + R[3 * r + 1] * p[1] + R[3 * r + 2] * p[2] + t[r]);
}

/** Angle (deg, 0..90) between a direction and the exact axis (design z). */
export function angleToExactDeg(direction) {
  // atan2 of the off-axis and along-axis parts: exact at small angles, where acos loses digits.
  if (!(norm(direction) > 0)) return NaN;
  return (Math.atan2(Math.hypot(direction[0], direction[1]), Math.abs(direction[2])) * 180) / Math.PI;
}

/** The point where a line crosses the plane z = h (null when parallel to it). */
export function crossingAtZ(line, h) {
  const a = line.direction, p = line.point;
  if (Math.abs(a[2]) < 1e-12) return null;
  const s = (h - p[2]) / a[2];
  return [p[0] + s * a[0], p[1] + s * a[1], h];
}
