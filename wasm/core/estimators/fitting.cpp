// Fitting techniques for a hinge axis (docs/methods.md §3): algebraic, geometric and cylinder axis fits.
//
// All three work on the moving segment's markers expressed in the reference segment's frame
// (JointData::movingInRef). For a perfect hinge each moving marker k traces a circle: in a plane
// normal to the axis (plane offset h_k along the axis), centred on the axis, radius r_k. The
// reference frame is assumed to carry the axis (it is fixed in the reference segment), so the
// reference segment's own marker noise enters only through its pose, i.e. through movingInRef.
//
// Equations referred to by `// Eq. (Fn)` below (our numbering; the source papers number theirs
// differently). p_ik is sample i of marker k (n_k visible samples), m_k their mean, and
//   C_k = sum_i (p_ik - m_k)(p_ik - m_k)^T                                       (F1)
//   B_k = sum_i (p_ik - m_k) |p_ik|^2                                            (F2)
//   A   = 2 sum_k C_k / n_k,      b = sum_k B_k / n_k                            (F3)
// Gamage & Lasenby (2002) minimise sum_k (1/n_k) sum_i (|p_ik - c|^2 - r_k^2)^2 over c and r_k;
// eliminating r_k leaves the normal equations  A c = b                          (F4)
// For planar circles every C_k has the axis n as null vector, so n is the eigenvector of the
// smallest eigenvalue of A (equivalently of sum_k C_k / n_k)                     (F5)
// and the axis point is the pseudo-inverse solution of (F4) in the plane normal to n, using the
// two largest eigenpairs (l_j, e_j) of A:   c = sum_{j=1,2} e_j (e_j . b) / l_j   (F6)
// Geometric axis fit (Shakarji 1998), for axis point p0 and unit direction n, v = p - p0:
//   a_ik = n . v (axial coordinate),  rho_ik = |v - a_ik n| (distance to the axis) (F7)
//   f_geo(p0, n) = sum_k sum_i (rho_ik - r_k)^2 + (a_ik - h_k)^2                  (F8)
// with r_k = mean_i rho_ik and h_k = mean_i a_ik, the optimal radius and plane offset for a
// fixed axis (variable projection)                                               (F9)
// Cylinder axis fit: the same without the plane term,
//   f_cyl(p0, n) = sum_k sum_i (rho_ik - r_k)^2                                   (F10)
// (F11)-(F13), the derivatives both iterative fits use, are derived at evaluateAxis().
//
// Units: millimetres (positions, residuals), radians internally.
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "estimators/damped_newton.h"
#include "estimators/estimators.h"
#include "estimators/geometry.h"
#include "estimators/marker_samples.h"
#include "util/format.h"
#include "util/lanes.h"

namespace jointfit {
namespace {

/// Mean per-marker scatter (largest eigenvalue of sum_k C_k/n_k divided by the number of
/// markers) below this: the markers did not move relative to the reference, NoRotation.
constexpr double kNoMotionVarianceMm2 = 0.5 * 0.5;
/// Second eigenvalue of sum_k C_k/n_k below this fraction of the largest: every marker moved
/// along one line (a translation), the plane of the circles is undefined, IllConditioned.
constexpr double kFlatScatterRatio = 1e-12;
// The LM driver and its tolerances: damped_newton.h.
/// A sample this close to the axis has no defined radial direction; its radial derivatives are
/// taken as zero.
constexpr double kTinyRadiusMm = 1e-9;

/// An axis in the samples' centred coordinates: p0 is its point nearest the samples' centroid.
struct Axis {
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
};

/// Closed-form axis (Eq. F5, F6); on degenerate input returns false and sets `fail`.
bool algebraicAxis(const MarkerSamples& s, Method m, Axis& axis, Result& fail) {
  const MarkerScatter sc = markerScatter(s);  // Eq. (F1)-(F3): M = sum_k C_k / n_k = A / 2
  const Eigen::Matrix3d& M = sc.C;
  const Eigen::Vector3d& b = sc.B;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);  // eigenvalues ascending
  if (es.info() != Eigen::Success || !es.eigenvalues().allFinite()) {
    fail = failed(m, Status::IllConditioned, "eigen-decomposition of the marker scatter failed");
    return false;
  }
  const Eigen::Vector3d l = es.eigenvalues();
  if (l[2] / s.markers() < kNoMotionVarianceMm2) {
    fail = failed(m, Status::NoRotation, "the moving markers barely move relative to the reference segment "
                                         "(RMS scatter " + formatNumber("%.3g", std::sqrt(l[2] / s.markers())) + " mm)");
    return false;
  }
  if (l[1] <= kFlatScatterRatio * l[2]) {
    fail = failed(m, Status::IllConditioned, "the moving markers move along parallel lines (a translation): "
                                             "the plane of rotation is undefined");
    return false;
  }
  axis.n = es.eigenvectors().col(0).normalized();  // Eq. (F5)
  // Eq. (F6): A = 2M, so A's eigenpairs are (2 l_j, e_j).
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int j = 1; j < 3; ++j) c += es.eigenvectors().col(j) * (es.eigenvectors().col(j).dot(b) / (2.0 * l[j]));
  axis.p0 = c - axis.n * axis.n.dot(c);
  return true;
}

