// The hot loops of estimatePoses (pose.cpp), on frames with every marker of the segment
// visible: each frame's least-squares pose against the reference shape by QCP, the frame in
// local coordinates (the generalised Procrustes passes), and its fit residuals.
//
// Every kernel is written once over a value type V, either double (one frame) or lanes::F64x2
// (two frames, one in each lane: wasm SIMD, or the compiler's two-double vector natively, the
// same bits; util/lanes.h). Each lane sums over the markers in their order and no sum is split
// across lanes, so a frame's pose and residuals have the same bits whichever way it was fitted
// (tests/native/qcp_kernels_test.cpp checks the lanes against the scalar path).
//
// The pose is the least-squares fit of Söderkvist & Wedin (1993): the rotation maximising
// tr(R H) for the cross-covariance H = sum_k a_k (b_k - cb)^T of the centred shape a and the
// frame's markers b about their centroid cb, found by Theobald's (2005) QCP (rigid_fit.h), and
// t = cb - R mean a.
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <type_traits>
#include <vector>

#include "pose/rigid_fit.h"
#include "util/lanes.h"

namespace jointfit {
namespace qcp_kernels {

using lanes::F64x2;

/// Lane i of v (V = double: v itself).
inline double laneOf(double v, int) { return v; }
inline double laneOf(F64x2 v, int i) { return i ? v.lane1() : v.lane0(); }

/// v with lane i replaced by x (V = double: v = x).
inline void setLane(double& v, int, double x) { v = x; }
inline void setLane(F64x2& v, int i, double x) { v = i ? F64x2::of(v.lane0(), x) : F64x2::of(x, v.lane1()); }

/// Coordinate o of the frame rows[0] (V = double), or of rows[0] and rows[1] in lanes 0 and 1.
template <class V>
inline V loadLanes(const double* const* rows, int o) {
  if constexpr (std::is_same_v<V, double>) return rows[0][o];
  else return F64x2::of(rows[0][o], rows[1][o]);
}

/// The reference shape's centred columns, mean and sum of squares: the same in every frame with
/// all markers visible, so computed once per shape (set).
struct CentredShape {
  int K = 0;
  std::vector<double> coords;  // x of every marker, then y, then z
  double *ax = nullptr, *ay = nullptr, *az = nullptr;  // into coords
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double ss = 0.0;  // sum_k |a_k - mean a|^2

