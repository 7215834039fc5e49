// Sphere fits for a ball joint's centre (docs/methods.md §3): algebraic, bias-compensated algebraic and
// geometric.
//
// All three work on the moving segment's markers expressed in the reference segment's frame
// (JointData::movingInRef). For a perfect ball joint each moving marker k lies on a sphere of
// radius r_k about a common centre c, fixed in the reference frame.
//
// Equations referred to by `// Eq. (Sn)` below (our numbering; the source papers number theirs
// differently). p_ik is sample i of marker k (n_k visible samples), m_k their mean, and
//   C_k = sum_i (p_ik - m_k)(p_ik - m_k)^T                                       (S1)
//   B_k = sum_i (p_ik - m_k) |p_ik|^2                                            (S2)
//   A   = 2 sum_k C_k / n_k,      b = sum_k B_k / n_k                            (S3)
// Algebraic fit (Gamage & Lasenby 2002; Halvorsen et al. 1999): minimising
//   sum_k (1/n_k) sum_i (|p_ik - c|^2 - r_k^2)^2 over c and r_k^2
// gives r_k^2 = mean_i |p_ik - c|^2 and the normal equations   A c = b           (S4)
// Noise bias (Halvorsen 2003): with p = x + e, e ~ N(0, sigma^2 I) independent per sample,
//   E[C_k] = S_k + (n_k - 1) sigma^2 I                                           (S5)
//   E[B_k] = Bx_k + 2 sigma^2 (n_k - 1) xbar_k                                   (S6)
// where S_k, Bx_k, xbar_k are the noise-free scatter, (S2) and mean. (S6): expanding
// |p|^2 = |x|^2 + 2 x.e + |e|^2, the only term with a non-zero mean is
// sum_i (e_i - ebar) 2 e_i^T x_i, and E[(e_i - ebar) e_i^T] = sigma^2 (1 - 1/n_k) I; the |e|^2 and
// third-moment terms vanish because sum_i (x_i - xbar) = 0 and Gaussian odd moments are zero.
// Since the noise-free data satisfy 2 S_k c = Bx_k exactly, the compensated system
//   2 sum_k [C_k - (n_k - 1) sigma^2 I] / n_k c = sum_k [B_k - 2 sigma^2 (n_k - 1) m_k] / n_k   (S7)
// has the true centre as the solution of its expectation (m_k is an unbiased estimate of
// xbar_k). sigma^2 is estimated from the radial residuals of the current centre,
//   sigma^2 = sum_k sum_i (|p_ik - c| - r_k)^2 / (N - K - 3),  r_k = mean_i |p_ik - c|   (S8)
// (N samples, K markers, 3 centre coordinates), iterating (S7)-(S8) from sigma^2 = 0.
// Geometric fit: minimise  f(c) = sum_k sum_i (|p_ik - c| - r_k)^2  with r_k = mean_i |p_ik - c|
// projected out                                                                   (S9)
// (S10)-(S11), its derivatives, are derived at evaluateSphere().
//
// Units: millimetres.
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
#include "util/format.h"

