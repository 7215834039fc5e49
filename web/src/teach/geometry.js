// Plain-JavaScript geometry for the live virtual-joint trial (teaching mode): the rigid map from a
// segment's local frame to the simulator's design frame, and the paper's Eq. 3 axis distance.
// No WebAssembly and no DOM here: the worker (handlers.js, liveTrial) and the tests import it.
//
// These mirror wasm/core/simulation/reproduction.cpp (umeyamaRotation of the reference shape onto
// the design markers, then axisDistanceEq3 against the exact axis, the design z axis through the
// origin) so that the live trial scores a method the way the grid does.

/** Ehrig et al. 2007 §2.3: the two planes sit 1 cm either side of the joint centre. */
export const EQ3_PLANE_OFFSET_MM = 10;
/** |cos| below which an estimate counts as perpendicular to the exact axis (a failure), as in the core. */
export const PERPENDICULAR_COS = 1e-3;

const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const norm = (a) => Math.hypot(a[0], a[1], a[2]);

/** Eigenvector of the largest eigenvalue of a symmetric 4x4 matrix (cyclic Jacobi). */
function largestEigenvector4(A) {
  const a = A.map((r) => r.slice());
  const v = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]];
  for (let sweep = 0; sweep < 50; sweep++) {
    let off = 0;
    for (let p = 0; p < 4; p++) for (let q = p + 1; q < 4; q++) off += a[p][q] * a[p][q];
    if (off < 1e-30) break;
    for (let p = 0; p < 4; p++) {
      for (let q = p + 1; q < 4; q++) {
        if (Math.abs(a[p][q]) < 1e-300) continue;
        const theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const t = Math.sign(theta || 1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
        const c = 1 / Math.sqrt(t * t + 1), s = t * c;
        for (let k = 0; k < 4; k++) {
          const akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (let k = 0; k < 4; k++) {
          const apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (let k = 0; k < 4; k++) {
          const vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
    }
  }
  let best = 0;
  for (let k = 1; k < 4; k++) if (a[k][k] > a[best][best]) best = k;
  return [v[0][best], v[1][best], v[2][best], v[3][best]];
}

/**
 * The least-squares rotation R and translation t with to ≈ R·from + t (Horn 1987, unit
 * quaternions; the same minimiser as Eigen's umeyama without scaling). Points are flat arrays
 * x0,y0,z0,x1,… (a column-major 3×N matrix, as the core returns a segment's shape).
 * R is row-major [9].
 */
export function rigidFit(from, to) {
  const n = Math.min(from.length, to.length) / 3;
  const cf = [0, 0, 0], ct = [0, 0, 0];
  for (let i = 0; i < n; i++) for (let c = 0; c < 3; c++) { cf[c] += from[3 * i + c] / n; ct[c] += to[3 * i + c] / n; }
  const S = [[0, 0, 0], [0, 0, 0], [0, 0, 0]];
  for (let i = 0; i < n; i++)
    for (let r = 0; r < 3; r++)
      for (let c = 0; c < 3; c++) S[r][c] += (from[3 * i + r] - cf[r]) * (to[3 * i + c] - ct[c]);
  const [[xx, xy, xz], [yx, yy, yz], [zx, zy, zz]] = S;
  const N = [
    [xx + yy + zz, yz - zy, zx - xz, xy - yx],
    [yz - zy, xx - yy - zz, xy + yx, zx + xz],
    [zx - xz, xy + yx, -xx + yy - zz, yz + zy],
    [xy - yx, zx + xz, yz + zy, -xx - yy + zz],
  ];
  const [w, x, y, z] = largestEigenvector4(N);
  const R = [
    w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y),
    2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x),
    2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z,
  ];
  const t = [0, 1, 2].map((r) => ct[r] - (R[3 * r] * cf[0] + R[3 * r + 1] * cf[1] + R[3 * r + 2] * cf[2]));
  return { R, t };
}

/** R·p + t for row-major R. */
export function applyRigid({ R, t }, p) {
  return [0, 1, 2].map((r) => R[3 * r] * p[0] + R[3 * r + 1] * p[1] + R[3 * r + 2] * p[2] + t[r]);
}

/** R·d (a direction). */
export function rotate({ R }, d) {
  return [0, 1, 2].map((r) => R[3 * r] * d[0] + R[3 * r + 1] * d[1] + R[3 * r + 2] * d[2]);
}

/**
 * Paper Eq. 3 against the exact axis of the virtual joint (design z through the origin, joint
 * centre at the origin): the RMS of the in-plane distances of the estimate's intersections with
 * the planes z = ±10 mm. Infinity when the estimate is (nearly) perpendicular to the exact axis
 * and so misses a plane — the core's failure case.
 */
export function eq3DistanceMm(line, planeOffsetMm = EQ3_PLANE_OFFSET_MM) {
  const p = Array.from(line.point), n = norm(line.direction);
  const a = Array.from(line.direction, (x) => x / n);
  if (!(n > 0) || !p.every(Number.isFinite) || !a.every(Number.isFinite) || Math.abs(a[2]) < PERPENDICULAR_COS) return Infinity;
  let sum = 0;
  for (const h of [-planeOffsetMm, planeOffsetMm]) {
    const s = (h - p[2]) / a[2];
    const x = p[0] + s * a[0], y = p[1] + s * a[1];
    sum += x * x + y * y;
  }
  return Math.sqrt(0.5 * sum);
}

/** Angle (deg, 0..90) between a direction and the exact axis (design z). */
export function angleToExactDeg(direction) {
  const c = Math.abs(direction[2]) / norm(direction);
  return (Math.acos(Math.min(1, c)) * 180) / Math.PI;
}

/** The point where a line crosses the plane z = h (null when parallel to it). */
export function crossingAtZ(line, h) {
  const a = line.direction, p = line.point;
  if (Math.abs(a[2]) < 1e-12) return null;
  const s = (h - p[2]) / a[2];
  return [p[0] + s * a[0], p[1] + s * a[1], h];
}

export { dot, norm };
