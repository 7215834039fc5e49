// Fitting techniques for a hinge axis (METHODS §3): algebraic, geometric and cylinder axis fits.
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
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "estimators/damped_newton.h"
#include "estimators/estimators.h"
#include "estimators/geometry.h"
#include "estimators/marker_samples.h"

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

/// A number for a message: three significant digits.
std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}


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
                                         "(RMS scatter " + num(std::sqrt(l[2] / s.markers())) + " mm)");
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
/// sample's coordinates a, x1, x2 and rho for the second). Scalar accumulators: this is the hot
/// loop of the reproduction program.
template <bool kPlaneTerm>
void evaluateAxis(const MarkerSamples& s, const Axis& axis, const Eigen::Vector3d& u1, const Eigen::Vector3d& u2,
                  AxisModel& model, std::vector<double>& scratch) {
  scratch.resize(4 * s.p.size());  // allocates on the first call only
  double* coords = scratch.data();  // per sample: a, x1, x2, rho
  model = AxisModel();
  Eigen::Matrix4d& H = model.gaussNewton;
  Eigen::Matrix4d& N = model.newton;  // holds the second-order part until the end
  Eigen::Vector4d& g = model.g;
  const Eigen::Vector3d& n = axis.n;
  for (int k = 0; k < s.markers(); ++k) {
    const int b0 = s.begin[k], b1 = s.begin[k + 1];
    const double nk = b1 - b0;
    double sumRho = 0, sumA = 0;
    for (int i = b0; i < b1; ++i) {
      const Eigen::Vector3d v = s.p[i] - axis.p0;
      double* c = coords + 4 * i;
      c[0] = n.dot(v);  // Eq. (F7)
      c[1] = u1.dot(v);
      c[2] = u2.dot(v);
      c[3] = std::sqrt(c[1] * c[1] + c[2] * c[2]);
      sumRho += c[3];
      sumA += c[0];
    }
    const double r = sumRho / nk, h = sumA / nk;  // Eq. (F9)
    // Radial residual: jr = (a q1, a q2, q1, q2) with q = -xi.
    double sq1 = 0, sq2 = 0, saq1 = 0, saq2 = 0;                       // sum jr
    double s11 = 0, s12 = 0, s22 = 0, sa11 = 0, sa12 = 0, sa22 = 0;     // sum q q^T a^m
    double saa11 = 0, saa12 = 0, saa22 = 0;
    double n0_11 = 0, n0_12 = 0, n0_22 = 0, n1_11 = 0, n1_12 = 0, n1_22 = 0;  // sum e/rho a^m eta eta^T
    double n2_11 = 0, n2_12 = 0, n2_22 = 0, p11 = 0, p12 = 0, p22 = 0;        // ..., sum e rho xi xi^T
    // Axial residual: ja = (x1, x2, 0, 0).
    double sx1 = 0, sx2 = 0, sxx11 = 0, sxx12 = 0, sxx22 = 0, sea2 = 0;
    double cost = 0, g0 = 0, g1 = 0, g2 = 0, g3 = 0;  // locals: the compiler keeps them in registers
    for (int i = b0; i < b1; ++i) {
      const double* c = coords + 4 * i;
      const double a = c[0], x1 = c[1], x2 = c[2], rho = c[3];
      const double e = rho - r;  // Eq. (F8)/(F10): radial residual
      cost += e * e;
      if (rho > kTinyRadiusMm) {
        const double inv = 1.0 / rho;
        const double q1 = -x1 * inv, q2 = -x2 * inv;
        const double q11 = q1 * q1, q12 = q1 * q2, q22 = q2 * q2;
        sq1 += q1; sq2 += q2; saq1 += a * q1; saq2 += a * q2;
        s11 += q11; s12 += q12; s22 += q22;
        sa11 += a * q11; sa12 += a * q12; sa22 += a * q22;
        saa11 += a * a * q11; saa12 += a * a * q12; saa22 += a * a * q22;
        g0 += e * a * q1; g1 += e * a * q2; g2 += e * q1; g3 += e * q2;  // Eq. (F11)
        // Eq. (F12), eta eta^T = (q22, -q12, q11).
        const double w0 = e * inv, w1 = w0 * a, w2 = w1 * a, wp = e * rho;
        n0_11 += w0 * q22; n0_12 -= w0 * q12; n0_22 += w0 * q11;
        n1_11 += w1 * q22; n1_12 -= w1 * q12; n1_22 += w1 * q11;
        n2_11 += w2 * q22; n2_12 -= w2 * q12; n2_22 += w2 * q11;
        p11 += wp * q11; p12 += wp * q12; p22 += wp * q22;
      }
      if (kPlaneTerm) {
        const double ea = a - h;  // Eq. (F8): axial residual
        cost += ea * ea;
        sx1 += x1; sx2 += x2;
        sxx11 += x1 * x1; sxx12 += x1 * x2; sxx22 += x2 * x2;
        g0 += ea * x1; g1 += ea * x2;  // Eq. (F11)
        sea2 += ea * ea;
      }
    }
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
  std::vector<double> scratch;
  void evaluate(const AxisChart& c, AxisModel& model) { evaluateAxis<kPlaneTerm>(s, c.axis, c.u1, c.u2, model, scratch); }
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
  AxisProblem<kPlaneTerm> problem{s, scale, {}};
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

/// The SARA line as a start in the samples' centred coordinates; false when SARA has no line.
bool saraStart(const JointData& data, const std::vector<int>& sel, const MarkerSamples& s, const EstimateOptions& o,
               Axis& axis) {
  EstimateOptions plain = o;
  plain.bootstrap = 0;
  const Result r = sara(data, sel, plain);
  if (!r.ok()) return false;
  axis.n = r.axisRef.direction.normalized();
  axis.p0 = r.axisRef.point - s.origin;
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
template <bool kPlaneTerm>
Result iterativeAxisFit(Method m, const JointData& data, const std::vector<int>& sel, const EstimateOptions& o) {
  MarkerSamples s;
  Result fail;
  if (!gatherSamples(data, sel, m, "a fit", s, fail)) return fail;
  Axis algebraic;
  if (!algebraicAxis(s, m, algebraic, fail)) return fail;

  const double scale = rmsRadius(s);  // for the step tolerance

  struct Start { const char* from; Axis axis; };
  std::vector<Start> starts;
  Axis fromSara;
  const bool haveSara = o.fitStart != FitStart::Algebraic && saraStart(data, sel, s, o, fromSara);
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
                           starts[k].from + " starts (cost " + num(kept.cost) + " vs " + num(ends[k].cost) +
                           " mm^2, lines " + num(lineAngleDeg(nk, nb)) + " deg and " + num(dist) +
                           " mm apart at the joint); the lower one is kept");
  }
  if (!kept.converged) {
    r.status = Status::NotConverged;
    r.message = std::string(methodName(m)) + " axis fit did not converge in " + std::to_string(kept.iterations) +
                " iterations (last relative cost decrease " + num(kept.lastDecrease) +
                "); the axis given is the last iterate";
  }
  return r;
}

}  // namespace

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
  return axisResult(m, data, sel, s, axis, std::sqrt(circleCost(s, axis) / s.count()), 0);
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
