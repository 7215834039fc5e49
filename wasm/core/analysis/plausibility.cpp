#include "analysis/plausibility.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "analysis/fusion.h"
#include "util/format.h"
#include "util/statistics.h"

namespace jointfit {

namespace {

constexpr double kPi = 3.14159265358979323846;

bool residualIsCommonPoint(Method m) { return m == Method::Sara || m == Method::Att || m == Method::Score; }

void add(Result& r, const std::string& finding) {
  r.plausibility.push_back(finding);
  r.warnings.push_back(finding);
}

}  // namespace

double explainedResidualTerm(const Eigen::Matrix3Xd& shapeLocal, double deformationMm, const Eigen::Vector3d& point) {
  if (shapeLocal.cols() == 0) return deformationMm * deformationMm;
  const Eigen::Vector3d centroid = shapeLocal.rowwise().mean();
  const double rho2 = (shapeLocal.colwise() - centroid).colwise().squaredNorm().mean();
  const double g2 = (point - centroid).squaredNorm();
  return deformationMm * deformationMm * (1 + (rho2 > 1e-18 ? g2 / rho2 : 0.0));
}

double distanceSd(const Trial& trial, int a, int b, int first, int last) {
  first = std::max(first, 0);
  last = std::min(last < 0 ? trial.frames - 1 : last, trial.frames - 1);
  if (a < 0 || b < 0 || a >= trial.markers || b >= trial.markers) return 0;
  // Shifted sums (by the first distance) for accuracy.
  double shift = 0, sum = 0, sum2 = 0;
  int n = 0;
  for (int f = first; f <= last; ++f) {
    if (!trial.visible(f, a) || !trial.visible(f, b)) continue;
    const double d = (trial.at(f, a) - trial.at(f, b)).norm();
    if (n == 0) shift = d;
    sum += d - shift;
    sum2 += (d - shift) * (d - shift);
    ++n;
  }
  return n > 1 ? std::sqrt(std::max(0.0, (sum2 - sum * sum / n) / (n - 1))) : 0.0;
}

double worstDistanceSd(const Trial& trial, const std::vector<int>& markers, int first, int last) {
  double worst = 0;
  for (std::size_t x = 0; x < markers.size(); ++x)
    for (std::size_t y = x + 1; y < markers.size(); ++y)
      worst = std::max(worst, distanceSd(trial, markers[x], markers[y], first, last));
  return worst;
}

void keepMarkersThatDeformWithTheSegment(const Trial& trial, int first, int last, ClusterRigidity& cr) {
  if (!cr.assessed || cr.nonRigid.empty() || cr.markers.size() < 4 || cr.core.size() < 3) return;
  // Against the rigid core (two markers that slide together would make each other look alike).
  const std::vector<int> core = cr.core;
  std::vector<double> among;
  for (std::size_t x = 0; x < core.size(); ++x)
    for (std::size_t y = x + 1; y < core.size(); ++y) among.push_back(distanceSd(trial, core[x], core[y], first, last));
  const double others = upperMedian(among);  // util/statistics.h
  std::vector<int> still;
  for (MarkerMotion& m : cr.markers) {
    if (m.rigid) continue;
    std::vector<double> own;
    for (int c : core) own.push_back(distanceSd(trial, m.marker, c, first, last));
    if (upperMedian(own) <= kLooseFactor * others) m.rigid = true;
    else still.push_back(m.marker);
  }
  if (still.size() == cr.nonRigid.size()) return;
  cr.nonRigid = still;
  cr.core.clear();
  for (const MarkerMotion& m : cr.markers)
    if (m.rigid) cr.core.push_back(m.marker);
}

void addPlausibilityFindings(const Trial& trial, const AnalysisRequest& q, Analysis& a) {
  const double sRef = std::max(worstDistanceSd(trial, q.reference, q.first, q.last), a.reference.noiseMm);
  const double sMov = std::max(worstDistanceSd(trial, q.moving, q.first, q.last), a.moving.noiseMm);
  bool hipTried = false, kneeTried = false;
  CentrePrior hip;
  AxisPrior knee;
  for (MethodOutput& o : a.outputs) {
    Result& r = o.result;
    if (!r.ok()) continue;
    // 1. the residual against what the two clusters' deformation explains
    if (residualIsCommonPoint(r.method) && std::isfinite(r.residualRmsMm)) {
      const Eigen::Vector3d pr = r.isAxis ? r.axisRef.point : r.centreRef;
      const Eigen::Vector3d pm = r.isAxis ? r.axisMov.point : r.centreMov;
      const double explained = std::sqrt(explainedResidualTerm(a.reference.shapeLocal, sRef, pr) +
                                         explainedResidualTerm(a.moving.shapeLocal, sMov, pm));
      if (r.residualRmsMm > kResidualFactor * explained + kResidualFloorMm)
        add(r, "residual " + formatNumber("%.1f", r.residualRmsMm) + " mm is " +
                   formatNumber("%.1f", r.residualRmsMm / std::max(explained, 1e-9)) +
                   " times what the two segments' own marker motion explains (" + formatNumber("%.1f", explained) +
                   " mm): a segment may not be one bone (markers of two bones, across a joint that bends) or a marker "
                   "is loose; check the segments");
    }
    // 2. a hip centre against the Harrington prediction
    if (a.anatomy.joint == JointName::Hip && !r.isAxis) {
      if (!hipTried) hip = hipPrior(trial, a.reference, a.data, a.anatomy.side, q.prior.staticTrial), hipTried = true;
      if (hip.ok) {
        const double d = (r.centreRef - hip.centre).norm();
        if (d > kHipFromPredictionMm)
          add(r, "hip centre " + formatNumber("%.1f", d) + " mm from the Harrington et al. 2007 prediction from the pelvis markers (its "
                     "spread is about 12 mm RMS): the moving segment may not be the thigh, or a pelvis marker is loose; "
                     "check the segments");
      }
    }
    // 3. a knee axis against the epicondyles
    if (a.anatomy.joint == JointName::Knee && r.isAxis) {
      if (!kneeTried) knee = kneePrior(trial, a.reference, a.data, a.anatomy.side, q.prior.staticTrial), kneeTried = true;
      if (knee.ok) {
        const Eigen::Vector3d mid = 0.5 * (knee.lateral + knee.medial);
        const Eigen::Vector3d u = r.axisRef.direction.normalized();
        const Eigen::Vector3d off = (mid - r.axisRef.point) - u.dot(mid - r.axisRef.point) * u;
        const double cosA = std::min(1.0, std::abs(u.dot((knee.lateral - knee.medial).normalized())));
        const double angle = std::acos(cosA) * 180.0 / kPi;
        if (off.norm() > kKneeAxisFromEpicondylesMm || angle > kKneeAxisAngleDeg)
          add(r, "knee axis " + formatNumber("%.1f", off.norm()) + " mm from the epicondyles' midpoint and " +
                     formatNumber("%.1f", angle) +
                     " deg from the line through them: the segments may not be the thigh and the shank, or a landmark "
                     "is misplaced; check the segments and landmarks");
      }
    }
  }
}

}  // namespace jointfit