namespace jointfit {
namespace {

/// Mean per-marker scatter (largest eigenvalue of sum_k C_k/n_k divided by the number of
/// markers) below this: the markers did not move relative to the reference, NoRotation.
constexpr double kNoMotionVarianceMm2 = 0.5 * 0.5;
/// Smallest / largest eigenvalue of A below this: the centre is not defined in one direction
/// (hinge-like motion, or a translation), IllConditioned.
constexpr double kMinEigenRatio = 1e-6;
/// Bias compensation: iterations of (S7)-(S8), and the stop when sigma^2 changes less than this
/// (relative).
constexpr int kBiasIterations = 10;
constexpr double kBiasSigmaTolerance = 1e-6;
/// Bias compensation: sigma^2 is clamped so that the compensated matrix keeps at least this
/// fraction of A's smallest eigenvalue (stays positive definite).
constexpr double kBiasKeepFraction = 0.5;
// The LM driver of the geometric fit and its tolerances: damped_newton.h.
/// A sample this close to the centre has no defined radial direction; derivatives set to zero.
constexpr double kTinyRadiusMm = 1e-9;

/// The algebraic system and the bias-compensation terms, in centred coordinates.
struct SphereSystem {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();   ///< 2 sum_k C_k / n_k            Eq. (S3)
  Eigen::Vector3d b = Eigen::Vector3d::Zero();   ///< sum_k B_k / n_k              Eq. (S3)
  double w = 0;                                  ///< sum_k (n_k - 1) / n_k
  Eigen::Vector3d wm = Eigen::Vector3d::Zero();  ///< sum_k (n_k - 1) / n_k m_k
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  ///< of A, ascending
};

SphereSystem sphereSystem(const MarkerSamples& s) {
  const MarkerScatter sc = markerScatter(s);  // Eq. (S1)-(S2)
  SphereSystem sys;
  sys.A = 2.0 * sc.C;  // Eq. (S3)
  sys.b = sc.B;
  sys.w = sc.w;
  sys.wm = sc.wm;
  return sys;
}

/// Checks the motion and the conditioning of A; on degenerate input returns false, sets `fail`.
bool checkSystem(const MarkerSamples& s, Method m, SphereSystem& sys, Result& fail) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(sys.A, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success || !es.eigenvalues().allFinite()) {
    fail = failed(m, Status::IllConditioned, "eigen-decomposition of the marker scatter failed");
    return false;
  }
  sys.eigenvalues = es.eigenvalues();
  const double lmax = sys.eigenvalues[2], lmin = sys.eigenvalues[0];
  if (lmax / (2.0 * s.markers()) < kNoMotionVarianceMm2) {
    fail = failed(m, Status::NoRotation, "the moving markers barely move relative to the reference segment "
                                         "(RMS scatter " + formatNumber("%.3g", std::sqrt(lmax / (2.0 * s.markers()))) +
                                         " mm)");
    return false;
  }
  if (!(lmin > kMinEigenRatio * lmax)) {
    fail = failed(m, Status::IllConditioned, "the motion looks like a hinge (or a translation): the markers move "
                                             "on circles, and the centre is not defined along the axis "
                                             "(eigenvalue ratio " + formatNumber("%.3g", lmin / lmax) + ")");
    return false;
  }
  return true;
}

/// Radial residuals about c with r_k projected out (Eq. S8/S9): returns their sum of squares.
double radialCost(const MarkerSamples& s, const Eigen::Vector3d& c) {
  double cost = 0;
  for (int k = 0; k < s.markers(); ++k) {
    const int b0 = s.begin[k], b1 = s.begin[k + 1];
    double sum = 0;
    for (int i = b0; i < b1; ++i) sum += (s.p[i] - c).norm();
    const double r = sum / (b1 - b0);
    for (int i = b0; i < b1; ++i) {
      const double e = (s.p[i] - c).norm() - r;
      cost += e * e;
    }
  }
  return cost;
}

/// The local quadratic model of the projected cost at a centre.
using SphereModel = QuadraticModel<3>;  ///< of Eq. (S9) at a centre

/// Evaluates the projected cost (Eq. S9) at c with its gradient and Hessian. Per sample,
/// f = |p - c|, grad f = -u with u = (p - c)/f, Hess f = (I - u u^T)/f                   (S10)
/// With r_k projected out, the residuals e_i = f_i - mean_k f have the Jacobian J - (per-marker
/// mean of J), and the Hessian of the cost / 2 is exactly J^T J + sum_i e_i Hess(f_i)      (S11)
/// (sum_i e_i = 0 per marker removes the mean Hessian). Two passes per marker: the means, then
/// exact centred residuals; the distances of the first pass are kept in `distScratch`.
void evaluateSphere(const MarkerSamples& s, const Eigen::Vector3d& c, SphereModel& model,
                    std::vector<double>& distScratch) {
  model = SphereModel();
  distScratch.resize(s.p.size());
  double* dist = distScratch.data();
  for (int k = 0; k < s.markers(); ++k) {
    const int b0 = s.begin[k], b1 = s.begin[k + 1];
    const double nk = b1 - b0;
    double sum = 0;
    for (int i = b0; i < b1; ++i) sum += (dist[i] = (s.p[i] - c).norm());
    const double r = sum / nk;
    // Scalar accumulators (symmetric 3x3 as 6 entries): this is the hot loop.
    double uu[6] = {0, 0, 0, 0, 0, 0}, euu[6] = {0, 0, 0, 0, 0, 0};
    double su0 = 0, su1 = 0, su2 = 0, g0 = 0, g1 = 0, g2 = 0, cost = 0, sumEoverF = 0;
    for (int i = b0; i < b1; ++i) {
      const double f = dist[i];
      const double e = f - r;  // Eq. (S9)
      cost += e * e;
      if (f <= kTinyRadiusMm) continue;
      const double inv = 1.0 / f;
      const Eigen::Vector3d v = s.p[i] - c;
      const double u0 = v[0] * inv, u1 = v[1] * inv, u2 = v[2] * inv;
      const double p00 = u0 * u0, p01 = u0 * u1, p02 = u0 * u2, p11 = u1 * u1, p12 = u1 * u2, p22 = u2 * u2;
      uu[0] += p00; uu[1] += p01; uu[2] += p02; uu[3] += p11; uu[4] += p12; uu[5] += p22;
      su0 += u0; su1 += u1; su2 += u2;
      g0 -= u0 * e; g1 -= u1 * e; g2 -= u2 * e;  // Eq. (S10): J^T e
      const double w = e * inv;                  // Eq. (S10)-(S11): sum e/f (I - u u^T)
      sumEoverF += w;
      euu[0] += w * p00; euu[1] += w * p01; euu[2] += w * p02; euu[3] += w * p11; euu[4] += w * p12; euu[5] += w * p22;
    }
    const Eigen::Vector3d sumU(su0, su1, su2);
    Eigen::Matrix3d UU, EUU;
    UU << uu[0], uu[1], uu[2], uu[1], uu[3], uu[4], uu[2], uu[4], uu[5];
    EUU << euu[0], euu[1], euu[2], euu[1], euu[3], euu[4], euu[2], euu[4], euu[5];
    model.gaussNewton += UU - sumU * sumU.transpose() / nk;
    model.newton += sumEoverF * Eigen::Matrix3d::Identity() - EUU;
    model.g += Eigen::Vector3d(g0, g1, g2);
    model.cost += cost;
  }
  model.newton += model.gaussNewton;
}

Result centreResult(Method m, const JointData& data, const std::vector<int>& sel, const MarkerSamples& s,
                    const Eigen::Vector3d& c, double cost, int iterations) {
  Result r;
  r.method = m;
  r.isAxis = false;
  r.centreRef = c + s.origin;
  r.centreMov = pointInMoving(data, sel, r.centreRef);
  r.framesUsed = static_cast<int>(sel.size());
  r.residualRmsMm = std::sqrt(cost / s.count());
  r.iterations = iterations;
  if (!r.centreRef.allFinite() || !r.centreMov.allFinite() || !std::isfinite(r.residualRmsMm))
    return failed(m, Status::IllConditioned, std::string(methodName(m)) + " produced a non-finite centre");
  return r;
}

}  // namespace

