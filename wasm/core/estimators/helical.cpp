// Frame-pair transformation techniques: the mean helical axis and Schwartz & Rozumalski.
//
// Both start from the finite helical axes (Woltring et al. 1985, J Biomech 18:379) of the
// relative motion between pairs of frames, in reference coordinates. A point of the moving
// segment at y_i = Q_i c + q_i in frame i is at y_j = R_ij y_i + t_ij in frame j, with
//   R_ij = Q_j Q_i^T,  t_ij = q_j - R_ij q_i.
// With the unit quaternion of R_ij, (cos(theta/2), sin(theta/2) n), the helical axis has
// direction n, angle theta and, as its point nearest the origin,
//   s = (t_perp + cot(theta/2) n x t) / 2,   t_perp = t - (n.t) n,
// which follows from (I - R) s = t_perp for s perpendicular to n.
//
// Mean helical axis (docs/methods.md §2): direction = principal eigenvector of sum w n n^T; point =
// least-squares point nearest all axes, sum w (I - n n^T) p = sum w (I - n n^T) s, solved in
// the plane through the joint midpoint normal to that direction (along it the system is
// singular for parallel axes, the weakness of Woltring's 1990 averaging that the paper notes).
// w = sin^2(theta/2) is the weighting under which the paper (§4) shows the mean helical axis
// coincides with the ATT; w = 1 is the unweighted average.
//
// Schwartz & Rozumalski (2005, J Biomech 38:107): average the pairs' directions (sign-aligned)
// and their points nearest an origin O, component-wise, by mean, median or mode; normalise the
// direction and remove the point's component along it (relative to O). The point nearest O on a
// pair axis is s + n (n.O) (s is normal to n). The averages depend on O (EstimateOptions::
// schwartzOrigin). The default is the joint-centre estimate available on real data without any
// truth: the SARA line's point nearest the cluster midpoint, the least-squares point fixed in both
// segments (Eq. 1), on the joint's axis up to SARA's error. Measured on the paper's grid (seed 1,
// N = 100-1000, RMS of Eq. 3): in scenario B (both segments moving, noisy, as real data) it gives
// the smallest errors from 10-20 degrees up (B combined 20 deg: mean 0.27 cm, median 0.19, against
// 0.43 / 0.22 about the reference centroid and 1.1 / 0.49 about the moving centroid, 150 mm from
// the axis); at 5 degrees, and throughout scenario A (one segment still and noise-free), SARA's own
// error enters the origin and the reference centroid does better (A independent 5 deg: mean 3.9 cm
// against 2.4). The moving centroid is the worst origin everywhere.
//
// Cost: with ~20 000 pairs per 200-frame trial these averages dominate the reproduction grid, so
// the pairs are kept as a structure of arrays (in storage and per-thread scratch that the grid
// reuses from trial to trial: no allocation or zero-fill per trial), the sums the mean helical
// axis needs are gathered once when the pairs are formed, and each Schwartz component is
// summarised in branch-free passes (coarse buckets over a range taken from a sample, with the
// sum; the candidates of the median's and the quartiles' ranks; the mode's bins; the mode's
// refinement), with the histogram counts in four lanes. The pairs' row
// loop is vectorised by the compiler; the passes that accumulate are written once over
// lanes::F64x2 (util/lanes.h: wasm SIMD, or two scalars natively, the same bits), the two index
// passes and the candidates' skip with lanes.h's storeIndices and anyWithin.
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <type_traits>

#include "estimators/estimators.h"
#include "estimators/geometry.h"
#include "util/lanes.h"
#include "util/rng.h"