/// An orthonormal pair spanning the plane normal to the unit vector n.
void tangentBasis(const Eigen::Vector3d& n, Eigen::Vector3d& u1, Eigen::Vector3d& u2) {
  Eigen::Index k;
  n.cwiseAbs().minCoeff(&k);
  u1 = n.cross(Eigen::Vector3d::Unit(k)).normalized();
  u2 = n.cross(u1);
}

/// The local quadratic model of the projected cost (Eq. F8 or F10) at an axis.
using AxisModel = QuadraticModel<4>;

/// Evaluates the projected cost (Eq. F8 or F10, with r_k and h_k from Eq. F9) at `axis`, with its
/// gradient and Hessian in the local parameters x = (alpha1, alpha2, gamma1, gamma2) of the chart
///   n(x) = normalize(n + alpha1 u1 + alpha2 u2),  p0(x) = p0 + gamma1 u1 + gamma2 u2.
/// Write v = p - p0 = a n + x1 u1 + x2 u2 and xi = (x1, x2)/rho, eta = (-xi2, xi1). At x = 0
///   grad a   = (x1, x2, 0, 0)                                                     (F11)
///   grad rho = -(a xi, xi)          [d rho/d alpha_j = -a (w.u_j)/rho, d rho/d gamma_j = -(w.u_j)/rho]
///   Hess a   = [-a I, -I; -I, 0]                                                  (F12)
///   Hess rho = [-rho xi xi^T + a^2/rho eta eta^T,  a/rho eta eta^T;  a/rho eta eta^T,  1/rho eta eta^T]
/// (blocks alpha, gamma), from a(x) = (a + alpha.(x - gamma))/sqrt(1 + |alpha|^2) and
/// rho^2 = a(0)^2 + |x - gamma|^2 - a(x)^2. Variable projection: the residuals e_i = f_i - mean_k f
/// are linear in the projected r_k, h_k, so the projected Jacobian is J - (per-marker mean of J),
/// and the Hessian of the projected cost / 2 is exactly J^T J + sum_i e_i Hess(f_i)       (F13)
/// (the mean of Hess f drops out because sum_i e_i = 0 per marker). Two passes per marker: the
/// first for the means, the second with exact centred residuals (the first pass keeps each
/// sample's coordinates a, x1, x2 and rho for the second). This is the hot loop of the
/// reproduction program: both passes take two samples at a time (lanes::F64x2: wasm SIMD, or
/// two scalars natively, the same bits), the even and odd samples of a marker in the two lanes
/// and an odd last sample added after them; a sample nearer the axis than kTinyRadiusMm has
/// 1/rho and e rho masked to zero, so its radial derivatives vanish.

/// The samples in structure-of-arrays form (x, y, z arrays, marker by marker as in
/// MarkerSamples), built once per fit, and the per-sample coordinates of evaluateAxis.
struct AxisSamples {
  std::vector<double> xyz;     // x[count], y[count], z[count]
  std::vector<double> coords;  // a[count], x1[count], x2[count], rho[count]
  explicit AxisSamples(const MarkerSamples& s) : xyz(3 * s.p.size()), coords(4 * s.p.size()) {
    const std::size_t n = s.p.size();
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) xyz[c * n + i] = s.p[i][c];
  }
};

/// An axis's frame (p0, n, u1, u2) in every lane.
template <class V>
struct AxisFrame {
  V p0[3], n[3], u1[3], u2[3];
  AxisFrame(const Axis& axis, const Eigen::Vector3d& u1v, const Eigen::Vector3d& u2v) {
    for (int c = 0; c < 3; ++c) {
      p0[c] = lanes::broadcast<V>(axis.p0[c]);
      n[c] = lanes::broadcast<V>(axis.n[c]);
      u1[c] = lanes::broadcast<V>(u1v[c]);
      u2[c] = lanes::broadcast<V>(u2v[c]);
    }
  }
};