/// Algebraic sphere fit: closed-form common centre of the spheres the moving markers lie on.
///
/// Gamage & Lasenby (2002), J Biomech 35:87-93; Halvorsen et al. (1999), J Biomech 32:1221-1227.
/// Minimises sum_k (1/n_k) sum_i (|p_ik - c|^2 - r_k^2)^2 and solves the normal equations
/// A c = b at full rank (Eq. S4). Each marker's scatter is normalised by its sample count.
/// residualRmsMm: RMS radial residual |p - c| - r_k (r_k = mean distance).
/// Limitations: biased by noise (Eq. S5-S6), most on small ranges of motion; for hinge-like
/// motion A is singular along the axis and the result is Status::IllConditioned.
Result sphereFitAlgebraic(const JointData& data, const std::vector<int>& sel, const EstimateOptions&) {
  const Method m = Method::SphereAlgebraic;
  MarkerSamples s;
  Result fail;
  if (!gatherSamples(data, sel, m, "a sphere fit", s, fail)) return fail;
  SphereSystem sys = sphereSystem(s);
  if (!checkSystem(s, m, sys, fail)) return fail;
  const Eigen::Vector3d c = sys.A.ldlt().solve(sys.b);  // Eq. (S4)
  return centreResult(m, data, sel, s, c, radialCost(s, c), 0);
}

