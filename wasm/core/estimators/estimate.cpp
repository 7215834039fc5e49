// Dispatch, warnings, the bootstrap, and placing results in the lab.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "estimators/block_bootstrap.h"
#include "estimators/estimators.h"
#include "estimators/geometry.h"
#include "estimators/joint_reading.h"
#include "util/format.h"
#include "util/rng.h"
#include "util/statistics.h"

namespace jointfit {

// runMethod: method_registry.cpp (the registry holds each method's function).

namespace {

}  // namespace

BootstrapSummary bootstrapResult(Method method, const JointData& data, const Result& estimateResult,
                                 const EstimateOptions& o) {
  BootstrapSummary b;
  b.resamples = o.bootstrap;
  b.mode = o.bootstrapMode;
  const int n = data.size();
  b.blockLength = o.bootstrapMode == BootstrapMode::Frames ? 1
                  : o.bootstrapBlockLength > 0 ? std::min(o.bootstrapBlockLength, std::max(1, n))
                                               : automaticBlockLength(data, estimateResult);
  std::vector<double> angles, dists;
  std::vector<int> sel(static_cast<std::size_t>(n));
  EstimateOptions inner = o;
  inner.bootstrap = 0;
  inner.residuals = false;  // a resample's axis or centre is all that is read
  // SARA and SCoRE on their normal equations: each frame's terms are formed once, and a resample
  // only sums its frames' (the same bits as forming them per resample).
  const bool normal = (method == Method::Sara || method == Method::Score) && !o.stackedSvd;
  const NormalEquationTerms terms = normal ? normalEquationTerms(data) : NormalEquationTerms{};
  for (int k = 0; k < o.bootstrap; ++k) {
    Rng rng(mixSeed(o.bootstrapSeed, static_cast<std::uint64_t>(k), 0x626f6f74ULL));
    if (b.mode == BootstrapMode::Frames)
      for (int i = 0; i < n; ++i) sel[static_cast<std::size_t>(i)] = static_cast<int>(rng.below(static_cast<std::uint32_t>(n)));
    else
      circularBlockResample(n, b.blockLength, rng, sel);
    const Result r = !normal                ? runMethod(method, data, sel, inner)
                     : method == Method::Sara ? sara(data, sel, terms, inner)
                                              : score(data, sel, terms, inner);
    if (!r.ok()) { ++b.failed; continue; }
    if (estimateResult.isAxis) {
      angles.push_back(lineAngleDeg(r.axisRef.direction, estimateResult.axisRef.direction));
      const Eigen::Vector3d p = nearestOnLine(r.axisRef.point, r.axisRef.direction, data.jointRef);
      dists.push_back((p - estimateResult.axisRef.point).norm());
    } else {
      dists.push_back((r.centreRef - estimateResult.centreRef).norm());
    }
  }
  b.coneHalfAngleDeg = interpolatedQuantile(angles, 0.95);
  b.pointSpreadMm = interpolatedQuantile(dists, 0.95);
  return b;
}

JointMotion describeMotion(const JointData& data) {
  JointMotion m;
  std::vector<Eigen::Quaterniond> relative;
  m.range = motionRange(data, &relative);
  m.reading = readJoint(data, allFrames(data), relative);
  return m;
}

Result estimate(Method method, const JointData& data, const EstimateOptions& o) {
  return estimate(method, data, describeMotion(data), o);
}

Result estimate(Method method, const JointData& data, const JointMotion& motion, const EstimateOptions& o) {
  Result r = runMethod(method, data, allFrames(data), o);
  const MotionRange& range = motion.range;
  r.romDeg = range.primaryDeg;
  r.secondaryRomDeg = range.secondaryDeg;
  // The hinge-or-ball reading (joint_reading.h), the same for every method.
  r.jointReading = motion.reading;
  const JointReading& reading = r.jointReading;
  if (r.ok() && r.isAxis && reading.valid && reading.kind == JointKind::Ball) {
    Result refused = failed(method, Status::NotHinge, reading.words + "; use a centre method such as SCoRE");
    refused.singularValues = r.singularValues;
    refused.framesUsed = r.framesUsed;
    refused.romDeg = r.romDeg;
    refused.secondaryRomDeg = r.secondaryRomDeg;
    refused.jointReading = reading;
    return refused;
  }
  if (!r.ok()) return r;
  if (range.primaryDeg < o.warnRomDeg)
    r.warnings.push_back("RoM " + formatNumber("%.0f", range.primaryDeg) +
                         " deg: the paper shows errors of several cm below " + formatNumber("%.0f", o.warnRomDeg) + " deg");
  if (reading.valid && r.isAxis && reading.kind == JointKind::Unclear) r.warnings.push_back(reading.words);
  if (reading.valid && !r.isAxis && reading.kind == JointKind::Hinge)
    r.warnings.push_back(reading.words + "; the motion is close to a hinge, so the centre is poorly defined along the axis");
  // An axis (or centre) far from both segments is not a joint's: say so rather than let it pass.
  const double offJoint = r.isAxis ? (r.axisRef.point - data.jointRef).norm() : (r.centreRef - data.jointRef).norm();
  if (offJoint > o.farFromJointMm)
    r.warnings.push_back(std::string(r.isAxis ? "the axis passes " : "the centre lies ") + formatNumber("%.0f", offJoint) +
                         " mm from the midpoint between the two segments: implausible for a joint (" +
                         (range.primaryDeg < o.warnRomDeg ? "too little motion for this method?" : "check the segments") + ")");
  if (o.bootstrap > 0) r.bootstrap = bootstrapResult(method, data, r, o);
  return r;
}

Line labAxisAt(const Result& r, const JointData& data, int i, const Eigen::Vector3d& midpointLab) {
  Line l;
  l.direction = data.R[i] * r.axisRef.direction;
  l.point = nearestOnLine(data.R[i] * r.axisRef.point + data.t[i], l.direction, midpointLab);
  return l;
}

Eigen::Vector3d labCentreAt(const Result& r, const JointData& data, int i) {
  return 0.5 * (data.R[i] * r.centreRef + data.t[i] + data.S[i] * r.centreMov + data.d[i]);
}

}  // namespace jointfit