/// Eq. (F7) for a sample at (x, y, z): v = p - p0, a = n.v, (x1, x2) = (u1.v, u2.v), rho.
template <class V>
inline void axisCoordinates(const AxisFrame<V>& f, V x, V y, V z, V& a, V& x1, V& x2, V& rho) {
  const V vx = x - f.p0[0], vy = y - f.p0[1], vz = z - f.p0[2];
  a = f.n[0] * vx + f.n[1] * vy + f.n[2] * vz;
  x1 = f.u1[0] * vx + f.u1[1] * vy + f.u1[2] * vz;
  x2 = f.u2[0] * vx + f.u2[1] * vy + f.u2[2] * vz;
  rho = lanes::sqrt(x1 * x1 + x2 * x2);
}

/// One marker's sums for Eq. (F11)-(F13), in lanes (or one sample's, as doubles).
template <class V>
struct AxisSums {
  // Radial residual: jr = (a q1, a q2, q1, q2) with q = -xi.
  V sq1, sq2, saq1, saq2;                      // sum jr
  V s11, s12, s22, sa11, sa12, sa22;           // sum q q^T a^m
  V saa11, saa12, saa22;
  V n0_11, n0_12, n0_22, n1_11, n1_12, n1_22;  // sum e/rho a^m eta eta^T
  V n2_11, n2_12, n2_22, p11, p12, p22;        // ..., sum e rho xi xi^T
  // Axial residual: ja = (x1, x2, 0, 0).
  V sx1, sx2, sxx11, sxx12, sxx22, sea2;
  V cost, g0, g1, g2, g3;
  AxisSums() {
    V* all[] = {&sq1, &sq2, &saq1, &saq2, &s11, &s12, &s22, &sa11, &sa12, &sa22, &saa11, &saa12, &saa22,
                &n0_11, &n0_12, &n0_22, &n1_11, &n1_12, &n1_22, &n2_11, &n2_12, &n2_22, &p11, &p12, &p22,
                &sx1, &sx2, &sxx11, &sxx12, &sxx22, &sea2, &cost, &g0, &g1, &g2, &g3};
    for (V* x : all) *x = lanes::broadcast<V>(0.0);
  }
};

/// One sample's (or two samples') terms of the sums, given the marker's r and h (Eq. F9).
template <bool kPlaneTerm, class V>
inline void addAxisSample(V a, V x1, V x2, V rho, V r, V h, AxisSums<V>& s) {
  const V zero = lanes::broadcast<V>(0.0);
  const V e = rho - r;  // Eq. (F8)/(F10): radial residual
  s.cost += e * e;
  const auto radial = lanes::greater(rho, lanes::broadcast<V>(kTinyRadiusMm));
  const V inv = lanes::select(radial, lanes::broadcast<V>(1.0) / rho, zero);
  const V q1 = -x1 * inv, q2 = -x2 * inv;
  const V q11 = q1 * q1, q12 = q1 * q2, q22 = q2 * q2;
  s.sq1 += q1; s.sq2 += q2; s.saq1 += a * q1; s.saq2 += a * q2;
  s.s11 += q11; s.s12 += q12; s.s22 += q22;
  s.sa11 += a * q11; s.sa12 += a * q12; s.sa22 += a * q22;
  s.saa11 += a * a * q11; s.saa12 += a * a * q12; s.saa22 += a * a * q22;
  s.g0 += e * a * q1; s.g1 += e * a * q2; s.g2 += e * q1; s.g3 += e * q2;  // Eq. (F11)
  // Eq. (F12), eta eta^T = (q22, -q12, q11).
  const V w0 = e * inv, w1 = w0 * a, w2 = w1 * a, wp = lanes::select(radial, e * rho, zero);
  s.n0_11 += w0 * q22; s.n0_12 = s.n0_12 - w0 * q12; s.n0_22 += w0 * q11;
  s.n1_11 += w1 * q22; s.n1_12 = s.n1_12 - w1 * q12; s.n1_22 += w1 * q11;
  s.n2_11 += w2 * q22; s.n2_12 = s.n2_12 - w2 * q12; s.n2_22 += w2 * q11;
  s.p11 += wp * q11; s.p12 += wp * q12; s.p22 += wp * q22;
  if (kPlaneTerm) {
    const V ea = a - h;  // Eq. (F8): axial residual
    s.cost += ea * ea;
    s.sx1 += x1; s.sx2 += x2;
    s.sxx11 += x1 * x1; s.sxx12 += x1 * x2; s.sxx22 += x2 * x2;
    s.g0 += ea * x1; s.g1 += ea * x2;  // Eq. (F11)
    s.sea2 += ea * ea;
  }
}

