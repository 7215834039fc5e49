#include "pose/rigid_fit.h"

#include <Eigen/Geometry>
#include <cmath>

#include "util/lanes.h"

namespace jointfit {
namespace {

constexpr int kMaxNewtonSteps = 50;
constexpr double kNewtonRelTol = 1e-13;
// The adjugate column's norm scales like the product of the three eigenvalue gaps; below this
// fraction of lambda_max^3 the eigenvector is ill-determined and the SVD path is used instead.
constexpr double kMinAdjugateRel = 1e-9;

// Horn's key matrix of H (q^T K q = sum_k b_k . (R(q) a_k) for unit quaternions q) and the
// characteristic polynomial's coefficients (Theobald 2005, Eqs. 6-8).
void keyMatrix(const Eigen::Matrix3d& H, Eigen::Matrix4d& K, double& c2, double& c1, double& c0) {
  const double Sxx = H(0, 0), Sxy = H(0, 1), Sxz = H(0, 2);
  const double Syx = H(1, 0), Syy = H(1, 1), Syz = H(1, 2);
  const double Szx = H(2, 0), Szy = H(2, 1), Szz = H(2, 2);
  K << Sxx + Syy + Szz, Syz - Szy, Szx - Sxz, Sxy - Syx,
       Syz - Szy, Sxx - Syy - Szz, Sxy + Syx, Szx + Sxz,
       Szx - Sxz, Sxy + Syx, -Sxx + Syy - Szz, Syz + Szy,
       Sxy - Syx, Szx + Sxz, Syz + Szy, -Sxx - Syy + Szz;
  c2 = -2.0 * H.squaredNorm();
  c1 = -8.0 * H.determinant();
  c0 = K.determinant();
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

// The rotation from lambda_max and the adjugate column; false when the eigenvector is
// ill-determined (R untouched).
bool finishRotation(double lambda, Eigen::Vector4d best, Eigen::Matrix3d& R) {
  if (!(lambda > 0.0) || !std::isfinite(lambda)) return false;
  const double bestNorm = best.squaredNorm();
  const double scale = lambda * lambda * lambda;
  if (!(std::sqrt(bestNorm) > kMinAdjugateRel * scale)) return false;
  best /= std::sqrt(bestNorm);
  R = Eigen::Quaterniond(best[0], best[1], best[2], best[3]).toRotationMatrix();
  return true;
}

}  // namespace

bool qcpRotation(const Eigen::Matrix3d& H, double E0, Eigen::Matrix3d& R) {
  Eigen::Matrix4d K;
  double c2, c1, c0;
  keyMatrix(H, K, c2, c1, c0);
  double k[16], q[4], lambda = E0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) k[4 * r + c] = K(r, c);
  eigenStep<double>(k, c2, c1, c0, lambda, q);
  return finishRotation(lambda, Eigen::Vector4d(q[0], q[1], q[2], q[3]), R);
}

void qcpRotation2(const Eigen::Matrix3d& Ha, double Ea, const Eigen::Matrix3d& Hb, double Eb, Eigen::Matrix3d& Ra,
                  Eigen::Matrix3d& Rb, bool ok[2]) {
  using lanes::F64x2;
  Eigen::Matrix4d Ka, Kb;
  double a2, a1, a0, b2, b1, b0;
  keyMatrix(Ha, Ka, a2, a1, a0);
  keyMatrix(Hb, Kb, b2, b1, b0);
  F64x2 k[16], q[4], lambda = F64x2::of(Ea, Eb);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) k[4 * r + c] = F64x2::of(Ka(r, c), Kb(r, c));
  eigenStep<F64x2>(k, F64x2::of(a2, b2), F64x2::of(a1, b1), F64x2::of(a0, b0), lambda, q);
  ok[0] = finishRotation(lambda.lane0(), Eigen::Vector4d(q[0].lane0(), q[1].lane0(), q[2].lane0(), q[3].lane0()), Ra);
  ok[1] = finishRotation(lambda.lane1(), Eigen::Vector4d(q[0].lane1(), q[1].lane1(), q[2].lane1(), q[3].lane1()), Rb);
}

void umeyamaRotation(const Eigen::Matrix3Xd& local, const Eigen::Matrix3Xd& lab, Eigen::Matrix3d& R,
                     Eigen::Vector3d& t) {
  const Eigen::Matrix4d T = Eigen::umeyama(local, lab, false);
  R = T.topLeftCorner<3, 3>();
  t = T.topRightCorner<3, 1>();
}

}  // namespace jointfit