namespace jointfit {
namespace {

// Pairs rotating less than this (rad) are always skipped: their axis is undefined.
constexpr double kMinDefinedAngle = 1e-9;

// One frame pair's finite helical axis from the two frames' unit quaternions u_i, u_j and
// translations q_i, q_j (relative poses, reference frame), as plain arithmetic on doubles so that
// a row of pairs (fixed i, consecutive j) vectorises: the sign flip is a select and nothing
// branches. rel = u_j conj(u_i), flipped to w >= 0; the rotation of q_i by rel is Eigen's
// v + w (2 vec x v) + vec x (2 vec x v). out[0..7) = n, s, sin^2(theta/2); the return value is
// 1 at or above the minimum angle, else 0 (the outputs are then meaningless and the pair is dropped).
inline double pairAxis(double iw, double ix, double iy, double iz, double jw, double jx, double jy, double jz,
                       double qix, double qiy, double qiz, double qjx, double qjy, double qjz, double minSinHalf,
                       double& nx, double& ny, double& nz, double& sx, double& sy, double& sz, double& sinHalf2) {
  // rel = u_j * (iw, -ix, -iy, -iz)
  double w = jw * iw + jx * ix + jy * iy + jz * iz;
  double x = -jw * ix + jx * iw - jy * iz + jz * iy;
  double y = -jw * iy + jy * iw - jz * ix + jx * iz;
  double z = -jw * iz + jz * iw - jx * iy + jy * ix;
  const double sg = w < 0 ? -1.0 : 1.0;
  w *= sg; x *= sg; y *= sg; z *= sg;
  const double sinHalf = std::sqrt(x * x + y * y + z * z);
  const double inv = 1.0 / sinHalf;
  nx = x * inv; ny = y * inv; nz = z * inv;
  // t = q_j - rel * q_i
  const double ux = 2.0 * (y * qiz - z * qiy), uy = 2.0 * (z * qix - x * qiz), uz = 2.0 * (x * qiy - y * qix);
  const double tx = qjx - (qix + w * ux + (y * uz - z * uy));
  const double ty = qjy - (qiy + w * uy + (z * ux - x * uz));
  const double tz = qjz - (qiz + w * uz + (x * uy - y * ux));
  // s = (t_perp + cot(theta/2) n x t) / 2
  const double nt = nx * tx + ny * ty + nz * tz, cot = w * inv;
  sx = 0.5 * ((tx - nx * nt) + cot * (ny * tz - nz * ty));
  sy = 0.5 * ((ty - ny * nt) + cot * (nz * tx - nx * tz));
  sz = 0.5 * ((tz - nz * nt) + cot * (nx * ty - ny * tx));
  sinHalf2 = sinHalf * sinHalf;
  return sinHalf >= minSinHalf ? 1.0 : 0.0;
}

// One row of pairs: frame i (pi = its quaternion w, x, y, z and translation) with the len
// frames after it, into the columns n, s, sin^2(theta/2) and the flags ok (1 kept, 0 below the
// minimum angle); returns the number below. Every buffer is distinct (__restrict, on parameters
// where the compilers honour it), so the loop vectorises: two pairs per 128-bit register in wasm
// SIMD and SSE2, the same IEEE operations in each lane as one pair at a time. (Not inlined under
// GCC: inlined, it loses the parameters' __restrict, needs more run-time alias checks than it
// will version the loop for, and leaves the loop scalar: 713 against 413 us a grid trial, the
// fastest of 3 alternating runs.)
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((noinline))
#endif
std::size_t pairRow(std::size_t len, const double (&pi)[7], const double* __restrict jw, const double* __restrict jx,
                    const double* __restrict jy, const double* __restrict jz, const double* __restrict qjx,
                    const double* __restrict qjy, const double* __restrict qjz, double minSinHalf,
                    double* __restrict nx, double* __restrict ny, double* __restrict nz, double* __restrict sx,
                    double* __restrict sy, double* __restrict sz, double* __restrict sh, double* __restrict ok) {
  const double iw = pi[0], ix = pi[1], iy = pi[2], iz = pi[3], qix = pi[4], qiy = pi[5], qiz = pi[6];
  std::size_t below = 0;
  for (std::size_t j = 0; j < len; ++j) {
    ok[j] = pairAxis(iw, ix, iy, iz, jw[j], jx[j], jy[j], jz[j], qix, qiy, qiz, qjx[j], qjy[j], qjz[j], minSinHalf, nx[j],
                     ny[j], nz[j], sx[j], sy[j], sz[j], sh[j]);
    below += ok[j] == 0.0;
  }
  return below;
}

// The sums the mean helical axis needs for one weighting, from the pairs in pair order, split
// over two interleaved accumulators (even and odd pairs, lanes::F64x2), an odd last pair added
// into the even one, then the two added. P = sum w (I - n n^T) = (sum w) I - sum w n n^T.
template <bool kWeighted>
HelicalSums helicalSums(const HelicalPairs& pairs) {
  using lanes::F64x2;
  const std::size_t n = pairs.size();
  const double *pnx = pairs.column(HelicalPairs::Nx), *pny = pairs.column(HelicalPairs::Ny),
               *pnz = pairs.column(HelicalPairs::Nz), *psx = pairs.column(HelicalPairs::Sx),
               *psy = pairs.column(HelicalPairs::Sy), *psz = pairs.column(HelicalPairs::Sz),
               *psh = pairs.column(HelicalPairs::SinHalf2);
  // One pair's (or two pairs') terms into c: xx xy xz yy yz zz, v (3), s2, w.
  auto add = [](auto w, auto nx, auto ny, auto nz, auto sx, auto sy, auto sz, auto* c) {
    const auto wx = w * nx, wy = w * ny, wz = w * nz;
    const auto ns = nx * sx + ny * sy + nz * sz;
    c[0] += wx * nx; c[1] += wx * ny; c[2] += wx * nz;
    c[3] += wy * ny; c[4] += wy * nz; c[5] += wz * nz;
    c[6] += w * (sx - nx * ns); c[7] += w * (sy - ny * ns); c[8] += w * (sz - nz * ns);
    c[9] += w * (sx * sx + sy * sy + sz * sz);
    c[10] += w;
  };
  F64x2 acc[11];
  for (F64x2& x : acc) x = F64x2::splat(0.0);
  std::size_t k = 0;
  for (; k + 1 < n; k += 2)
    add(kWeighted ? F64x2::load(psh + k) : F64x2::splat(1.0), F64x2::load(pnx + k), F64x2::load(pny + k),
        F64x2::load(pnz + k), F64x2::load(psx + k), F64x2::load(psy + k), F64x2::load(psz + k), acc);
  double even[11], odd[11];
  for (int i = 0; i < 11; ++i) { even[i] = acc[i].lane0(); odd[i] = acc[i].lane1(); }
  if (k < n) add(kWeighted ? psh[k] : 1.0, pnx[k], pny[k], pnz[k], psx[k], psy[k], psz[k], even);
  double t[11];
  for (int i = 0; i < 11; ++i) t[i] = even[i] + odd[i];
  HelicalSums sums;
  sums.nn << t[0], t[1], t[2], t[1], t[3], t[4], t[2], t[4], t[5];
  sums.P = t[10] * Eigen::Matrix3d::Identity() - sums.nn;
  sums.v = Eigen::Vector3d(t[6], t[7], t[8]);
  sums.s2 = t[9];
  sums.w = t[10];
  return sums;
}

// Per-thread scratch that outlives a call (the grid forms ~20 000 pairs per trial, tens of
// thousands of trials: allocating and zero-filling these each time cost as much as filling them).
struct PairScratch {
  std::vector<double> frames;  // the selected frames' quaternions and translations, 7 arrays
  std::vector<double> row;     // one row of pairs before packing, 8 arrays
};
PairScratch& pairScratch() {
  static thread_local PairScratch s;
  return s;
}

// v.size() >= n without zero-filling what is already there (resize only grows).
inline double* atLeast(std::vector<double>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
  return v.data();
}

}  // namespace

// Finite helical axes of the selected frame pairs: all pairs, or a seeded sample of
// options.maxPairs pairs when there are more.

HelicalPairs helicalPairs(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o) {
  HelicalPairs out;
  helicalPairs(data, sel, o, out);
  return out;
}

void helicalPairs(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o, HelicalPairs& out,
                  const Result* sara) {
  out.minPairAngleDeg = o.minPairAngleDeg;
  const std::size_t n = sel.size();
  PairScratch& scratch = pairScratch();
  // Per selected frame: the unit quaternion (JointData::relativeQuaternion) and the translation
  // of the relative pose, as arrays.
  double* uw = atLeast(scratch.frames, 7 * n);
  double *ux = uw + n, *uy = ux + n, *uz = uy + n, *qx = uz + n, *qy = qx + n, *qz = qy + n;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Quaterniond u = data.relativeQuaternion(sel[k]);
    const Eigen::Vector3d q = data.q(sel[k]);
    uw[k] = u.w(); ux[k] = u.x(); uy[k] = u.y(); uz[k] = u.z();
    qx[k] = q.x(); qy[k] = q.y(); qz[k] = q.z();
  }
  const double minSinHalf = std::sin(0.5 * std::max(rad(o.minPairAngleDeg), kMinDefinedAngle));
  const long long total = static_cast<long long>(n) * (static_cast<long long>(n) - 1) / 2;
  const std::size_t capacity = static_cast<std::size_t>(std::max(0LL, std::min<long long>(total, o.maxPairs)));
  out.stride = std::max<std::size_t>(capacity, 1);
  double* col = atLeast(out.columns, HelicalPairs::kColumns * out.stride);
  double *cnx = col, *cny = cnx + out.stride, *cnz = cny + out.stride, *csx = cnz + out.stride, *csy = csx + out.stride,
         *csz = csy + out.stride, *csh = csz + out.stride;
  std::size_t m = 0;
  if (total <= o.maxPairs) {
    // Row i (pairs (i, j > i)) is computed in one branch-free loop straight into the columns
    // after the pairs kept so far; the pairs below the minimum angle (in the grid about one
    // in six at 5 degrees of motion, one in eighty at 90) are then squeezed out in place, in order.
    double* rok = atLeast(scratch.row, n);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const std::size_t len = n - i - 1;
      const double pi[7] = {uw[i], ux[i], uy[i], uz[i], qx[i], qy[i], qz[i]};
      const std::size_t dropped =
          pairRow(len, pi, uw + i + 1, ux + i + 1, uy + i + 1, uz + i + 1, qx + i + 1, qy + i + 1, qz + i + 1, minSinHalf,
                  cnx + m, cny + m, cnz + m, csx + m, csy + m, csz + m, csh + m, rok);
      if (dropped == 0) {
        m += len;
        continue;
      }
      std::size_t w = m;
      for (std::size_t j = 0; j < len; ++j) {
        const std::size_t r = m + j;  // w <= r: in place
        cnx[w] = cnx[r]; cny[w] = cny[r]; cnz[w] = cnz[r];
        csx[w] = csx[r]; csy[w] = csy[r]; csz[w] = csz[r];
        csh[w] = csh[r];
        w += rok[j] != 0.0;
      }
      m = w;
    }
    out.considered = total;
  } else {
    Rng rng(mixSeed(o.pairSeed, 0x6865'6c69'6361'6cULL));
    const auto frames = static_cast<std::uint32_t>(n);
    for (int k = 0; k < o.maxPairs; ++k) {
      std::uint32_t i = rng.below(frames), j = rng.below(frames - 1);
      if (j >= i) ++j;
      const std::uint32_t a = std::min(i, j), b = std::max(i, j);
      double v[7];
      if (pairAxis(uw[a], ux[a], uy[a], uz[a], uw[b], ux[b], uy[b], uz[b], qx[a], qy[a], qz[a], qx[b], qy[b], qz[b],
                   minSinHalf, v[0], v[1], v[2], v[3], v[4], v[5], v[6]) != 0.0) {
        cnx[m] = v[0]; cny[m] = v[1]; cnz[m] = v[2];
        csx[m] = v[3]; csy[m] = v[4]; csz[m] = v[5];
        csh[m] = v[6];
        ++m;
      }
    }
    out.considered = o.maxPairs;
  }
  out.count = m;
  out.schwartzOrigin = schwartzOriginPoint(data, sel, o, sara);
  out.weighted = helicalSums<true>(out);
  out.unweighted = helicalSums<false>(out);
}

Eigen::Vector3d schwartzOriginPoint(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o,
                                    const Result* sara) {
  switch (o.schwartzOrigin) {
    case SchwartzOrigin::ReferenceCentroid: return Eigen::Vector3d::Zero();  // the reference frame's origin
    case SchwartzOrigin::MovingCentroid: {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();  // the moving frame's origin is at q_i
      for (int i : sel) sum += data.q(i);
      return sel.empty() ? sum : Eigen::Vector3d(sum / static_cast<double>(sel.size()));
    }
    case SchwartzOrigin::Midpoint: return data.jointRef;
    case SchwartzOrigin::Joint: break;
  }
  if (sara) return sara->ok() ? sara->axisRef.point : data.jointRef;
  const Result r = jointfit::sara(data, sel, o);  // (sara() reads no bootstrap options: that is estimate()'s)
  return r.ok() ? r.axisRef.point : data.jointRef;
}

namespace {

// Principal direction of sum w n n^T.
Eigen::Vector3d principalDirection(const HelicalSums& sums) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(sums.nn);
  return es.eigenvectors().col(2);
}

Result pairFailure(Method m, const HelicalPairs& p) {
  return failed(m, p.considered == 0 ? Status::TooFewFrames : Status::NoRotation,
                p.considered == 0 ? "at least 2 frames are needed to form a frame pair"
                                  : "no frame pair rotates by more than the minimum pair angle (" +
                                        std::to_string(p.minPairAngleDeg) + " deg)");
}

Result finishAxis(Method m, const JointData& data, const std::vector<int>& sel, Line axisRef, int pairs) {
  Result r;
  r.method = m;
  r.isAxis = true;
  r.framesUsed = static_cast<int>(sel.size());
  r.pairsUsed = pairs;
  axisRef.direction = canonicalDirection(axisRef.direction.normalized());
  axisRef.point = nearestOnLine(axisRef.point, axisRef.direction, data.jointRef);
  r.axisRef = axisRef;
  r.axisMov = axisInMoving(data, sel, axisRef);
  if (!r.axisRef.point.allFinite() || !r.axisRef.direction.allFinite() || !r.axisMov.point.allFinite())
    return failed(m, Status::IllConditioned, "the averaged axis is not finite");
  return r;
}

// The coarse histogram that locates ranks (the median's, the quartiles'): bucket 0 holds the
// values below lo, buckets 1 .. kBuckets - 2 split [lo, hi) in equal widths, the last holds hi and
// above. [lo, hi) is a robust range (robustRange), not the sample's minimum to maximum: the pairs
// of nearly equal angle give pair axes hundreds of spreads away, and over the full range the
// middle buckets held about an eighth of a grid trial's 18 000 samples, all of them then
// candidates for the selection (now about 55 for each pair of ranks, measured over the grid).
// Ranks are still selected exactly: a value's bucket never
// decreases as the value grows, so the values of ranks r .. r' are among those of the buckets
// that hold r and r'.
struct CoarseHistogram {
  static constexpr int kBuckets = 1024;
  double lo = 0.0, scale = 0.0;  // bucket = max(0, min(kBuckets - 1, (x - lo) * scale + 1)), truncated
  std::uint32_t count[kBuckets] = {};
  /// The bucket holding each of ranks[0..k) (0-based, ascending) and the number of values in
  /// lower buckets, in one scan.
  void find(const std::size_t* ranks, int k, int* bucket, std::size_t* below) const {
    std::size_t sum = 0;
    int b = 0;
    for (int r = 0; r < k; ++r) {
      while (sum + count[b] <= ranks[r]) sum += count[b++];
      bucket[r] = b;
      below[r] = sum;
    }
  }
};

// The range for the coarse buckets: from every (n / s)-th of v[0..n) (s = min(n, 256) samples),
// the sample's quartiles widened by their distance on each side, which holds the wanted ranks
// (the median and the quartiles) with a wide margin. `middle` is the lower sample quartile. False
// when the two quartiles are equal (the sample's middle half is one value, `middle`, as a
// direction component of exactly 1 in the grid's rigid-cluster cells) or their distance is not
// finite; the caller then falls back on the minimum and maximum.
bool robustRange(const double* v, std::size_t n, double* sample, double& lo, double& hi, double& middle) {
  constexpr std::size_t kSample = 256;
  const std::size_t s = std::min(n, kSample), stride = n / s;
  for (std::size_t k = 0; k < s; ++k) sample[k] = v[k * stride];
  const std::size_t a = s / 4, b = s - 1 - a;
  if (b <= a) {
    middle = sample[0];
    return false;
  }
  std::nth_element(sample, sample + a, sample + s);
  std::nth_element(sample + a + 1, sample + b, sample + s);  // those after a are not below it
  const double qa = sample[a], qb = sample[b], d = qb - qa;
  middle = qa;
  if (!(d > 0.0) || !std::isfinite(d)) return false;
  lo = qa - d;
  hi = qb + d;
  return hi > lo;
}

// Per-thread scratch of the Schwartz averages (see PairScratch).
struct AveragingScratch {
  std::vector<double> comp;            // the six components, n each
  std::vector<double> candidates;      // the selections' candidates, three arrays of n
  std::vector<double> sample;          // robustRange's sample
  std::vector<std::uint16_t> bucket;   // each sample's coarse bucket
  std::vector<std::uint16_t> bin;      // each sample's Freedman-Diaconis bin (bins: outside)
  std::vector<std::uint32_t> fdCount;  // the mode's histogram, kLanes copies
};
AveragingScratch& averagingScratch() {
  static thread_local AveragingScratch s;
  return s;
}
template <class T>
T* atLeastOf(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
  return v.data();
}

// Histogram counts are kept in kLanes copies, sample k counted in copy k % kLanes, and added at
// the end: consecutive samples often fall in the same bucket, and one copy would make each
// increment wait for the previous one's store.
constexpr int kLanes = 4;
inline void countInto(const std::uint16_t* index, std::size_t n, std::uint32_t* counts, std::size_t size,
                      std::uint32_t* total) {
  std::fill(counts, counts + kLanes * size, 0u);
  std::size_t k = 0;
  for (; k + kLanes <= n; k += kLanes)
    for (int l = 0; l < kLanes; ++l) ++counts[l * size + index[k + l]];
  for (; k < n; ++k) ++counts[index[k]];
  for (std::size_t b = 0; b < size; ++b) {
    std::uint32_t c = 0;
    for (int l = 0; l < kLanes; ++l) c += counts[l * size + b];
    total[b] = c;
  }
}

// The per-sample passes of the averages, two samples at a time. The sums, ranges and counts
// near a value are written once over lanes::F64x2. The two index passes convert eight values at
// a time with lanes::storeIndices: V8 lowers a scalar float-to-integer conversion to a checked
// sequence and does not vectorise it, which made them cost 6 ns a sample against 1.6 with the
// vector conversion (and GCC left the native scalar loop behind branches). Their scalar tails
// are the same arithmetic, so every element gets the same index either way.

// Sum, minimum and maximum of v[0..n), n >= 1, over even and odd samples (two accumulators,
// lanes::F64x2; an odd last sample goes into the even one; the two are added at the end).
void sumAndRange(const double* __restrict v, std::size_t n, double& total, double& lo, double& hi) {
  using lanes::F64x2;
  F64x2 sum = F64x2::splat(0.0), vmin = F64x2::splat(v[0]), vmax = vmin;
  std::size_t k = 0;
  for (; k + 1 < n; k += 2) {
    const F64x2 x = F64x2::load(v + k);
    sum += x;
    vmin = lanes::min(vmin, x);
    vmax = lanes::max(vmax, x);
  }
  double sum0 = sum.lane0(), min0 = vmin.lane0(), max0 = vmax.lane0();
  if (k < n) {
    sum0 += v[k];
    min0 = lanes::min(min0, v[k]);
    max0 = lanes::max(max0, v[k]);
  }
  total = sum0 + sum.lane1();
  lo = std::min(min0, vmin.lane1());
  hi = std::max(max0, vmax.lane1());
}

// index[k] = max(0, min(top, (v[k] - lo) * scale + 1)) truncated (the coarse buckets); returns
// the sum of v[0..n) over even and odd samples, in sumAndRange's order (the same bits).
double bucketIndicesAndSum(const double* __restrict v, std::size_t n, double lo, double scale, double top,
                           std::uint16_t* __restrict index) {
  using lanes::F64x2;
  F64x2 sum = F64x2::splat(0.0);
  std::size_t k = 0;
  const F64x2 vlo = F64x2::splat(lo), vscale = F64x2::splat(scale), vtop = F64x2::splat(top), vone = F64x2::splat(1.0),
              vzero = F64x2::splat(0.0);
  auto one = [&](F64x2 x) { return lanes::max(vzero, lanes::min(vtop, (x - vlo) * vscale + vone)); };
  for (; k + 8 <= n; k += 8) {
    const F64x2 x0 = F64x2::load(v + k), x1 = F64x2::load(v + k + 2), x2 = F64x2::load(v + k + 4),
                x3 = F64x2::load(v + k + 6);
    sum += x0; sum += x1; sum += x2; sum += x3;
    lanes::storeIndices(index + k, one(x0), one(x1), one(x2), one(x3));
  }
  auto bucket = [&](double x) {
    return static_cast<std::uint16_t>(std::max(0.0, std::min(top, (x - lo) * scale + 1.0)));
  };
  for (; k + 1 < n; k += 2) {
    sum += F64x2::load(v + k);
    index[k] = bucket(v[k]);
    index[k + 1] = bucket(v[k + 1]);
  }
  double sum0 = sum.lane0();
  if (k < n) {
    sum0 += v[k];
    index[k] = bucket(v[k]);
  }
  return sum0 + sum.lane1();
}

// index[k] = min(last, (v[k] - lo) / h) truncated for lo <= v[k] < hi, else outside (the mode's bins).
void binIndices(const double* __restrict v, std::size_t n, double lo, double hi, double h, double last, double outside,
                std::uint16_t* __restrict index) {
  using lanes::F64x2;
  std::size_t k = 0;
  const F64x2 vlo = F64x2::splat(lo), vhi = F64x2::splat(hi), vh = F64x2::splat(h), vlast = F64x2::splat(last),
              vout = F64x2::splat(outside);
  auto one = [&](std::size_t at) {
    const F64x2 x = F64x2::load(v + at);
    const auto in = lanes::both(lanes::lessEqual(vlo, x), lanes::less(x, vhi));
    return lanes::select(in, lanes::min(vlast, (x - vlo) / vh), vout);
  };
  for (; k + 8 <= n; k += 8) lanes::storeIndices(index + k, one(k), one(k + 2), one(k + 4), one(k + 6));
  for (; k < n; ++k) {
    const double x = v[k];
    const bool in = x >= lo && x < hi;
    index[k] = static_cast<std::uint16_t>(in ? std::min(last, (x - lo) / h) : outside);
  }
}

// Sum and number of the samples within h of centre, over even and odd samples (as
// sumAndRange); a sample outside adds 0.0. (The counts are kept as doubles: exact to 2^53.)
void sumNear(const double* __restrict v, std::size_t n, double centre, double h, double& total, std::size_t& count) {
  using lanes::F64x2;
  const F64x2 c = F64x2::splat(centre), hh = F64x2::splat(h), zero = F64x2::splat(0.0), one = F64x2::splat(1.0);
  F64x2 sum = zero, near = zero;
  std::size_t k = 0;
  for (; k + 1 < n; k += 2) {
    const F64x2 x = F64x2::load(v + k);
    const auto in = lanes::lessEqual(lanes::abs(x - c), hh);
    sum += lanes::select(in, x, zero);
    near += lanes::select(in, one, zero);
  }
  double sum0 = sum.lane0(), near0 = near.lane0();
  if (k < n) {
    const bool in = std::abs(v[k] - centre) <= h;
    sum0 += in ? v[k] : 0.0;
    near0 += in ? 1.0 : 0.0;
  }
  total = sum0 + sum.lane1();
  count = static_cast<std::size_t>(near0 + near.lane1());
}

// The number of samples below x and equal to x, over even and odd samples (as sumNear).
void countAround(const double* __restrict v, std::size_t n, double x, std::size_t& less, std::size_t& equal) {
  using lanes::F64x2;
  const F64x2 c = F64x2::splat(x), zero = F64x2::splat(0.0), one = F64x2::splat(1.0);
  F64x2 below = zero, at = zero;
  std::size_t k = 0;
  for (; k + 1 < n; k += 2) {
    const F64x2 y = F64x2::load(v + k);
    below += lanes::select(lanes::less(y, c), one, zero);
    at += lanes::select(lanes::equal(y, c), one, zero);
  }
  double below0 = below.lane0(), at0 = at.lane0();
  if (k < n) {
    below0 += v[k] < x ? 1.0 : 0.0;
    at0 += v[k] == x ? 1.0 : 0.0;
  }
  less = static_cast<std::size_t>(below0 + below.lane1());
  equal = static_cast<std::size_t>(at0 + at.lane1());
}

// The values of ranks r0 <= r1 (r1 = r0 or r0 + 1) of the whole sample, from the candidates
// c[0..m), which hold its ranks below .. below + m - 1 in any order (reordered here).
inline void selectRanks(double* c, std::size_t m, std::size_t below, std::size_t r0, std::size_t r1, double& a, double& b) {
  double* const at = c + (r0 - below);
  std::nth_element(c, at, c + m);
  a = *at;
  b = r1 == r0 ? a : *std::min_element(at + 1, c + m);
}

// Packs into c[r] (r < K) the values of v[0..n) whose coarse bucket is within
// [first[r], first[r] + span[r]], without branching (a value outside is overwritten by the next),
// and sets m[r] to their number. Eight buckets are tested at once (lanes::anyWithin) and the rare
// group that holds a candidate is packed one by one.
template <int K>
void packCandidates(const double* __restrict v, const std::uint16_t* __restrict bucket, std::size_t n,
                    const unsigned* first, const unsigned* span, double* const* c, std::size_t* m) {
  std::size_t count[K] = {};
  std::size_t k = 0;
  auto pack = [&](std::size_t j) {
    for (int r = 0; r < K; ++r) {
      c[r][count[r]] = v[j];
      count[r] += static_cast<unsigned>(bucket[j] - first[r]) <= span[r];
    }
  };
  for (; k + 8 <= n; k += 8) {
    bool hit = false;
    for (int r = 0; r < K; ++r) hit |= lanes::anyWithin(bucket + k, first[r], span[r]);
    if (!hit) continue;
    for (std::size_t j = k; j < k + 8; ++j) pack(j);
  }
  for (; k < n; ++k) pack(k);
  for (int r = 0; r < K; ++r) m[r] = count[r];
}

// The averages of one component v[0..n) (n >= 1) that need more than its sum: the median and,
// when wantMode, the mode; also its sum (for the mean, the bits of sumAndRange's). O(n), and v is
// not reordered. The passes: the coarse buckets with the sum; their counts; the candidates of the
// wanted ranks (median, and quartiles for the mode); the mode's bins; their counts; the samples
// near the mode's peak.
//
// Median: with s the sorted sample, s[n/2] for odd n, (s[n/2 - 1] + s[n/2]) / 2 for even n.
//
// Mode: the peak of a Freedman-Diaconis histogram over [Q1 - 3 IQR, Q3 + 3 IQR] with bin width
// 2 IQR / n^(1/3) (peak bin counted twice plus its neighbours once), refined as the mean of the
// samples within one bin width of the peak bin's centre. The quartiles are exact and linear
// between ranks: Q(p) = s[i] + f (s[i + 1] - s[i]), i + f = (n - 1) p (numpy's default
// percentile). Below 8 samples the mode is the median.
void medianAndMode(const double* __restrict v, std::size_t n, bool wantMode, AveragingScratch& ws, double& sum,
                   double& median, double& mode) {
  // The wanted ranks in ascending order, in adjacent pairs: the median's, and for the mode
  // (n >= 8) Q1's before it and Q3's after it.
  const bool fd = wantMode && n >= 8;
  const std::size_t upperRank = n / 2, lowerRank = n % 2 == 1 ? upperRank : upperRank - 1;
  const std::size_t i1 = (n - 1) / 4, i3 = (3 * (n - 1)) / 4;
  std::size_t ranks[6] = {lowerRank, upperRank};
  if (fd) {
    const std::size_t all[6] = {i1, i1 + 1, lowerRank, upperRank, i3, i3 + 1};
    std::copy(all, all + 6, ranks);
  }
  const int pairs = fd ? 3 : 1;
  double lo = 0.0, hi = 0.0, x = 0.0;
  if (!robustRange(v, n, atLeastOf(ws.sample, 256), lo, hi, x)) {
    double vmin = 0.0, vmax = 0.0;
    sumAndRange(v, n, sum, vmin, vmax);
    if (!(vmax > vmin)) {  // all values are equal
      median = mode = vmin;
      return;
    }
    // When every wanted rank holds the sample's middle value, that value is the median, both
    // quartiles (so the IQR is 0) and the mode.
    std::size_t less = 0, equal = 0;
    countAround(v, n, x, less, equal);
    if (less <= ranks[0] && ranks[2 * pairs - 1] < less + equal) {
      median = mode = x;
      return;
    }
    lo = vmin;
    hi = vmax;
  }
  CoarseHistogram hist;
  hist.lo = lo;
  hist.scale = (CoarseHistogram::kBuckets - 2) / (hi - lo);
  std::uint16_t* __restrict bucket = atLeastOf(ws.bucket, n);
  sum = bucketIndicesAndSum(v, n, hist.lo, hist.scale, CoarseHistogram::kBuckets - 1, bucket);
  std::uint32_t* lanes = atLeastOf(ws.fdCount, static_cast<std::size_t>(kLanes) * 4097);
  countInto(bucket, n, lanes, CoarseHistogram::kBuckets, hist.count);
  int bk[6];
  std::size_t below[6];
  hist.find(ranks, 2 * pairs, bk, below);
  unsigned first[3], span[3];
  double* c[3];
  double* const cand = atLeastOf(ws.candidates, 3 * n);
  for (int r = 0; r < pairs; ++r) {
    first[r] = static_cast<unsigned>(bk[2 * r]);
    span[r] = static_cast<unsigned>(bk[2 * r + 1] - bk[2 * r]);
    c[r] = cand + r * n;
  }
  std::size_t m[3];
  if (fd) packCandidates<3>(v, bucket, n, first, span, c, m);
  else packCandidates<1>(v, bucket, n, first, span, c, m);
  double sel[6];
  for (int r = 0; r < pairs; ++r)
    selectRanks(c[r], m[r], below[2 * r], ranks[2 * r], ranks[2 * r + 1], sel[2 * r], sel[2 * r + 1]);
  const double* med = fd ? sel + 2 : sel;
  median = lowerRank == upperRank ? med[0] : 0.5 * (med[0] + med[1]);
  if (!wantMode) return;
  mode = median;
  if (!fd) return;
  const double f1 = 0.25 * static_cast<double>((n - 1) % 4), f3 = 0.25 * static_cast<double>((3 * (n - 1)) % 4);
  const double q1 = sel[0] + f1 * (sel[1] - sel[0]), q3 = sel[4] + f3 * (sel[5] - sel[4]);
  const double iqr = q3 - q1;
  if (!(iqr > 0)) return;
  const double h = 2.0 * iqr / std::cbrt(static_cast<double>(n));
  const double flo = q1 - 3.0 * iqr, fhi = q3 + 3.0 * iqr;
  const int bins = std::max(1, std::min(4096, static_cast<int>(std::ceil((fhi - flo) / h))));
  // Each sample's bin, `bins` for one outside [flo, fhi).
  std::uint16_t* __restrict bin = atLeastOf(ws.bin, n);
  binIndices(v, n, flo, fhi, h, bins - 1, bins, bin);
  std::vector<std::uint32_t> count(static_cast<std::size_t>(bins) + 1);
  countInto(bin, n, lanes, static_cast<std::size_t>(bins) + 1, count.data());
  int best = 0;
  long bestCount = -1;
  for (int b = 0; b < bins; ++b) {
    const long cnt = 2L * count[b] + (b > 0 ? count[b - 1] : 0) + (b + 1 < bins ? count[b + 1] : 0);
    if (cnt > bestCount) { bestCount = cnt; best = b; }
  }
  const double centre = flo + (best + 0.5) * h;
  // The samples within h of the centre.
  double near = 0.0;
  std::size_t picked = 0;
  sumNear(v, n, centre, h, near, picked);
  mode = picked > 0 ? near / static_cast<double>(picked) : centre;
}
}  // namespace