template <bool kPlaneTerm>
void evaluateAxis(const MarkerSamples& s, AxisSamples& soa, const Axis& axis, const Eigen::Vector3d& u1,
                  const Eigen::Vector3d& u2, AxisModel& model) {
  using lanes::F64x2;
  const std::size_t count = s.p.size();
  const double *px = soa.xyz.data(), *py = px + count, *pz = py + count;
  double *ca = soa.coords.data(), *cx1 = ca + count, *cx2 = cx1 + count, *crho = cx2 + count;
  const AxisFrame<F64x2> frame2(axis, u1, u2);
  const AxisFrame<double> frame1(axis, u1, u2);
  model = AxisModel();
  Eigen::Matrix4d& H = model.gaussNewton;
  Eigen::Matrix4d& N = model.newton;  // holds the second-order part until the end
  Eigen::Vector4d& g = model.g;
  for (int k = 0; k < s.markers(); ++k) {
    const int b0 = s.begin[k], b1 = s.begin[k + 1];
    const double nk = b1 - b0;
    const bool odd = (b1 - b0) % 2 == 1;
    const int pairsEnd = odd ? b1 - 1 : b1;  // samples [b0, pairsEnd) two at a time
    F64x2 sumRho2 = F64x2::splat(0.0), sumA2 = sumRho2;
    for (int i = b0; i < pairsEnd; i += 2) {
      F64x2 a, x1, x2, rho;
      axisCoordinates(frame2, F64x2::load(px + i), F64x2::load(py + i), F64x2::load(pz + i), a, x1, x2, rho);
      a.store(ca + i); x1.store(cx1 + i); x2.store(cx2 + i); rho.store(crho + i);
      sumRho2 += rho;
      sumA2 += a;
    }
    double sumRho = lanes::total(sumRho2), sumA = lanes::total(sumA2);
    if (odd) {
      const int i = b1 - 1;
      axisCoordinates(frame1, px[i], py[i], pz[i], ca[i], cx1[i], cx2[i], crho[i]);
      sumRho += crho[i];
      sumA += ca[i];
    }
    const double r = sumRho / nk, h = sumA / nk;  // Eq. (F9)
    AxisSums<F64x2> lanesSum;
    const F64x2 r2 = F64x2::splat(r), h2 = F64x2::splat(h);
    for (int i = b0; i < pairsEnd; i += 2)
      addAxisSample<kPlaneTerm>(F64x2::load(ca + i), F64x2::load(cx1 + i), F64x2::load(cx2 + i), F64x2::load(crho + i),
                                r2, h2, lanesSum);
    AxisSums<double> last;
    if (odd) addAxisSample<kPlaneTerm>(ca[b1 - 1], cx1[b1 - 1], cx2[b1 - 1], crho[b1 - 1], r, h, last);
    auto sum = [](F64x2 pair, double one) { return lanes::total(pair) + one; };
#define JF_SUM(x) const double x = sum(lanesSum.x, last.x)
    JF_SUM(sq1); JF_SUM(sq2); JF_SUM(saq1); JF_SUM(saq2);
    JF_SUM(s11); JF_SUM(s12); JF_SUM(s22); JF_SUM(sa11); JF_SUM(sa12); JF_SUM(sa22);
    JF_SUM(saa11); JF_SUM(saa12); JF_SUM(saa22);
    JF_SUM(n0_11); JF_SUM(n0_12); JF_SUM(n0_22); JF_SUM(n1_11); JF_SUM(n1_12); JF_SUM(n1_22);
    JF_SUM(n2_11); JF_SUM(n2_12); JF_SUM(n2_22); JF_SUM(p11); JF_SUM(p12); JF_SUM(p22);
    JF_SUM(sx1); JF_SUM(sx2); JF_SUM(sxx11); JF_SUM(sxx12); JF_SUM(sxx22); JF_SUM(sea2);
    JF_SUM(cost); JF_SUM(g0); JF_SUM(g1); JF_SUM(g2); JF_SUM(g3);
#undef JF_SUM
    // J^T J of the projected residuals: sum j j^T - (sum j)(sum j)^T / n_k.
    const Eigen::Vector4d sj(saq1, saq2, sq1, sq2);
    Eigen::Matrix4d Hk;
    Hk << saa11, saa12, sa11, sa12,
          saa12, saa22, sa12, sa22,
          sa11,  sa12,  s11,  s12,
          sa12,  sa22,  s12,  s22;
    Hk.noalias() -= sj * sj.transpose() / nk;
    // Second-order part, Eq. (F12)-(F13).
    Eigen::Matrix4d Nk;
    Nk << n2_11 - p11, n2_12 - p12, n1_11, n1_12,
          n2_12 - p12, n2_22 - p22, n1_12, n1_22,
          n1_11,       n1_12,       n0_11, n0_12,
          n1_12,       n1_22,       n0_12, n0_22;
    if (kPlaneTerm) {
      const Eigen::Vector2d sx(sx1, sx2);
      Eigen::Matrix2d Xk;
      Xk << sxx11, sxx12, sxx12, sxx22;
      Hk.topLeftCorner<2, 2>() += Xk - sx * sx.transpose() / nk;
      Nk.topLeftCorner<2, 2>().diagonal().array() -= sea2;  // sum e_a a = sum e_a^2
    }
    H += Hk;
    N += Nk;
    g += Eigen::Vector4d(g0, g1, g2, g3);
    model.cost += cost;
  }
  N += H;
}

