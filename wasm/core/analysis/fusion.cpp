#include "analysis/fusion.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "analysis/prior.h"
#include "analysis/virtual_markers.h"
#include "estimators/geometry.h"
#include "util/rng.h"
#include "util/statistics.h"

namespace jointfit {

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr int kErrorSamples = 4000;
constexpr std::uint64_t kFusionSeed = 0x667573ULL;  ///< "fus"

/// A square root L of a covariance (L L^T = C), through its eigen-decomposition (C may be singular).
template <int N>
Eigen::Matrix<double, N, N> covarianceRoot(const Eigen::Matrix<double, N, N>& C) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> es(0.5 * (C + C.transpose()));
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

/// The inverse of a covariance, with a floor on its eigenvalues (relative to the largest) so that
/// a nearly singular one (a functional centre that the simulation pinned down in one direction)
/// does not dominate by round-off.
template <int N>
Eigen::Matrix<double, N, N> information(const Eigen::Matrix<double, N, N>& C) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> es(0.5 * (C + C.transpose()));
  const double top = std::max(es.eigenvalues().maxCoeff(), 1e-300);
  const Eigen::Matrix<double, N, 1> l = es.eigenvalues().cwiseMax(1e-12 * top);
  return es.eigenvectors() * l.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
}

/// The scale s >= 1 of the functional covariance that a disagreement of the two parts calls for
/// (docs/fusion.md, "When the two disagree"). The anatomical spread is the literature's; the
/// functional one is the simulated trials' second moment, and those trials cannot see what the
/// trial does not show: skin artefact locked to the joint angle moves the functional estimate
/// itself (a thigh translation in step with flexion is a shifted axis), and at a small RoM the
/// functional error's heavy tail is understated in some trials. So when the difference delta is
/// beyond the 90 % level of its chi-square (N degrees of freedom, kChiSquare90), the functional
/// covariance is widened until delta^T (s Cf + Ca)^-1 delta = N (the chi-square's mean: no longer
/// surprising), by bisection on log s, at most kMaxFunctionalScale. The agreement test and its
/// warning keep s = 1. The price: a wrong landmark pulls the fused answer toward it (the warning
/// says to check the landmarks). Chosen on three simulation families (tests/native/fusion_test.cpp
/// drift and angle-locked, analysis/fusion_study.h): without it the angle-locked knee at 45 deg
/// gave a fused median of 1.45x the epicondyle line's with 68 % coverage and the virtual knee at
/// 5 deg 1.5x; with it 1.05x (98 %) and 1.04x; the drift hip at +-32 deg went from 5.2 to 5.9 mm
/// (SCoRE 7.8).
constexpr double kMaxFunctionalScale = 100.0;
constexpr double kChiSquare90[5] = {0, 2.706, 4.605, 6.251, 7.779};  ///< 90 % level by degrees of freedom
template <int N>
double functionalScale(const Eigen::Matrix<double, N, 1>& delta, const Eigen::Matrix<double, N, N>& Cf,
                       const Eigen::Matrix<double, N, N>& Ca) {
  using M = Eigen::Matrix<double, N, N>;
  auto chi2 = [&](double s) { return delta.dot(information<N>(M(s * Cf + Ca)) * delta); };
  if (!(chi2(1.0) > kChiSquare90[N])) return 1.0;
  const double goal = N;
  if (chi2(kMaxFunctionalScale) >= goal) return kMaxFunctionalScale;
  double lo = 0.0, hi = std::log(kMaxFunctionalScale);
  for (int k = 0; k < 50; ++k) {
    const double mid = 0.5 * (lo + hi);
    (chi2(std::exp(mid)) > goal ? lo : hi) = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

/// Poses per frame of `source` (frame-indexed), for carrying landmarks.
struct Carrier {
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> t;
  std::vector<unsigned char> valid;
};

Carrier carrierOf(const Trial& trial, const SegmentPoses& reference, const JointData& data, const Trial* staticTrial,
                  std::string& source, std::string& message) {
  Carrier c;
  if (staticTrial) {
    source = "static";
    std::vector<int> idx;
    Eigen::Matrix3Xd shape(3, 0);
    for (std::size_t k = 0; k < reference.markers.size(); ++k) {
      const int m = staticTrial->find(trial.labels[static_cast<std::size_t>(reference.markers[k])]);
      if (m < 0) continue;
      idx.push_back(m);
      shape.conservativeResize(3, shape.cols() + 1);
      shape.col(shape.cols() - 1) = reference.shapeLocal.col(static_cast<Eigen::Index>(k));
    }
    if (idx.size() < 3) {
      message = "the static trial has fewer than 3 of the reference segment's markers";
      return c;
    }
    const RigidTrack track = fitShapeTrack(*staticTrial, idx, shape);
    c.R = track.R;
    c.t = track.t;
    c.valid = track.valid;
    return c;
  }
  source = "trial";
  c.R.assign(static_cast<std::size_t>(trial.frames), Eigen::Matrix3d::Identity());
  c.t.assign(static_cast<std::size_t>(trial.frames), Eigen::Vector3d::Zero());
  c.valid.assign(static_cast<std::size_t>(trial.frames), 0);
  for (int i = 0; i < data.size(); ++i) {
    const int f = data.frames[static_cast<std::size_t>(i)];
    c.R[static_cast<std::size_t>(f)] = data.R[static_cast<std::size_t>(i)];
    c.t[static_cast<std::size_t>(f)] = data.t[static_cast<std::size_t>(i)];
    c.valid[static_cast<std::size_t>(f)] = 1;
  }
  return c;
}

/// The nearest rotation to a sum of rotations.
Eigen::Matrix3d meanRotation(const Eigen::Matrix3d& sum) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace

CentrePrior hipPrior(const Trial& trial, const SegmentPoses& reference, const JointData& data, Side side,
                     const Trial* staticTrial) {
  CentrePrior p;
  p.prior = "harrington-2007";
  if (side == Side::Unknown) { p.message = "the side is not known (labels, file name or --side)"; return p; }
  const Trial& src = staticTrial ? *staticTrial : trial;
  const PelvisLandmarks l = findPelvisLandmarks(src);
  if (!l.ok()) { p.message = "no pelvis landmarks (RASI, LASI and RPSI/LPSI or SACR) found by label"; return p; }
  const Carrier c = carrierOf(trial, reference, data, staticTrial, p.source, p.message);
  if (c.valid.empty()) return p;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rot = Eigen::Matrix3d::Zero();
  int n = 0;
  for (int f = 0; f < src.frames && f < static_cast<int>(c.valid.size()); ++f) {
    if (!c.valid[static_cast<std::size_t>(f)]) continue;
    const PelvisFrame pf = pelvisFrameAt(src, l, f);
    if (!pf.ok) continue;
    const Eigen::Matrix3d& R = c.R[static_cast<std::size_t>(f)];
    sum += R.transpose() * (pf.toLab(harringtonHipCentre(pf, side)) - c.t[static_cast<std::size_t>(f)]);
    rot += R.transpose() * pf.R;
    ++n;
  }
  if (n == 0) {
    p.message = "the pelvis landmarks are never visible with the reference segment's pose";
    return p;
  }
  p.centre = sum / n;
  const Eigen::Matrix3d Rp = meanRotation(rot);  // pelvis frame -> reference frame
  const Eigen::Vector3d sd(kHarringtonSdMm[0], kHarringtonSdMm[1], kHarringtonSdMm[2]);
  p.covariance = Rp * sd.cwiseAbs2().asDiagonal() * Rp.transpose();
  p.ok = true;
  return p;
}

AxisPrior kneePrior(const Trial& trial, const SegmentPoses& reference, const JointData& data, Side side,
                    const Trial* staticTrial) {
  AxisPrior p;
  p.prior = "epicondyles";
  if (side == Side::Unknown) { p.message = "the side is not known (labels, file name or --side)"; return p; }
  const Trial& src = staticTrial ? *staticTrial : trial;
  const std::vector<int> lm = proposeLandmarks(src, side);
  if (lm.size() != 2) { p.message = "no lateral/medial epicondyle pair (LFE/MFE, KNE/KNEM, ...) found by label"; return p; }
  const Carrier c = carrierOf(trial, reference, data, staticTrial, p.source, p.message);
  if (c.valid.empty()) return p;
  Eigen::Vector3d sl = Eigen::Vector3d::Zero(), sm = Eigen::Vector3d::Zero();
  int n = 0;
  for (int f = 0; f < src.frames && f < static_cast<int>(c.valid.size()); ++f) {
    if (!c.valid[static_cast<std::size_t>(f)] || !src.visible(f, lm[0]) || !src.visible(f, lm[1])) continue;
    const Eigen::Matrix3d& R = c.R[static_cast<std::size_t>(f)];
    const Eigen::Vector3d& t = c.t[static_cast<std::size_t>(f)];
    sl += R.transpose() * (src.at(f, lm[0]) - t);
    sm += R.transpose() * (src.at(f, lm[1]) - t);
    ++n;
  }
  if (n == 0) { p.message = "the epicondyles are never visible with the reference segment's pose"; return p; }
  p.lateral = sl / n;
  p.medial = sm / n;
  if (!((p.lateral - p.medial).norm() > 10.0)) { p.message = "the epicondyles are less than 10 mm apart"; return p; }
  p.ok = true;
  return p;
}

void axisPriorParameters(const AxisPrior& p, const AxisFrame& f, Eigen::Vector4d& mean, Eigen::Matrix4d& cov) {
  auto params = [&](const Eigen::Matrix<double, 6, 1>& x) {
    const Eigen::Vector3d L = x.head<3>(), M = x.tail<3>();
    return lineParameters(f, Line{0.5 * (L + M), (L - M).normalized()});
  };
  Eigen::Matrix<double, 6, 1> x0;
  x0 << p.lateral, p.medial;
  mean = params(x0);
  Eigen::Matrix<double, 4, 6> J;
  const double h = 1e-3;  // mm
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> a = x0, b = x0;
    a[k] += h;
    b[k] -= h;
    J.col(k) = (params(a) - params(b)) / (2 * h);
  }
  cov = p.landmarkSdMm * p.landmarkSdMm * J * J.transpose();
  cov(0, 0) += p.angleSdRad * p.angleSdRad;
  cov(1, 1) += p.angleSdRad * p.angleSdRad;
}

ErrorQuantiles centreErrorQuantiles(const Eigen::Matrix3d& C) {
  const Eigen::Matrix3d L = covarianceRoot<3>(C);
  Rng rng(kFusionSeed);
  std::vector<double> d(kErrorSamples);
  for (double& v : d) {
    const Eigen::Vector3d z(rng.normal(), rng.normal(), rng.normal());
    v = (L * z).norm();
  }
  return {interpolatedQuantile(d, 0.5), interpolatedQuantile(d, 0.95)};
}

void axisErrorQuantiles(const Eigen::Matrix4d& C, ErrorQuantiles& eq3Mm, ErrorQuantiles& angleDeg) {
  const Eigen::Matrix4d L = covarianceRoot<4>(C);
  Rng rng(kFusionSeed);
  std::vector<double> d(kErrorSamples), a(kErrorSamples);
  for (int k = 0; k < kErrorSamples; ++k) {
    const Eigen::Vector4d z(rng.normal(), rng.normal(), rng.normal(), rng.normal());
    const Eigen::Vector4d e = L * z;
    const double ta = std::tan(e[0]), tb = std::tan(e[1]);
    // Eq. 3 with planes +-10 mm, linearised about the true line (estimators/line_parameters.h).
    d[static_cast<std::size_t>(k)] = std::sqrt(e[2] * e[2] + e[3] * e[3] + 100.0 * (ta * ta + tb * tb));
    a[static_cast<std::size_t>(k)] = std::atan(std::sqrt(ta * ta + tb * tb)) * kRadToDeg;
  }
  eq3Mm = {interpolatedQuantile(d, 0.5), interpolatedQuantile(d, 0.95)};
  angleDeg = {interpolatedQuantile(a, 0.5), interpolatedQuantile(a, 0.95)};
}

CentreFusion fuseCentres(const Eigen::Vector3d& xf, const Eigen::Matrix3d& Cf, const Eigen::Vector3d& xa,
                         const Eigen::Matrix3d& Ca) {
  CentreFusion r;
  const double scale = functionalScale<3>(Eigen::Vector3d(xf - xa), Cf, Ca);
  const Eigen::Matrix3d Wf = information<3>(Eigen::Matrix3d(scale * Cf)), Wa = information<3>(Ca);
  r.functionalScale = scale;
  r.covariance = information<3>(Wf + Wa);
  r.centre = r.covariance * (Wf * xf + Wa * xa);
  r.functionalWeight = (r.covariance * Wf).trace() / 3.0;
  r.anatomicalWeight = (r.covariance * Wa).trace() / 3.0;
  const Eigen::Vector3d delta = xf - xa;
  r.chiSquare = delta.dot(information<3>(Cf + Ca) * delta);
  r.differenceMm = delta.norm();
  r.agree = r.chiSquare <= kChiSquare99[3];
  r.errorMm = centreErrorQuantiles(r.covariance);
  return r;
}

AxisFusion fuseAxes(const AxisFrame& f, const Eigen::Matrix4d& Cf, const Eigen::Vector4d& pa, const Eigen::Matrix4d& Ca) {
  AxisFusion r;
  const double scale = functionalScale<4>(pa, Cf, Ca);
  const Eigen::Matrix4d Wf = information<4>(Eigen::Matrix4d(scale * Cf)), Wa = information<4>(Ca);
  r.functionalScale = scale;
  r.covariance = information<4>(Wf + Wa);
  r.parameters = r.covariance * (Wa * pa);  // the functional line is 0
  r.line = lineFromParameters(f, r.parameters);
  r.functionalWeight = (r.covariance * Wf).trace() / 4.0;
  r.anatomicalWeight = (r.covariance * Wa).trace() / 4.0;
  r.chiSquare = pa.dot(information<4>(Cf + Ca) * pa);
  const double ta = std::tan(pa[0]), tb = std::tan(pa[1]);
  r.differenceMm = std::sqrt(pa[2] * pa[2] + pa[3] * pa[3] + 100.0 * (ta * ta + tb * tb));
  r.differenceDeg = std::atan(std::sqrt(ta * ta + tb * tb)) * kRadToDeg;
  r.agree = r.chiSquare <= kChiSquare99[4];
  axisErrorQuantiles(r.covariance, r.eq3Mm, r.angleDeg);
  return r;
}

void jointAndSide(const Trial& trial, const std::vector<int>& reference, const std::vector<int>& moving,
                  const AnatomyRequest& q, Side& side, JointName& joint) {
  side = namedSide(trial, reference, moving, q);  // the analysis' one rule (analysis/anatomy.h)
  // The joint as the analysis names it (analysis/anatomy.h); the fusion has priors for a hip and
  // a knee only, so any other joint counts as unknown here.
  joint = namedJoint(trial, reference, moving, q);
  if (joint != JointName::Hip && joint != JointName::Knee) joint = JointName::Unknown;
  if (joint == JointName::Unknown) {
    // By the landmarks: pelvis landmarks and no epicondyles, a hip; epicondyles and no pelvis, a knee.
    const bool pelvis = findPelvisLandmarks(trial).ok(), knee = side != Side::Unknown && proposeLandmarks(trial, side).size() == 2;
    if (pelvis != knee) joint = pelvis ? JointName::Hip : JointName::Knee;
  }
}

Result fusedResult(const Result& fn, const CentrePrior* hip, const AxisPrior* knee, const JointData& data) {
  Result r = fn;
  r.method = Method::Fused;
  r.bootstrap = BootstrapSummary{};
  r.fusion = FusionReport{};
  r.fusion.functional = fn.method;
  auto fail = [&](std::string why) {
    r.status = Status::InvalidInput;
    r.message = std::move(why);
    return r;
  };
  if (!fn.ok()) return fail(std::string("the functional part (") + methodName(fn.method) + ") failed: " + fn.message);
  if (fn.accuracy.covarianceTrials < 2) return fail("the functional part has no expected error to weigh it by");
  const int n = data.size();
  if (fn.isAxis) {
    if (!knee || !knee->ok) return fail(std::string("no anatomical prediction: ") + (knee ? knee->message : "no prior"));
    const AxisFrame f = AxisFrame::at(fn.accuracy.axisOrigin, fn.accuracy.axisDirection);
    Eigen::Vector4d pa;
    Eigen::Matrix4d Ca;
    axisPriorParameters(*knee, f, pa, Ca);
    if (!pa.allFinite()) return fail("the epicondyle line is perpendicular to the functional axis");
    const AxisFusion fu = fuseAxes(f, fn.accuracy.axisCovariance, pa, Ca);
    r.axisRef = fu.line;
    // In the moving frame: the fused line carried by the mean relative pose, Q_i^T (x - q_i).
    Eigen::Vector3d dir = Eigen::Vector3d::Zero(), pt = Eigen::Vector3d::Zero();
    for (int i = 0; i < n; ++i) {
      dir += data.Q(i).transpose() * fu.line.direction;
      pt += data.Q(i).transpose() * (fu.line.point - data.q(i));
    }
    if (n > 0) r.axisMov = Line{pt / n, dir.normalized()};
    r.accuracy.eq3Mm = fu.eq3Mm;
    r.accuracy.angleDeg = fu.angleDeg;
    r.accuracy.axisCovariance = fu.covariance;
    r.accuracy.axisOrigin = fu.line.point;
    r.accuracy.axisDirection = fu.line.direction;
    FusionReport& rep = r.fusion;
    rep.functionalAxis = fn.axisRef;
    rep.anatomicalAxis = knee->line();
    rep.functionalWeight = fu.functionalWeight;
    rep.anatomicalWeight = fu.anatomicalWeight;
    rep.functionalScale = fu.functionalScale;
    rep.functionalErrorMm = fn.accuracy.eq3Mm;
    rep.functionalAngleDeg = fn.accuracy.angleDeg;
    axisErrorQuantiles(Ca, rep.anatomicalErrorMm, rep.anatomicalAngleDeg);
    rep.chiSquare = fu.chiSquare;
    rep.chiSquare99 = kChiSquare99[4];
    rep.agree = fu.agree;
    rep.differenceMm = fu.differenceMm;
    rep.differenceDeg = fu.differenceDeg;
    rep.prior = knee->prior;
    rep.priorSource = knee->source;
    if (!fu.agree) {
      char buf[240];
      std::snprintf(buf, sizeof buf,
                    "functional and anatomical axes disagree by %.0f mm (Eq. 3) and %.0f deg: check the segments and landmarks",
                    fu.differenceMm, fu.differenceDeg);
      r.warnings.push_back(buf);
    }
  } else {
    if (!hip || !hip->ok) return fail(std::string("no anatomical prediction: ") + (hip ? hip->message : "no prior"));
    const CentreFusion fu = fuseCentres(fn.centreRef, fn.accuracy.centreCovariance, hip->centre, hip->covariance);
    r.centreRef = fu.centre;
    Eigen::Vector3d pm = Eigen::Vector3d::Zero();
    for (int i = 0; i < n; ++i) pm += data.Q(i).transpose() * (fu.centre - data.q(i));
    if (n > 0) r.centreMov = pm / n;
    r.accuracy.centreMm = fu.errorMm;
    r.accuracy.centreCovariance = fu.covariance;
    FusionReport& rep = r.fusion;
    rep.functionalCentre = fn.centreRef;
    rep.anatomicalCentre = hip->centre;
    rep.functionalWeight = fu.functionalWeight;
    rep.anatomicalWeight = fu.anatomicalWeight;
    rep.functionalScale = fu.functionalScale;
    rep.functionalErrorMm = fn.accuracy.centreMm;
    rep.anatomicalErrorMm = centreErrorQuantiles(hip->covariance);
    rep.chiSquare = fu.chiSquare;
    rep.chiSquare99 = kChiSquare99[3];
    rep.agree = fu.agree;
    rep.differenceMm = fu.differenceMm;
    rep.prior = hip->prior;
    rep.priorSource = hip->source;
    if (!fu.agree) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "functional and anatomical centres disagree by %.0f mm: check the segments and landmarks",
                    fu.differenceMm);
      r.warnings.push_back(buf);
    }
  }
  r.fusion.applied = true;
  return r;
}

}  // namespace jointfit