Result meanHelicalAxis(const JointData& data, const std::vector<int>& sel, bool weighted, const EstimateOptions& o) {
  return meanHelicalAxis(data, sel, helicalPairs(data, sel, o), weighted);
}

Result meanHelicalAxis(const JointData& data, const std::vector<int>& sel, const HelicalPairs& pairs, bool weighted) {
  const Method m = weighted ? Method::Mha : Method::MhaUnweighted;
  if (pairs.empty()) return pairFailure(m, pairs);
  const HelicalSums& sums = weighted ? pairs.weighted : pairs.unweighted;
  const Eigen::Vector3d a = principalDirection(sums);
  // Point nearest all axes, p = jointRef + B x with B spanning the plane normal to a.
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = a.unitOrthogonal();
  B.col(1) = a.cross(B.col(0));
  // Sums of w (I - n n^T), w (I - n n^T) s and w |s|^2 (s is normal to n by construction).
  const Eigen::Matrix3d& Psum = sums.P;
  const Eigen::Vector3d& vsum = sums.v;
  const double wsum = sums.w, s2sum = sums.s2;
  const Eigen::Matrix2d M = B.transpose() * Psum * B;
  const Eigen::Vector2d rhs = B.transpose() * (vsum - Psum * data.jointRef);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(M);
  if (!(es.eigenvalues()[0] > 1e-12 * std::max(1e-300, es.eigenvalues()[1])))
    return failed(m, Status::IllConditioned, "the helical axes do not define a point");
  Line axis;
  axis.direction = a;
  axis.point = data.jointRef + B * M.ldlt().solve(rhs);
  const double ss = std::max(0.0, axis.point.dot(Psum * axis.point) - 2.0 * axis.point.dot(vsum) + s2sum);
  Result r = finishAxis(m, data, sel, axis, static_cast<int>(pairs.size()));
  if (r.ok()) r.residualRmsMm = std::sqrt(ss / wsum);  // weighted RMS distance of the point to the pair axes
  return r;
}