/// Eq. (F8) alone (with Eq. F9): the squared distances of the samples to their circles.
double circleCost(const MarkerSamples& s, const Axis& axis) {
  double cost = 0;
  for (int k = 0; k < s.markers(); ++k) {
    const int b0 = s.begin[k], b1 = s.begin[k + 1];
    double sumRho = 0, sumA = 0;
    for (int i = b0; i < b1; ++i) {
      const Eigen::Vector3d v = s.p[i] - axis.p0;
      const double a = axis.n.dot(v);
      sumRho += (v - a * axis.n).norm();
      sumA += a;
    }
    const double r = sumRho / (b1 - b0), h = sumA / (b1 - b0);
    for (int i = b0; i < b1; ++i) {
      const Eigen::Vector3d v = s.p[i] - axis.p0;
      const double a = axis.n.dot(v);
      const double er = (v - a * axis.n).norm() - r, ea = a - h;
      cost += er * er + ea * ea;
    }
  }
  return cost;
}

/// The axis at chart coordinates dx = (alpha1, alpha2, gamma1, gamma2) about `axis`, re-based
/// (same line, point nearest the centroid).
Axis stepAxis(const Axis& axis, const Eigen::Vector3d& u1, const Eigen::Vector3d& u2, const Eigen::Vector4d& dx) {
  Axis next;
  next.n = (axis.n + dx[0] * u1 + dx[1] * u2).normalized();
  next.p0 = axis.p0 + dx[2] * u1 + dx[3] * u2;
  next.p0 -= next.n * next.n.dot(next.p0);
  return next;
}

Result axisResult(Method m, const JointData& data, const std::vector<int>& sel, const MarkerSamples& s,
                  const Axis& axis, double residualRmsMm, int iterations) {
  Result r;
  r.method = m;
  r.isAxis = true;
  r.axisRef.direction = canonicalDirection(axis.n.normalized());
  r.axisRef.point = nearestOnLine(axis.p0 + s.origin, r.axisRef.direction, data.jointRef);
  r.axisMov = axisInMoving(data, sel, r.axisRef);
  r.framesUsed = static_cast<int>(sel.size());
  r.residualRmsMm = residualRmsMm;
  r.iterations = iterations;
  if (!r.axisRef.point.allFinite() || !r.axisRef.direction.allFinite() || !r.axisMov.point.allFinite() ||
      !r.axisMov.direction.allFinite() || !std::isfinite(r.residualRmsMm))
    return failed(m, Status::IllConditioned, std::string(methodName(m)) + " axis fit produced a non-finite axis");
  return r;
}

/// Where one start of the iterative fit ended.
struct LmOutcome {
  Axis axis;
  double cost = 0;
  int iterations = 0;
  bool converged = false;
  double lastDecrease = 0;
};

