#include "analysis/accuracy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "estimators/block_bootstrap.h"
#include "estimators/geometry.h"
#include "pose/rigid_fit.h"
#include "simulation/virtual_joint.h"
#include "util/rng.h"

namespace jointfit {

namespace {

constexpr int kPilotTrials = 4;                   ///< independent-noise-only trials for the collective excess
constexpr std::uint64_t kAccuracyStream = 0x616363ULL;  ///< "acc"
constexpr std::uint64_t kPilotStream = 0x70696cULL;     ///< "pil"

/// A stationary AR(1) series of SD sd: x_0 ~ N(0, sd^2), x_i = phi x_{i-1} + sd sqrt(1 - phi^2) eps_i.
struct Ar1 {
  double sd, phi, innovation, x = 0;
  bool started = false;
  Ar1(double s, double p) : sd(s), phi(p), innovation(s * std::sqrt(std::max(0.0, 1.0 - p * p))) {}
  double next(Rng& rng) {
    x = started ? phi * x + innovation * rng.normal() : sd * rng.normal();
    started = true;
    return x;
  }
};

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

ErrorQuantiles quantiles(const std::vector<double>& v) { return {quantile(v, 0.5), quantile(v, 0.95)}; }

/// The poses and joint data of a virtual trial (markers 0..nr-1 reference, the rest moving).
struct VirtualRun {
  SegmentPoses ref, mov;
  JointData data;
  bool ok = false;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< virtual reference local -> real reference local
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

VirtualRun runVirtual(const VirtualJoint& joint, const MarkerNoise& noise, std::uint64_t seed, bool withMarkers,
                      const PoseOptions& pose) {
  VirtualRun v;
  const Trial trial = virtualTrial(joint, noise, seed);
  const int nr = static_cast<int>(joint.shapeRef.cols()), nm = static_cast<int>(joint.shapeMov.cols());
  std::vector<int> refIdx(nr), movIdx(nm);
  for (int k = 0; k < nr; ++k) refIdx[k] = k;
  for (int k = 0; k < nm; ++k) movIdx[k] = nr + k;
  v.ref = estimatePoses(trial, refIdx, pose);
  v.mov = estimatePoses(trial, movIdx, pose);
  if (v.ref.status != Status::Ok || v.mov.status != Status::Ok) return v;
  v.data = makeJointData(trial, v.ref, v.mov, withMarkers);
  if (v.data.size() < 2) return v;
  umeyamaRotation(v.ref.shapeLocal, joint.shapeRef, v.R, v.t);
  v.ok = true;
  return v;
}

/// Variance per coordinate and long-run variance of the three coordinate series of e (pooled).
struct ResidualStats {
  double variance = 0, longRunVariance = 0;
};
ResidualStats residualStats(const std::vector<Eigen::Vector3d>& e) {
  ResidualStats s;
  std::vector<double> x(e.size());
  for (int c = 0; c < 3; ++c) {
    for (std::size_t i = 0; i < e.size(); ++i) x[i] = e[i][c];
    const SerialDependence d = serialDependence(x);
    s.variance += d.variance / 3.0;
    s.longRunVariance += d.longRunVariance / 3.0;
  }
  return s;
}

/// Independent marker noise of one segment over the used frames: each marker's SD along the local
/// axes, and the AR(1) coefficient of the pooled per-marker, per-coordinate fit residual series.
void independentNoise(const Trial& trial, const SegmentPoses& p, const std::vector<int>& frames,
                      std::vector<Eigen::Vector3d>& sd, double& phi) {
  const int N = static_cast<int>(p.markers.size());
  double var = 0, lrv = 0;
  std::vector<double> series[3];
  sd.assign(static_cast<std::size_t>(N), Eigen::Vector3d::Zero());
  for (int k = 0; k < N; ++k) {
    for (auto& s : series) s.clear();
    for (int f : frames) {
      if (!trial.visible(f, p.markers[k])) continue;
      const Eigen::Vector3d r = p.R[f].transpose() * (trial.at(f, p.markers[k]) - p.t[f]) - p.shapeLocal.col(k);
      for (int c = 0; c < 3; ++c) series[c].push_back(r[c]);
    }
    for (int c = 0; c < 3; ++c) {
      const SerialDependence d = serialDependence(series[c]);
      var += d.variance;
      lrv += d.longRunVariance;
      sd[k][c] = N > 2 ? std::sqrt(d.variance * N / (N - 2.0)) : 0.0;
    }
  }
  phi = var > 0 ? ar1FromLongRunRatio(lrv / var) : 0.0;
}

/// Mean square of the per-frame RMS fit residual over the given trial frames.
double meanSquareFitResidual(const SegmentPoses& p, const std::vector<int>& frames) {
  double s = 0;
  int n = 0;
  for (int f : frames)
    if (std::isfinite(p.rmsResidualMm[f])) { s += p.rmsResidualMm[f] * p.rmsResidualMm[f]; ++n; }
  return n > 0 ? s / n : 0.0;
}

/// RMS over markers and axes of the per-marker SDs.
double rmsSd(const std::vector<Eigen::Vector3d>& sd) {
  double s = 0;
  for (const auto& v : sd) s += v.squaredNorm();
  return sd.empty() ? 0.0 : std::sqrt(s / (3.0 * sd.size()));
}

}  // namespace

Trial virtualTrial(const VirtualJoint& joint, const MarkerNoise& noise, std::uint64_t seed) {
  const int F = joint.frames();
  const int nr = static_cast<int>(joint.shapeRef.cols()), nm = static_cast<int>(joint.shapeMov.cols());
  Trial trial;
  trial.frames = F;
  trial.markers = nr + nm;
  trial.rateHz = 100.0;
  trial.xyz.resize(static_cast<std::size_t>(F) * trial.markers * 3);
  for (int k = 0; k < nr; ++k) trial.labels.push_back("R" + std::to_string(k + 1));
  for (int k = 0; k < nm; ++k) trial.labels.push_back("M" + std::to_string(k + 1));
  Rng rng(seed);
  // One AR(1) per marker coordinate (independent) and per cluster coordinate (collective).
  std::vector<Ar1> independent, collective;
  std::vector<Eigen::Vector3d> sdLocal;  // per marker, along its segment's local axes
  for (int m = 0; m < nr + nm; ++m) {
    const int s = m < nr ? 0 : 1, k = m < nr ? m : m - nr;
    const std::vector<Eigen::Vector3d>& own = noise.markerSdMm[s];
    sdLocal.push_back(static_cast<int>(own.size()) > k ? own[k] : Eigen::Vector3d::Constant(noise.independentSdMm[s]));
    for (int c = 0; c < 3; ++c) independent.emplace_back(1.0, noise.independentPhi[s]);
  }
  for (int s = 0; s < 2; ++s)
    for (int c = 0; c < 3; ++c) collective.emplace_back(noise.collectiveSdMm[s], noise.collectivePhi[s]);
  for (int f = 0; f < F; ++f) {
    const Eigen::Matrix3d S = joint.R[f] * joint.Q[f];
    const Eigen::Vector3d d = joint.R[f] * joint.q[f] + joint.t[f];
    Eigen::Vector3d offset[2];
    for (int s = 0; s < 2; ++s)
      for (int c = 0; c < 3; ++c) offset[s][c] = collective[s * 3 + c].next(rng);
    for (int m = 0; m < nr + nm; ++m) {
      const int s = m < nr ? 0 : 1;
      Eigen::Vector3d x = s == 0 ? Eigen::Vector3d(joint.R[f] * joint.shapeRef.col(m) + joint.t[f])
                                 : Eigen::Vector3d(S * joint.shapeMov.col(m - nr) + d);
      x += offset[s];
      Eigen::Vector3d e;
      for (int c = 0; c < 3; ++c) e[c] = sdLocal[m][c] * independent[m * 3 + c].next(rng);
      x += (s == 0 ? joint.R[f] : S) * e;
      double* out = &trial.xyz[(static_cast<std::size_t>(f) * trial.markers + m) * 3];
      out[0] = x[0]; out[1] = x[1]; out[2] = x[2];
    }
  }
  return trial;
}

AccuracySummary simulatedAccuracy(const Trial& trial, const SegmentPoses& reference, const SegmentPoses& moving,
                                  const JointData& data, Method method, const Result& r, const EstimateOptions& o,
                                  const PoseOptions& pose) {
  AccuracySummary out;
  out.trials = std::max(0, o.accuracy);
  const int n = data.size();
  if (out.trials == 0 || !r.ok() || n < 2) return out;
  // Truth and motion (see the header): the real reference poses and relative rotations, the
  // relative translation that keeps the estimated point fixed in both segments.
  const Eigen::Vector3d pRef = r.isAxis ? r.axisRef.point : r.centreRef;
  Eigen::Vector3d pMov = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) pMov += data.Q(i).transpose() * (pRef - data.q(i));
  pMov /= n;
  VirtualJoint joint;
  joint.shapeRef = reference.shapeLocal;
  joint.shapeMov = moving.shapeLocal;
  for (int i = 0; i < n; ++i) {
    joint.R.push_back(data.R[i]);
    joint.t.push_back(data.t[i]);
    joint.Q.push_back(data.Q(i));
    joint.q.push_back(pRef - data.Q(i) * pMov);
  }
  // Independent noise per segment, from the cluster fit residuals.
  MarkerNoise noise;
  independentNoise(trial, reference, data.frames, noise.markerSdMm[0], noise.independentPhi[0]);
  independentNoise(trial, moving, data.frames, noise.markerSdMm[1], noise.independentPhi[1]);
  {
    // Scale so that the virtual fit residuals match the real ones (the N / (N - 2) correction is
    // exact only for isotropic noise).
    const VirtualRun v = runVirtual(joint, noise, mixSeed(o.accuracySeed, 0x7363616cULL, kPilotStream), false, pose);
    if (v.ok) {
      const double realMs[2] = {meanSquareFitResidual(reference, data.frames), meanSquareFitResidual(moving, data.frames)};
      std::vector<int> all(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i) all[i] = i;
      const double virtualMs[2] = {meanSquareFitResidual(v.ref, all), meanSquareFitResidual(v.mov, all)};
      for (int s = 0; s < 2; ++s)
        if (virtualMs[s] > 0)
          for (auto& sd : noise.markerSdMm[s]) sd *= std::sqrt(realMs[s] / virtualMs[s]);
    }
  }
  noise.independentSdMm[0] = rmsSd(noise.markerSdMm[0]);
  noise.independentSdMm[1] = rmsSd(noise.markerSdMm[1]);
  // Collective noise: the real joint residual's excess over pilots with the independent noise only,
  // the pilots' residual taken at the truth point carried into their own reference frame.
  const ResidualStats real = residualStats(jointResiduals(data, r));
  ResidualStats pilot;
  int pilots = 0;
  for (int k = 0; k < kPilotTrials; ++k) {
    const VirtualRun v = runVirtual(joint, noise, mixSeed(o.accuracySeed, static_cast<std::uint64_t>(k), kPilotStream),
                                    false, pose);
    if (!v.ok) continue;
    Result truthThere = r;
    const Eigen::Vector3d p = v.R.transpose() * (pRef - v.t);  // real local -> virtual local
    truthThere.axisRef.point = p;
    truthThere.centreRef = p;
    const ResidualStats s = residualStats(jointResiduals(v.data, truthThere));
    pilot.variance += s.variance;
    pilot.longRunVariance += s.longRunVariance;
    ++pilots;
  }
  if (pilots > 0) {
    pilot.variance /= pilots;
    pilot.longRunVariance /= pilots;
  }
  const double excess = std::max(0.0, real.variance - pilot.variance);
  const double excessLongRun = std::max(0.0, real.longRunVariance - pilot.longRunVariance);
  const double collectiveSd = std::sqrt(0.5 * excess);  // Var(e) = sigma_ref^2 + sigma_mov^2, split equally
  const double collectivePhi = excess > 0 ? ar1FromLongRunRatio(excessLongRun / excess) : 0.0;
  for (int s = 0; s < 2; ++s) {
    noise.collectiveSdMm[s] = collectiveSd;
    noise.collectivePhi[s] = collectivePhi;
  }
  out.independentSdMm[0] = noise.independentSdMm[0];
  out.independentSdMm[1] = noise.independentSdMm[1];
  out.independentPhi[0] = noise.independentPhi[0];
  out.independentPhi[1] = noise.independentPhi[1];
  out.collectiveSdMm = collectiveSd;
  out.collectivePhi = collectivePhi;
  // The K virtual trials, each re-estimated with the same method and options.
  EstimateOptions inner = o;
  inner.bootstrap = 0;
  inner.accuracy = 0;
  const bool withMarkers = needsMarkers(method);
  const Line truth{pRef, r.isAxis ? r.axisRef.direction.normalized() : Eigen::Vector3d::UnitZ()};
  std::vector<double> eq3, angle, centre;
  for (int k = 0; k < out.trials; ++k) {
    const VirtualRun v = runVirtual(joint, noise, mixSeed(o.accuracySeed, static_cast<std::uint64_t>(k), kAccuracyStream),
                                    withMarkers, pose);
    if (!v.ok) { ++out.failed; continue; }
    const Result e = runMethod(method, v.data, allFrames(v.data), inner);
    if (!e.ok()) { ++out.failed; continue; }
    if (r.isAxis) {
      Line l;
      l.point = v.R * e.axisRef.point + v.t;
      l.direction = v.R * e.axisRef.direction;
      double d = 0;
      if (!axisDistanceEq3(l, truth, pRef, d)) { ++out.failed; continue; }  // Eq. (3)
      eq3.push_back(d);
      angle.push_back(lineAngleDeg(l.direction, truth.direction));
    } else {
      centre.push_back((v.R * e.centreRef + v.t - pRef).norm());
    }
  }
  out.eq3Mm = quantiles(eq3);
  out.angleDeg = quantiles(angle);
  out.centreMm = quantiles(centre);
  return out;
}

}  // namespace jointfit