  explicit CentredShape(int markers) : K(markers), coords(3 * static_cast<std::size_t>(markers)) {
    ax = coords.data();
    ay = ax + K;
    az = ay + K;
  }
  CentredShape(const CentredShape&) = delete;
  CentredShape& operator=(const CentredShape&) = delete;
  void set(const Eigen::Matrix3Xd& sh) {
    mean = sh.rowwise().mean();
    ss = 0.0;
    for (int k = 0; k < K; ++k) {
      const Eigen::Vector3d c = sh.col(k) - mean;
      ax[k] = c.x(); ay[k] = c.y(); az[k] = c.z();
      ss += c.squaredNorm();
    }
  }
};

/// A frame's markers as fitFrames read them (lab x, y, z per marker), for one frame (double) or
/// two (F64x2): the buffers of the fixed-size hot loops (no heap traffic per frame).
struct FrameMarkers {
  std::vector<F64x2> two;
  std::vector<double> one;
  explicit FrameMarkers(int K) : two(3 * static_cast<std::size_t>(K)), one(3 * static_cast<std::size_t>(K)) {}
  template <class V>
  V* of() {
    if constexpr (std::is_same_v<V, double>) return one.data();
    else return two.data();
  }
};

/// The rotation of the full frame rows[0] (V = double) or of rows[0] and rows[1] (V = F64x2,
/// lane i the frame rows[i]) against `shape`: the segment's markers (trial marker indices
/// markers[0..K), coordinates 3 m, 3 m + 1, 3 m + 2 of a row) read straight into lab, their
/// centroid cb, H = sum_k a_k (b_k - cb)^T and G = sum_k |a_k|^2 + |b_k - cb|^2, then QCP
/// (rigid_fit.h) on H and G / 2, R row-major. ok[i]: lane i's rotation is QCP's (else the
/// caller fits that frame with umeyama: lanePose); both false without fastRotation. With
/// testVisible, false (and nothing fitted) when a marker is missing in a frame. unit (may be
/// null): QCP's unit quaternions (w, x, y, z).
///
/// Not inlined: as a function of its own, fitFrames gets QCP (rigid_fit.cpp) inlined into it by
/// the wasm build's link-time optimisation, its H, R and quaternions kept out of memory;
/// inlined into its two callers, it calls QCP instead, about 5 % slower per frame in wasm.
template <class V>
__attribute__((noinline)) bool fitFrames(const CentredShape& shape, const int* markers, const double* const* rows, V* lab,
                                         V* cb, V* R, bool* ok, bool testVisible, bool fastRotation, V* unit = nullptr) {
  // (The shape's size and columns are read once: the stores below could otherwise alias them.)
  const int K = shape.K;
  const double *const ax = shape.ax, *const ay = shape.ay, *const az = shape.az;
  const double ss = shape.ss;
  const auto b = [](double x) { return lanes::broadcast<V>(x); };
  const V zero = b(0.0);
  V cx = zero, cy = zero, cz = zero;
  for (int k = 0; k < K; ++k) {
    const int o = 3 * markers[k];
    const V x = loadLanes<V>(rows, o), y = loadLanes<V>(rows, o + 1), z = loadLanes<V>(rows, o + 2);
    lab[3 * k] = x; lab[3 * k + 1] = y; lab[3 * k + 2] = z;
    cx += x; cy += y; cz += z;
  }
  // A non-finite coordinate (a missing marker) makes its sum non-finite, and s - s is then
  // NaN, not 0. (A sum of finite coordinates that overflows ends the fast path too, to the
  // same effect: the general path.)
  if (testVisible) {
    const V s = cx + cy + cz;
    if (lanes::any(lanes::notEqual(s - s, zero))) return false;
  }
  const V n = b(static_cast<double>(K));
  cb[0] = cx / n; cb[1] = cy / n; cb[2] = cz / n;
  V h[9], g = zero;
  for (V& e : h) e = zero;
  for (int k = 0; k < K; ++k) {
    const V ux = lab[3 * k] - cb[0], uy = lab[3 * k + 1] - cb[1], uz = lab[3 * k + 2] - cb[2];
    const V xa = b(ax[k]), ya = b(ay[k]), za = b(az[k]);
    h[0] += xa * ux; h[1] += xa * uy; h[2] += xa * uz;
    h[3] += ya * ux; h[4] += ya * uy; h[5] += ya * uz;
    h[6] += za * ux; h[7] += za * uy; h[8] += za * uz;
    g += ux * ux + uy * uy + uz * uz;
  }
  ok[0] = ok[1] = false;
  if (!fastRotation) return true;
  const V E0 = b(0.5) * (b(ss) + g);
  if constexpr (std::is_same_v<V, double>) ok[0] = qcpRotation(h, E0, R, unit);
  else qcpRotation(h, E0, R, ok, unit);
  return true;
}

/// Lane i's pose from fitFrames (R, cb; the frame's markers in lab): Ri from R and
/// ti = cb - Ri mean a where QCP fitted it (ok); else umeyama (the fallback) on the frame's
/// markers against sh (the uncentred shape; labN: a 3 x K buffer), its rotation then written
/// into lane i of R.
template <class V>
inline void lanePose(V* R, const V* cb, const V* lab, bool ok, int i, const CentredShape& shape, const Eigen::Matrix3Xd& sh,
                     Eigen::Matrix3Xd& labN, Eigen::Matrix3d& Ri, Eigen::Vector3d& ti) {
  if (ok) {
    for (int r = 0; r < 9; ++r) Ri(r / 3, r % 3) = laneOf(R[r], i);
    ti = Eigen::Vector3d(laneOf(cb[0], i), laneOf(cb[1], i), laneOf(cb[2], i)) - Ri * shape.mean;
    return;
  }
  for (int j = 0; j < shape.K; ++j)
    labN.col(j) = Eigen::Vector3d(laneOf(lab[3 * j], i), laneOf(lab[3 * j + 1], i), laneOf(lab[3 * j + 2], i));
  umeyamaRotation(sh, labN, Ri, ti);
  for (int r = 0; r < 9; ++r) setLane(R[r], i, Ri(r / 3, r % 3));
}

/// The frames posed by fitFrames (R, cb; their markers in lab), one or two, in local
/// coordinates: R^T (b_k - t) = R^T (b_k - cb) + mean a (as t = cb - R mean a), added to `sums`
/// (x, y, z per marker) where keep (a bool, or a lane mask), and their largest squared distance
/// from the shape sh (its columns, uncentred), worst. One pass of generalised Procrustes
/// (Gower 1975): the frames aligned to the current shape and averaged.
template <class V, class Keep>
inline void localCoordinates(const V* R, const V* cb, const V* lab, const CentredShape& shape, const Eigen::Matrix3Xd& sh,
                             Keep keep, V& worst, V* sums) {
  const auto b = [](double x) { return lanes::broadcast<V>(x); };
  const int K = shape.K;
  const double* const a = sh.data();  // column k at 3 k
  const V zero = b(0.0), mx = b(shape.mean.x()), my = b(shape.mean.y()), mz = b(shape.mean.z());
  V far = zero;
  for (int k = 0; k < K; ++k) {
    const V ux = lab[3 * k] - cb[0], uy = lab[3 * k + 1] - cb[1], uz = lab[3 * k + 2] - cb[2];
    const V lx = R[0] * ux + R[3] * uy + R[6] * uz + mx;
    const V ly = R[1] * ux + R[4] * uy + R[7] * uz + my;
    const V lz = R[2] * ux + R[5] * uy + R[8] * uz + mz;
    const V dx = lx - b(a[3 * k]), dy = ly - b(a[3 * k + 1]), dz = lz - b(a[3 * k + 2]);
    far = lanes::max(far, dx * dx + dy * dy + dz * dz);
    sums[3 * k] += lanes::select(keep, lx, zero);
    sums[3 * k + 1] += lanes::select(keep, ly, zero);
    sums[3 * k + 2] += lanes::select(keep, lz, zero);
  }
  worst = far;
}

/// The residuals of fitFrames' frames (R, cb; their markers in lab): R a_k + t - b_k =
/// R (a_k - mean a) - (b_k - cb), as t = cb - R mean a, in marker order in each lane: their sum
/// of squares ss and the first largest, worst, at marker worstK (a double).
template <class V>
inline void fitResiduals(const V* R, const V* cb, const V* lab, const CentredShape& shape, V& ss, V& worst, V& worstK) {
  const auto b = [](double x) { return lanes::broadcast<V>(x); };
  const int K = shape.K;
  const double *const ax = shape.ax, *const ay = shape.ay, *const az = shape.az;
  V sum = b(0.0), largest = b(-1.0), at = b(-1.0);
  for (int k = 0; k < K; ++k) {
    const V xa = b(ax[k]), ya = b(ay[k]), za = b(az[k]);
    const V rx = R[0] * xa + R[1] * ya + R[2] * za - (lab[3 * k] - cb[0]);
    const V ry = R[3] * xa + R[4] * ya + R[5] * za - (lab[3 * k + 1] - cb[1]);
    const V rz = R[6] * xa + R[7] * ya + R[8] * za - (lab[3 * k + 2] - cb[2]);
    const V r2 = rx * rx + ry * ry + rz * rz;
    sum += r2;
    const auto larger = lanes::greater(r2, largest);
    largest = lanes::select(larger, r2, largest);
    at = lanes::select(larger, b(static_cast<double>(k)), at);
  }
  ss = sum;
  worst = largest;
  worstK = at;
}

}  // namespace qcp_kernels
}  // namespace jointfit