/// The chart about an axis: the axis and an orthonormal basis of the plane normal to it.
struct AxisChart {
  Axis axis;
  Eigen::Vector3d u1, u2;
};
/// The axis fit as a damped_newton.h problem over the chart coordinates (alpha1, alpha2, gamma1, gamma2).
template <bool kPlaneTerm>
struct AxisProblem {
  using State = AxisChart;
  static constexpr bool kExtrapolateCreep = true;
  const MarkerSamples& s;
  double scale;
  AxisSamples soa;
  void evaluate(const AxisChart& c, AxisModel& model) { evaluateAxis<kPlaneTerm>(s, soa, c.axis, c.u1, c.u2, model); }
  AxisChart step(const AxisChart& c, const Eigen::Vector4d& dx) const {
    AxisChart next;
    next.axis = stepAxis(c.axis, c.u1, c.u2, dx);
    tangentBasis(next.axis.n, next.u1, next.u2);
    return next;
  }
  /// Radians for the direction, relative to the data's RMS radius for the point.
  double relativeStep(const Eigen::Vector4d& dx) const { return dx.head<2>().norm() + dx.tail<2>().norm() / scale; }
};

/// Levenberg-Marquardt on the 4 axis parameters with the per-marker radii (and plane offsets)
/// projected out, from `start`. The model Hessian is the exact one (Eq. F13)
/// when it is positive definite with the damping added, else the Gauss-Newton J^T J: with the
/// residuals the noise leaves on short arcs, Gauss-Newton alone converges only linearly (rate
/// ~0.8 at 5 degrees RoM, 1 mm noise), and would need ~50 steps to meet the default tolerance.
/// Marquardt's scaling uses diag(J^T J). Where the exact Hessian is indefinite the cost surface
/// is saddle-like (the cylinder fit on short arcs lives there) and undamped Gauss-Newton steps
/// creep, each gaining several times what the model promised; such a step is extrapolated by
/// doubling it while the cost keeps falling (every evaluation counts as an iteration). The driver
/// and its tolerances: damped_newton.h.
/// `scale`: RMS distance of the samples from their centroid, for the step tolerance.
template <bool kPlaneTerm>
LmOutcome minimiseAxis(const MarkerSamples& s, const Axis& start, double scale, const EstimateOptions& o) {
  AxisProblem<kPlaneTerm> problem{s, scale, AxisSamples(s)};
  AxisChart chart;
  chart.axis = start;
  tangentBasis(start.n, chart.u1, chart.u2);
  const DampedNewtonOutcome<AxisChart> end = minimiseDampedNewton<4>(problem, chart, o.maxIterations, o.relativeTolerance);
  LmOutcome out;
  out.axis = end.state.axis;
  out.cost = end.cost;
  out.iterations = end.iterations;
  out.converged = end.converged;
  out.lastDecrease = end.lastDecrease;
  return out;
}

/// Two fitted lines differ materially (for the warning that the starts disagreed) beyond these.
constexpr double kStartsDifferDeg = 0.5;
constexpr double kStartsDifferMm = 1.0;
/// Relative cost difference below this: the starts reached the same minimum.
constexpr double kSameCostRelative = 1e-9;

/// The SARA line (a SARA result on the same data and frames) as a start in the samples' centred
/// coordinates; false when SARA has no line.
bool saraStart(const Result& sara, const MarkerSamples& s, Axis& axis) {
  if (!sara.ok()) return false;
  axis.n = sara.axisRef.direction.normalized();
  axis.p0 = sara.axisRef.point - s.origin;
  axis.p0 -= axis.n * axis.n.dot(axis.p0);
  return axis.p0.allFinite() && axis.n.allFinite();
}

