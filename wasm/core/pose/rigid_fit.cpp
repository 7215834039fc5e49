#include "pose/rigid_fit.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>

#include "util/lanes.h"

namespace jointfit {
namespace {

constexpr int kMaxNewtonSteps = 50;
constexpr double kNewtonRelTol = 1e-13;
// The adjugate column's norm scales like the product of the three eigenvalue gaps; below this
// fraction of lambda_max^3 the eigenvector is ill-determined and the SVD path is used instead.
// At a double top eigenvalue (collinear points) Newton's lambda is only good to about
// sqrt(machine epsilon) of lambda_max, where the rounding of c2 and c0 leaves it: the column is
// then up to about 1e-7 lambda_max^3 (4 lambda_max^2 times lambda's error), so the bound sits
// above that. A real cluster's gaps are a sizeable fraction of lambda_max: declined only when
// the top two eigenvalues are within about 2.5e-7 of lambda_max (the SVD's answer then).
constexpr double kMinAdjugateRel = 1e-6;

// Horn's key matrix of H (q^T K q = sum_k b_k . (R(q) a_k) for unit quaternions q) and the
// characteristic polynomial's coefficients (Theobald 2005, Eqs. 6-8), for one problem (V = double)
// or two (V = lanes::F64x2, one per lane). h: H row-major; K: row-major.
template <class V>
void keyMatrix(const V* h, V* K, V& c2, V& c1, V& c0) {
  const V Sxx = h[0], Sxy = h[1], Sxz = h[2];
  const V Syx = h[3], Syy = h[4], Syz = h[5];
  const V Szx = h[6], Szy = h[7], Szz = h[8];
  K[0] = Sxx + Syy + Szz; K[1] = Syz - Szy;        K[2] = Szx - Sxz;         K[3] = Sxy - Syx;
  K[4] = K[1];            K[5] = Sxx - Syy - Szz;  K[6] = Sxy + Syx;         K[7] = Szx + Sxz;
  K[8] = K[2];            K[9] = K[6];             K[10] = -Sxx + Syy - Szz; K[11] = Syz + Szy;
  K[12] = K[3];           K[13] = K[7];            K[14] = K[11];            K[15] = -Sxx - Syy + Szz;
  V ss = h[0] * h[0];
  for (int i = 1; i < 9; ++i) ss += h[i] * h[i];
  c2 = lanes::broadcast<V>(-2.0) * ss;
  // det H and det K as Eigen's determinant() forms them (Eigen/src/LU/Determinant.h): at a
  // double root of P (collinear points) its rounding decides whether QCP declines.
  c1 = lanes::broadcast<V>(-8.0) * ((Sxx * (Syy * Szz - Syz * Szy) - Sxy * (Syx * Szz - Syz * Szx)) +
                                    Sxz * (Syx * Szy - Syy * Szx));
  const auto m = [&](int r, int c) { return K[4 * r + c]; };
  const auto det2 = [&](int i0, int i1) { return m(i0, 0) * m(i1, 1) - m(i1, 0) * m(i0, 1); };
  const V d01 = det2(0, 1), d02 = det2(0, 2), d03 = det2(0, 3), d12 = det2(1, 2), d13 = det2(1, 3), d23 = det2(2, 3);
  const auto det3 = [&](int i0, V e0, int i1, V e1, int i2, V e2) {
    return m(i0, 2) * e0 + (-m(i1, 2) * e1 + m(i2, 2) * e2);
  };
  const V d30 = det3(1, d23, 2, d13, 3, d12), d31 = det3(0, d23, 2, d03, 3, d02);
  const V d32 = det3(0, d13, 1, d03, 3, d01), d33 = det3(0, d12, 1, d02, 2, d01);
  c0 = (-m(0, 3) * d30 + m(1, 3) * d31) + (-m(2, 3) * d32 + m(3, 3) * d33);
}

// Determinant of the 3x3 matrix made of rows r0, r1, r2 (4 entries each) at columns c0, c1, c2.
template <class V>
V det3(const V* r0, const V* r1, const V* r2, int c0, int c1, int c2) {
  return r0[c0] * (r1[c1] * r2[c2] - r1[c2] * r2[c1]) - r0[c1] * (r1[c0] * r2[c2] - r1[c2] * r2[c0]) +
         r0[c2] * (r1[c0] * r2[c1] - r1[c1] * r2[c0]);
}

// QCP's eigenvalue and eigenvector steps, written once for one problem (V = double) or two
// (V = lanes::F64x2, one per lane, each lane the same operations as one problem alone).
// In: the key matrix K (row-major), the coefficients, lambda = E0. Out: lambda_max, and q, a
// column of adj(K - lambda_max I), not normalised.
template <class V>
void eigenStep(const V* K, V c2, V c1, V c0, V& lambda, V* q) {
  const auto b = [](double x) { return lanes::broadcast<V>(x); };
  // Newton's method from E0 >= lambda_max. A problem stops (its lambda frozen) where dp = 0, or
  // once a step is below the tolerance; the other lane goes on.
  auto active = lanes::lessEqual(b(0.0), b(0.0));  // true
  for (int it = 0; it < kMaxNewtonSteps; ++it) {
    const V l2 = lambda * lambda;
    const V p = (l2 + c2) * l2 + c1 * lambda + c0;
    const V dp = (b(4.0) * l2 + b(2.0) * c2) * lambda + c1;
    const auto update = lanes::both(active, lanes::notEqual(dp, b(0.0)));
    const V step = p / dp;
    lambda = lanes::select(update, lambda - step, lambda);
    active = lanes::butNot(update, lanes::lessEqual(lanes::abs(step), b(kNewtonRelTol) * lanes::abs(lambda)));
    if (!lanes::any(active)) break;
  }
  V A[16];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) A[4 * r + c] = r == c ? K[4 * r + c] - lambda : K[4 * r + c];
  // A null vector of A is any non-zero column of adj(A) = c v v^T. Its diagonal, the principal
  // 3x3 minors, is c v_j^2: take the column j with the largest one (|v_j| >= 1/2).
  static const int kOthers[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  V bestMinor = b(-1.0), j = b(0.0);
  for (int c = 0; c < 4; ++c) {
    const int* o = kOthers[c];
    const V m = lanes::abs(det3(A + 4 * o[0], A + 4 * o[1], A + 4 * o[2], o[0], o[1], o[2]));
    const auto larger = lanes::greater(m, bestMinor);
    bestMinor = lanes::select(larger, m, bestMinor);
    j = lanes::select(larger, b(c), j);
  }
  // Column j of the adjugate: entry i is (-1)^(i+j) times the minor without row j and column i
  // (the common sign (-1)^j is dropped: q and -q are one rotation). Rows kOthers[j], chosen per
  // lane: j == 0 ? 1 : 0, j <= 1 ? 2 : 1, j <= 2 ? 3 : 2.
  V r0[4], r1[4], r2[4];
  const auto j0 = lanes::lessEqual(j, b(0.0)), j1 = lanes::lessEqual(j, b(1.0)), j2 = lanes::lessEqual(j, b(2.0));
  for (int c = 0; c < 4; ++c) {
    r0[c] = lanes::select(j0, A[4 + c], A[c]);
    r1[c] = lanes::select(j1, A[8 + c], A[4 + c]);
    r2[c] = lanes::select(j2, A[12 + c], A[8 + c]);
  }
  q[0] = det3(r0, r1, r2, 1, 2, 3);
  q[1] = -det3(r0, r1, r2, 0, 2, 3);
  q[2] = det3(r0, r1, r2, 0, 1, 3);
  q[3] = -det3(r0, r1, r2, 0, 1, 2);
}

// The rotation (row-major R) from lambda_max and the adjugate column q, and where it is valid:
// false where the eigenvector is ill-determined (R is then not a rotation). The product formula
// is Eigen's Quaternion::toRotationMatrix. unit (optional): the normalised q, (w, x, y, z).
template <class V>
auto finishRotation(V lambda, const V* q, V* R, V* unit) {
  const auto b = [](double x) { return lanes::broadcast<V>(x); };
  const V norm = lanes::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const auto ok = lanes::both(lanes::both(lanes::greater(lambda, b(0.0)), lanes::less(lambda, b(HUGE_VAL))),
                              lanes::greater(norm, b(kMinAdjugateRel) * (lambda * lambda * lambda)));
  const V w = q[0] / norm, x = q[1] / norm, y = q[2] / norm, z = q[3] / norm;
  if (unit) { unit[0] = w; unit[1] = x; unit[2] = y; unit[3] = z; }
  const V tx = b(2.0) * x, ty = b(2.0) * y, tz = b(2.0) * z;
  const V twx = tx * w, twy = ty * w, twz = tz * w;
  const V txx = tx * x, txy = ty * x, txz = tz * x;
  const V tyy = ty * y, tyz = tz * y, tzz = tz * z;
  R[0] = b(1.0) - (tyy + tzz); R[1] = txy - twz;            R[2] = txz + twy;
  R[3] = txy + twz;            R[4] = b(1.0) - (txx + tzz); R[5] = tyz - twx;
  R[6] = txz - twy;            R[7] = tyz + twx;            R[8] = b(1.0) - (txx + tyy);
  return ok;
}

template <class V>
auto qcp(const V* h, V E0, V* R, V* unit = nullptr) {
  V K[16], c2, c1, c0, q[4], lambda = E0;
  keyMatrix(h, K, c2, c1, c0);
  eigenStep<V>(K, c2, c1, c0, lambda, q);
  return finishRotation(lambda, q, R, unit);
}

}  // namespace

bool qcpRotation(const double h[9], double E0, double R[9], double* unit) { return qcp(h, E0, R, unit); }

void qcpRotation(const lanes::F64x2 h[9], lanes::F64x2 E0, lanes::F64x2 R[9], bool ok[2], lanes::F64x2* unit) {
  const lanes::Mask2 m = qcp(h, E0, R, unit);
  ok[0] = lanes::lane0(m);
  ok[1] = lanes::lane1(m);
}

bool qcpRotation(const Eigen::Matrix3d& H, double E0, Eigen::Matrix3d& R) {
  double h[9], r[9];
  for (int i = 0; i < 9; ++i) h[i] = H(i / 3, i % 3);
  if (!qcp(h, E0, r)) return false;
  for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = r[i];
  return true;
}

void qcpRotation2(const Eigen::Matrix3d& Ha, double Ea, const Eigen::Matrix3d& Hb, double Eb, Eigen::Matrix3d& Ra,
                  Eigen::Matrix3d& Rb, bool ok[2]) {
  using lanes::F64x2;
  F64x2 h[9], r[9];
  for (int i = 0; i < 9; ++i) h[i] = F64x2::of(Ha(i / 3, i % 3), Hb(i / 3, i % 3));
  qcpRotation(h, F64x2::of(Ea, Eb), r, ok);
  for (int i = 0; i < 9; ++i) {
    if (ok[0]) Ra(i / 3, i % 3) = r[i].lane0();
    if (ok[1]) Rb(i / 3, i % 3) = r[i].lane1();
  }
}

void umeyamaRotation(const Eigen::Matrix3Xd& local, const Eigen::Matrix3Xd& lab, Eigen::Matrix3d& R,
                     Eigen::Vector3d& t) {
  const Eigen::Matrix4d T = Eigen::umeyama(local, lab, false);
  R = T.topLeftCorner<3, 3>();
  t = T.topRightCorner<3, 1>();
}

}  // namespace jointfit