/// Bias-compensated algebraic sphere fit.
///
/// Halvorsen (2003), "Bias compensated least squares estimate of the center of rotation",
/// J Biomech 36:999-1008. Removes the noise terms of Eq. (S5)-(S6) from the algebraic system and
/// solves Eq. (S7), estimating the isotropic noise variance sigma^2 from the radial residuals of
/// the current centre (Eq. S8); starts from sigma^2 = 0 (the algebraic fit) and iterates up to
/// 10 times (stops when sigma^2 changes by less than 1e-6 relative). sigma^2 is clamped so that
/// the compensated matrix keeps half of A's smallest eigenvalue (a warning says so when it bites).
/// residualRmsMm: RMS radial residual; iterations: compensation passes.
/// Limitations: assumes isotropic, independent noise of equal variance for every marker; it
/// removes the bias in expectation, and the estimate's variance grows as the RoM shrinks.
Result sphereFitBiasCompensated(const JointData& data, const std::vector<int>& sel, const EstimateOptions&) {
  const Method m = Method::SphereBiasCompensated;
  MarkerSamples s;
  Result fail;
  if (!gatherSamples(data, sel, m, "a sphere fit", s, fail)) return fail;
  SphereSystem sys = sphereSystem(s);
  if (!checkSystem(s, m, sys, fail)) return fail;
  const int dof = s.count() - s.markers() - 3;
  const double sigma2Max = (1.0 - kBiasKeepFraction) * sys.eigenvalues[0] / (2.0 * sys.w);
  double sigma2 = 0;
  bool clamped = false;
  Eigen::Vector3d c = sys.A.ldlt().solve(sys.b);  // sigma^2 = 0: Eq. (S4)
  double cost = radialCost(s, c);
  int it = 0;
  for (; it < kBiasIterations; ++it) {
    double next = cost / (dof > 0 ? dof : s.count());  // Eq. (S8)
    clamped = next > sigma2Max;
    if (clamped) next = sigma2Max;
    const bool done = std::abs(next - sigma2) <= kBiasSigmaTolerance * next;
    sigma2 = next;
    const Eigen::Matrix3d Ac = sys.A - 2.0 * sigma2 * sys.w * Eigen::Matrix3d::Identity();  // Eq. (S7) left
    const Eigen::Vector3d bc = sys.b - 2.0 * sigma2 * sys.wm;                                // Eq. (S7) right
    c = Ac.ldlt().solve(bc);
    cost = radialCost(s, c);
    if (done) { ++it; break; }
  }
  Result r = centreResult(m, data, sel, s, c, cost, it);
  if (r.ok() && clamped)
    r.warnings.push_back("bias compensation: the noise variance estimate was clamped to " +
                         formatNumber("%.3g", sigma2) + " mm^2 to keep the system positive definite");
  return r;
}

/// The geometric sphere fit as a damped_newton.h problem over the centre.
struct SphereProblem {
  using State = Eigen::Vector3d;
  static constexpr bool kExtrapolateCreep = false;
  const MarkerSamples& s;
  double scale;  ///< RMS distance of the samples from their centroid
  std::vector<double> scratch;
  void evaluate(const Eigen::Vector3d& c, SphereModel& model) { evaluateSphere(s, c, model, scratch); }
  Eigen::Vector3d step(const Eigen::Vector3d& c, const Eigen::Vector3d& dc) const { return c + dc; }
  double relativeStep(const Eigen::Vector3d& dc) const { return dc.norm() / scale; }
};

/// Geometric sphere fit: the centre minimising the radial distances to one sphere per marker.
///
/// Minimises Eq. (S9), sum_k sum_i (|p_ik - c| - r_k)^2, with the radii projected out
/// (r_k = mean_i |p_ik - c|), by Levenberg-Marquardt over c with the analytic Jacobian and
/// Hessian (Eq. S10-S11; Gauss-Newton where that Hessian is indefinite), started from the
/// algebraic fit (same papers; geometric least squares as in Shakarji 1998). Converged when an
/// accepted step lowers the cost by less than o.relativeTolerance (relative), when a step for
/// which the quadratic model promises less than that fails to lower the cost (the round-off
/// floor), or when the step is below 1e-12 relative to the data's size; otherwise
/// Status::NotConverged with the last iterate. residualRmsMm: RMS radial residual;
/// iterations: LM steps tried.
/// Limitations: a local method; hinge-like motion is rejected by the algebraic start.
Result sphereFitGeometric(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o) {
  const Method m = Method::SphereGeometric;
  MarkerSamples s;
  Result fail;
  if (!gatherSamples(data, sel, m, "a sphere fit", s, fail)) return fail;
  SphereSystem sys = sphereSystem(s);
  if (!checkSystem(s, m, sys, fail)) return fail;
  Eigen::Vector3d c = sys.A.ldlt().solve(sys.b);  // start: Eq. (S4)

  SphereProblem problem{s, rmsRadius(s), {}};
  const DampedNewtonOutcome<Eigen::Vector3d> end = minimiseDampedNewton<3>(problem, c, o.maxIterations, o.relativeTolerance);
  c = end.state;
  const double cost = end.cost, lastDecrease = end.lastDecrease;
  const int it = end.iterations;
  const bool converged = end.converged;
  Result r = centreResult(m, data, sel, s, c, cost, it);
  if (r.ok() && !converged) {
    r.status = Status::NotConverged;
    r.message = "geometric sphere fit did not converge in " + std::to_string(it) +
                " iterations (last relative cost decrease " + formatNumber("%.3g", lastDecrease) +
                "); the centre given is the last iterate";
  }
  return r;
}

}  // namespace jointfit