/// The iterative fit from the starts o.fitStart asks for (the algebraic fit, Eq. F5-F6, and the
/// SARA line, which needs only the poses): the same objective minimised from each, the lowest
/// cost kept (ties: the first start). The cost surface of both fits has several stationary
/// points on short arcs (Ehrig et al. 2007 scenario B, independent noise, seed 1: from the algebraic
/// start the geometric fit ends at one of higher cost, far from the axis, in 63 of 200 trials at
/// 5 degrees and 22 at 10; the cylinder fit in 12 and 111), so one start is not enough.
/// Every start's end is recorded in Result::fitStarts; a warning says when the kept line differs
/// materially from another start's.
/// `sara`, when given, is SARA on the same data and frames (the caller's; else it is solved here
/// if o.fitStart asks for it).
template <bool kPlaneTerm>
Result iterativeAxisFit(Method m, const JointData& data, const std::vector<int>& sel, const EstimateOptions& o,
                        const MarkerSamples& s, const Axis& algebraic, const Result* sara) {
  const double scale = rmsRadius(s);  // for the step tolerance

  struct Start { const char* from; Axis axis; };
  std::vector<Start> starts;
  Axis fromSara;
  const bool haveSara = o.fitStart != FitStart::Algebraic &&
                        saraStart(sara ? *sara : jointfit::sara(data, sel, o), s, fromSara);
  if (o.fitStart != FitStart::Sara || !haveSara) starts.push_back({"algebraic", algebraic});
  if (haveSara) starts.push_back({"sara", fromSara});
  std::vector<LmOutcome> ends;
  std::size_t best = 0;
  for (std::size_t k = 0; k < starts.size(); ++k) {
    ends.push_back(minimiseAxis<kPlaneTerm>(s, starts[k].axis, scale, o));
    if (ends[k].cost < ends[best].cost) best = k;
  }
  const LmOutcome& kept = ends[best];
  const double rms = std::sqrt(kept.cost / s.count());
  Result r = axisResult(m, data, sel, s, kept.axis, rms, kept.iterations);
  for (std::size_t k = 0; k < starts.size(); ++k)
    r.fitStarts.push_back({starts[k].from, ends[k].cost, ends[k].iterations, ends[k].converged, k == best});
  if (!r.ok()) return r;
  for (std::size_t k = 0; k < starts.size(); ++k) {
    if (k == best || ends[k].cost - kept.cost <= kSameCostRelative * kept.cost) continue;
    const Eigen::Vector3d nk = ends[k].axis.n.normalized(), nb = kept.axis.n.normalized();
    const Eigen::Vector3d joint = data.jointRef - s.origin;
    const double dist = (nearestOnLine(ends[k].axis.p0, nk, joint) - nearestOnLine(kept.axis.p0, nb, joint)).norm();
    if (lineAngleDeg(nk, nb) > kStartsDifferDeg || dist > kStartsDifferMm)
      r.warnings.push_back("the fit reached different minima from the " + std::string(starts[best].from) + " and the " +
                           starts[k].from + " starts (cost " + formatNumber("%.3g", kept.cost) + " vs " + formatNumber("%.3g", ends[k].cost) +
                           " mm^2, lines " + formatNumber("%.3g", lineAngleDeg(nk, nb)) + " deg and " + formatNumber("%.3g", dist) +
                           " mm apart at the joint); the lower one is kept");
  }
  if (!kept.converged) {
    r.status = Status::NotConverged;
    r.message = std::string(methodName(m)) + " axis fit did not converge in " + std::to_string(kept.iterations) +
                " iterations (last relative cost decrease " + formatNumber("%.3g", kept.lastDecrease) +
                "); the axis given is the last iterate";
  }
  return r;
}

template <bool kPlaneTerm>
Result iterativeAxisFit(Method m, const JointData& data, const std::vector<int>& sel, const EstimateOptions& o) {
  MarkerSamples s;
  Result fail;
  if (!gatherSamples(data, sel, m, "a fit", s, fail)) return fail;
  Axis algebraic;
  if (!algebraicAxis(s, m, algebraic, fail)) return fail;
  return iterativeAxisFit<kPlaneTerm>(m, data, sel, o, s, algebraic, nullptr);
}

Result algebraicResult(const JointData& data, const std::vector<int>& sel, const MarkerSamples& s, const Axis& axis) {
  return axisResult(Method::AlgebraicAxis, data, sel, s, axis, std::sqrt(circleCost(s, axis) / s.count()), 0);
}

}  // namespace

std::array<Result, 3> axisFits(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o,
                               const Result* sara) {
  MarkerSamples s;
  Result fail;
  Axis algebraic;
  // Degenerate samples: each method's own failure, in its own words.
  if (!gatherSamples(data, sel, Method::AlgebraicAxis, "a fit", s, fail) ||
      !algebraicAxis(s, Method::AlgebraicAxis, algebraic, fail))
    return {algebraicAxisFit(data, sel, o), geometricAxisFit(data, sel, o), cylinderAxisFit(data, sel, o)};
  const Result saraHere = sara || o.fitStart == FitStart::Algebraic ? Result() : jointfit::sara(data, sel, o);
  const Result* start = sara ? sara : &saraHere;
  return {algebraicResult(data, sel, s, algebraic),
          iterativeAxisFit<true>(Method::GeometricAxis, data, sel, o, s, algebraic, start),
          iterativeAxisFit<false>(Method::CylinderAxis, data, sel, o, s, algebraic, start)};
}

