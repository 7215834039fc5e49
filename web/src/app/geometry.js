// Where a result lies in the lab at a frame, from the per-frame segment poses the core returns
// (12 numbers per frame: R row-major, then t; NaN = no pose).

export function poseAt(T, i) {
  const o = 12 * i;
  if (!T || !Number.isFinite(T[o])) return null;
  return { R: T.subarray(o, o + 9), t: T.subarray(o + 9, o + 12) };
}
export const apply = (P, p) => [0, 1, 2].map((r) => P.R[3 * r] * p[0] + P.R[3 * r + 1] * p[1] + P.R[3 * r + 2] * p[2] + P.t[r]);
const rotate = (P, d) => [0, 1, 2].map((r) => P.R[3 * r] * d[0] + P.R[3 * r + 1] * d[1] + P.R[3 * r + 2] * d[2]);

/** The point of a line nearest q. */
function nearest(line, q) {
  const d = line.direction, p = line.point;
  const k = ((q[0] - p[0]) * d[0] + (q[1] - p[1]) * d[1] + (q[2] - p[2]) * d[2]) / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  return [p[0] + k * d[0], p[1] + k * d[1], p[2] + k * d[2]];
}

/**
 * What a method found, in the lab at trial frame i, as the core reports it at its frame
 * (estimators/estimate.cpp labAxisAt / labCentreAt): the axis carried by the reference segment,
 * with its point nearest the midpoint of the two segments' origins; a centre as the mean of where
 * the two segments put it.
 */
export function labAt(result, analysis, i) {
  const P = poseAt(analysis.poses.reference.transforms, i), Q = poseAt(analysis.poses.moving.transforms, i);
  if (!P || !Q) return null;
  if (result.axis) {
    const direction = rotate(P, result.axis.reference.direction);
    const mid = [0, 1, 2].map((k) => 0.5 * (P.t[k] + Q.t[k]));
    return { point: nearest({ point: apply(P, result.axis.reference.point), direction }, mid), direction };
  }
  const a = apply(P, result.centre.reference), b = apply(Q, result.centre.moving);
  return { centre: [0, 1, 2].map((k) => 0.5 * (a[k] + b[k])) };
}

