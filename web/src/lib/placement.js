// Where a result sits in the lab at a frame, by the core's rule (wasm/core/estimators/estimate.cpp
// labAxisAt / labCentreAt, analysis/anatomy.cpp): an axis is carried by the reference segment and
// shown at its point nearest the midpoint of the two segments' origins, or at its landmark centre
// when the result has one (centreLandmarks); a centre is the mean of where the two segments
// put it. One implementation for the page's tables and plots and for the 3D viewer. Poses are the
// core's per-frame transforms (analyse with perFrame): 12 numbers per trial frame, R row-major
// then t, NaN where the segment has no pose. Plain JavaScript: no DOM, no three.js.

/** The pose {R, t} of a segment at trial frame i, or null when it has none there. */
export function poseAt(T, i) {
  const o = 12 * i;
  if (!T || !Number.isFinite(T[o])) return null;
  return { R: T.subarray(o, o + 9), t: T.subarray(o + 9, o + 12) };
}
const apply = (P, p) => [0, 1, 2].map((r) => P.R[3 * r] * p[0] + P.R[3 * r + 1] * p[1] + P.R[3 * r + 2] * p[2] + P.t[r]);
const rotate = (P, d) => [0, 1, 2].map((r) => P.R[3 * r] * d[0] + P.R[3 * r + 1] * d[1] + P.R[3 * r + 2] * d[2]);

/**
 * The k for which line.point + k line.direction (a line in the reference frame) is nearest the
 * midpoint of the two segments' origins at trial frame i, that midpoint being R^T (t_moving -
 * t_reference) / 2 in reference coordinates. null when either segment has no pose at i.
 */
export function slideToMidpoint(line, referenceTransforms, movingTransforms, i) {
  const P = poseAt(referenceTransforms, i), Q = poseAt(movingTransforms, i);
  if (!P || !Q) return null;
  const w = [0, 1, 2].map((k) => 0.5 * (Q.t[k] - P.t[k]));
  const p = line.point, d = line.direction;
  let num = 0;
  for (let c = 0; c < 3; c++) num += (P.R[c] * w[0] + P.R[3 + c] * w[1] + P.R[6 + c] * w[2] - p[c]) * d[c];
  return num / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

/**
 * Whether an axis result's point is a landmark centre (analysis/anatomy.h: the axis point nearest
 * the landmarks' midpoint, fixed in the reference segment): it is then shown where the reference
 * segment carries it, not slid to the midpoint of the two segments' origins.
 */
export function placedByLandmarks(result) {
  return Boolean(result?.centreLandmarks?.length);
}

/**
 * What a method found, in the lab at trial frame i: { point, direction } for an axis, { centre }
 * for a centre; null when either segment has no pose at i. `analysis.poses` as the core returns it.
 */
export function labAt(result, { poses }, i) {
  const T = poses.reference.transforms, M = poses.moving.transforms;
  const P = poseAt(T, i), Q = poseAt(M, i);
  if (!P || !Q) return null;
  if (result.axis) {
    const line = result.axis.reference, k = placedByLandmarks(result) ? 0 : slideToMidpoint(line, T, M, i);
    const p = line.point, d = line.direction;
    return { point: apply(P, [p[0] + k * d[0], p[1] + k * d[1], p[2] + k * d[2]]), direction: rotate(P, d) };
  }
  const a = apply(P, result.centre.reference), b = apply(Q, result.centre.moving);
  return { centre: [0, 1, 2].map((k) => 0.5 * (a[k] + b[k])) };
}