/// Algebraic axis fit: closed-form axis of the circles traced by the moving markers.
///
/// Gamage & Lasenby (2002), "New least squares solutions for estimating the average centre of
/// rotation and the axis of rotation", J Biomech 35:87-93; Halvorsen et al. (1999), J Biomech
/// 32:1221-1227. Minimises the algebraic sphere cost of Eq. (F4)'s derivation; the axis is the
/// near-null eigenvector of A (Eq. F5), the point the pseudo-inverse solution of A c = b in the
/// plane normal to it (Eq. F6), reported as the axis point nearest data.jointRef.
/// Each marker's scatter is normalised by its own sample count (C_k / n_k, as in the paper's
/// per-marker averages), so every marker weighs the same whatever its number of gaps, and the
/// direction comes from the same matrix A that gives the point.
/// residualRmsMm: RMS distance of the samples to their own circles about the fitted axis
/// (Eq. F8 with F9). Limitations: biased by noise (the noise adds sigma^2 to every eigenvalue of
/// sum_k C_k/n_k), so on short arcs the direction is poorly defined; markers with fewer than 3
/// visible samples are ignored.
Result algebraicAxisFit(const JointData& data, const std::vector<int>& sel, const EstimateOptions&) {
  const Method m = Method::AlgebraicAxis;
  MarkerSamples s;
  Result fail;
  if (!gatherSamples(data, sel, m, "a fit", s, fail)) return fail;
  Axis axis;
  if (!algebraicAxis(s, m, axis, fail)) return fail;
  return algebraicResult(data, sel, s, axis);
}

/// Geometric axis fit: the axis minimising the geometric distances of all samples to their circles.
///
/// Shakarji (1998), "Least-squares fitting algorithms of the NIST algorithm testing system",
/// J Res NIST 103:633-641 (circle/cylinder fits), applied to coaxial circles: minimises Eq. (F8),
/// the sum of squared distances of every marker sample to its own circle (common axis, one radius
/// r_k and one plane offset h_k per marker). r_k, h_k are projected out (Eq. F9), and
/// Levenberg-Marquardt runs over the 4 axis parameters with the analytic Jacobian and Hessian
/// (Eq. F11-F13), re-basing the local parametrisation after each accepted step; starts: the
/// algebraic fit and the SARA line, the lower cost kept (o.fitStart; see iterativeAxisFit). Converged when an accepted step lowers the cost by less than
/// o.relativeTolerance (relative), when a step for which the quadratic model promises less than
/// that fails to lower the cost (the round-off floor), or when the step is below 1e-12
/// (relative). Otherwise Status::NotConverged, with the last iterate. Typical (200 frames x 4
/// markers, 1 mm noise): 3 steps at 90 degrees RoM, 7 at 10 degrees, 9 at 5 degrees.
/// residualRmsMm: RMS geometric distance sqrt(f_geo / samples); iterations: LM steps tried.
/// Limitations: a local method (it finds the lowest of the minima its starts lead to); a single
/// marker on the axis contributes no radial information.
Result geometricAxisFit(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o) {
  return iterativeAxisFit<true>(Method::GeometricAxis, data, sel, o);
}

/// Cylinder axis fit: the common axis of coaxial cylinders through the moving markers' samples.
///
/// Minimises Eq. (F10), the squared radial residuals only (no plane term), by the same projected
/// Levenberg-Marquardt as the geometric fit, from the same starts. Without the plane
/// term a short arc barely constrains the direction: Ehrig et al. (2007, §3) find this fit far
/// less accurate than the others. Below ~30 degrees RoM (1 mm noise) its lowest minimum often lies
/// far from the true axis, nearly perpendicular to it, reached through a flat saddle-like valley
/// (25-35 steps on average; about 0.1-0.5 % of fits end NotConverged at the default 200
/// iterations): on the paper's grid (seed 1, N = 1000) that is scenario A and collective noise
/// (tens of metres RMS), while in scenario B with independent noise the SARA start reaches the
/// minimum near the axis (2.4 cm RMS at 5 degrees; from the algebraic start alone 8e7 cm).
/// residualRmsMm: RMS radial residual sqrt(f_cyl / samples).
Result cylinderAxisFit(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o) {
  return iterativeAxisFit<false>(Method::CylinderAxis, data, sel, o);
}

}  // namespace jointfit