Result schwartz(const JointData& data, const std::vector<int>& sel, Averaging averaging, const EstimateOptions& o) {
  return schwartz(data, sel, helicalPairs(data, sel, o), averaging, o.residuals);
}

namespace {

Method schwartzMethod(Averaging a) {
  return a == Averaging::Mean ? Method::SchwartzMean : a == Averaging::Median ? Method::SchwartzMedian : Method::SchwartzMode;
}

// The Schwartz averages `which[0..count)`: the sign alignment and the six component arrays
// are computed once, in one branch-free (vectorisable) pass over the pairs, and shared by all of
// them; the median and the mode then read each component's array.
void schwartzAverages(const JointData& data, const std::vector<int>& sel, const HelicalPairs& pairs,
                      const Averaging* which, int count, Result* out, bool residuals) {
  if (pairs.empty()) {
    for (int w = 0; w < count; ++w) out[w] = pairFailure(schwartzMethod(which[w]), pairs);
    return;
  }
  // Sign-align the directions to their principal direction before averaging.
  const Eigen::Vector3d ref = principalDirection(pairs.unweighted);
  const std::size_t n = pairs.size();
  bool wantMedian = false, wantMode = false;
  for (int w = 0; w < count; ++w) {
    wantMedian |= which[w] != Averaging::Mean;
    wantMode |= which[w] == Averaging::Mode;
  }
  // The six components of pair k: the direction flipped to ref's side (sign = -1 when
  // n.ref < 0; an exact negation, done as a multiplication because the flips are as random as
  // the order of the two frames' angles), then the pair axis's point nearest the origin O,
  // relative to O: s + n (n.O) - O.
  const Eigen::Vector3d& O = pairs.schwartzOrigin;
  const double Ox = O.x(), Oy = O.y(), Oz = O.z(), rx = ref.x(), ry = ref.y(), rz = ref.z();
  const double *__restrict pnx = pairs.column(HelicalPairs::Nx), *__restrict pny = pairs.column(HelicalPairs::Ny),
               *__restrict pnz = pairs.column(HelicalPairs::Nz), *__restrict psx = pairs.column(HelicalPairs::Sx),
               *__restrict psy = pairs.column(HelicalPairs::Sy), *__restrict psz = pairs.column(HelicalPairs::Sz);
  AveragingScratch& scratch = averagingScratch();
  double* c0 = atLeastOf(scratch.comp, 6 * n);
  {
    double *__restrict dx = c0, *__restrict dy = c0 + n, *__restrict dz = c0 + 2 * n, *__restrict px = c0 + 3 * n,
           *__restrict py = c0 + 4 * n, *__restrict pz = c0 + 5 * n;
    // One pair (doubles) or two (lanes::F64x2): no accumulation, so the lanes are independent.
    auto put = [](auto x, double* p) {
      if constexpr (std::is_same_v<decltype(x), double>) *p = x;
      else x.store(p);
    };
    auto align = [&](auto nx, auto ny, auto nz, auto sx, auto sy, auto sz, std::size_t at) {
      using V = decltype(nx);
      const auto b = [](double x) { return lanes::broadcast<V>(x); };
      const V sign = lanes::select(lanes::less(nx * b(rx) + ny * b(ry) + nz * b(rz), b(0.0)), b(-1.0), b(1.0));
      const V nO = nx * b(Ox) + ny * b(Oy) + nz * b(Oz);
      put(sign * nx, dx + at); put(sign * ny, dy + at); put(sign * nz, dz + at);
      put(sx + nx * nO - b(Ox), px + at); put(sy + ny * nO - b(Oy), py + at); put(sz + nz * nO - b(Oz), pz + at);
    };
    using lanes::F64x2;
    std::size_t k = 0;
    for (; k + 1 < n; k += 2)
      align(F64x2::load(pnx + k), F64x2::load(pny + k), F64x2::load(pnz + k), F64x2::load(psx + k), F64x2::load(psy + k),
            F64x2::load(psz + k), k);
    if (k < n) align(pnx[k], pny[k], pnz[k], psx[k], psy[k], psz[k], k);
  }
  std::vector<Eigen::Vector3d> dir(count), point(count);
  for (int c = 0; c < 6; ++c) {
    // The sum (for the mean), with the median and the mode when they are wanted.
    const double* __restrict v = c0 + c * n;
    double total = 0.0, median = 0.0, mode = 0.0;
    if (wantMedian) {
      medianAndMode(v, n, wantMode, scratch, total, median, mode);
    } else {
      double lo = 0.0, hi = 0.0;
      sumAndRange(v, n, total, lo, hi);
    }
    const double mean = total / static_cast<double>(n);
    for (int w = 0; w < count; ++w) {
      const double a = which[w] == Averaging::Mean ? mean : which[w] == Averaging::Median ? median : mode;
      (c < 3 ? dir[w][c] : point[w][c - 3]) = a;
    }
  }
  bool ok[3] = {false, false, false};
  for (int w = 0; w < count; ++w) {
    const Method m = schwartzMethod(which[w]);
    if (!(dir[w].norm() > 1e-12)) { out[w] = failed(m, Status::IllConditioned, "the averaged direction vanishes"); continue; }
    Line axis;
    axis.direction = dir[w].normalized();
    axis.point = O + point[w] - axis.direction * axis.direction.dot(point[w]);  // orthogonalise the point about O
    out[w] = finishAxis(m, data, sel, axis, static_cast<int>(n));
    ok[w] = out[w].ok() && residuals;
    if (!residuals) out[w].residualRmsMm = std::numeric_limits<double>::quiet_NaN();  // not computed
  }
  // Sums of squared distances of each point to the pair axes, |v|^2 - (n.v)^2: one pass each.
  for (int w = 0; w < count; ++w) {
    if (!ok[w]) continue;
    const Eigen::Vector3d& p = out[w].axisRef.point;
    double ss = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double vx = p.x() - psx[k], vy = p.y() - psy[k], vz = p.z() - psz[k];
      const double nv = pnx[k] * vx + pny[k] * vy + pnz[k] * vz;
      ss += vx * vx + vy * vy + vz * vz - nv * nv;
    }
    out[w].residualRmsMm = std::sqrt(std::max(0.0, ss) / static_cast<double>(n));
  }
}

}  // namespace

Result schwartz(const JointData& data, const std::vector<int>& sel, const HelicalPairs& pairs, Averaging averaging,
                bool residuals) {
  Result r;
  schwartzAverages(data, sel, pairs, &averaging, 1, &r, residuals);
  return r;
}

std::array<Result, 3> schwartzAll(const JointData& data, const std::vector<int>& sel, const HelicalPairs& pairs,
                                  bool residuals) {
  const Averaging which[3] = {Averaging::Mean, Averaging::Median, Averaging::Mode};
  std::array<Result, 3> out;
  schwartzAverages(data, sel, pairs, which, 3, out.data(), residuals);
  return out;
}

}  // namespace jointfit
