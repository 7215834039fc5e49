#include "analysis/segments.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "estimators/estimators.h"
#include "estimators/joint_data.h"
#include "estimators/joint_reading.h"
#include "pose/marker_rigidity.h"
#include "pose/pose.h"
#include "util/selection.h"

namespace jointfit {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMinCommonFrames = 10;
constexpr int kMaxCandidates = 1000;      // usable markers; beyond this the O(M^2) tables get large
constexpr int kMaxPoseMarkers = 64;       // estimatePoses' limit
constexpr double kMaxCentroidDistanceMm = 900.0;  // a pelvis and a whole straight leg: ~700 mm
constexpr double kMinRelativeRomDeg = 5.0;
constexpr double kRomTieDeg = 0.5;
constexpr double kJointPrior = 1e-2;
constexpr int kMaxRigidityMarkers = 16;   // clusters up to this size get the per-marker test
constexpr double kPairFrameBudget = 3e7;  // pair x frame distance evaluations (200 markers x 600 frames: 1.2e7)
// Adaptive linkage (2.): groups merge while their worst pair SD is below
//   thr0 = max(maxDistanceSdMm, kNoiseFactor * noise)
// and, up to kMaxAdaptiveSdMm, when the merged group stays kSeparation times farther (in the same
// worst-pair SD) from every other group than it is wide.
constexpr double kNoiseFactor = 3.0;
constexpr double kMaxAdaptiveSdMm = 8.0;
constexpr double kSeparation = 2.5;
// Still clusters (2.): markers that stay within kStillMm RMS of their mean lab position and turn
// less than kStillDeg are not a moving body segment.
constexpr double kStillMm = 8.0;
constexpr double kStillDeg = 5.0;

std::string fmt(double v, int decimals = 1) {
  if (!std::isfinite(v)) return "n/a";
  const double scale = std::pow(10.0, decimals);
  const long long r = std::llround(v * scale);
  std::string s = std::to_string(std::llabs(r) / static_cast<long long>(scale));
  if (decimals > 0) {
    std::string frac = std::to_string(std::llabs(r) % static_cast<long long>(scale));
    while (static_cast<int>(frac.size()) < decimals) frac = "0" + frac;
    s += "." + frac;
  }
  return (r < 0 ? "-" : "") + s;
}

// Rotation range of a set of orientations about their mean (deg): motionRange with an
// identity reference.
double labRotationRange(const SegmentPoses& p) {
  JointData lab;
  const int F = static_cast<int>(p.issue.size());
  for (int f = 0; f < F; ++f) {
    if (!p.hasPose(f)) continue;
    lab.frames.push_back(f);
    lab.R.push_back(Eigen::Matrix3d::Identity());
    lab.t.push_back(Eigen::Vector3d::Zero());
    lab.S.push_back(p.R[f]);
    lab.d.push_back(p.t[f]);
  }
  if (lab.size() < 2) return 0.0;
  const double r = motionRange(lab).primaryDeg;
  return std::isfinite(r) ? r : kInf;
}

// A point fixed in both segments (ATT form of SCoRE, regularised towards the joint midpoint so
// that a hinge gets the axis point nearest it): c_ref = Q_i c_mov + q_i in the least-squares
// sense. Gives the RMS residual and how far the point is from each cluster's nearest marker.
struct JointFit {
  double rmsMm = kInf, refGapMm = kInf, movGapMm = kInf;
};
JointFit fitJoint(const JointData& jd, const SegmentPoses& ref, const SegmentPoses& mov) {
  JointFit out;
  const int n = jd.size();
  if (n == 0) return out;
  // SCoRE's normal equations (Eq. 2 of Ehrig et al. 2007), regularised below.
  const NormalEquations ne = normalEquations(jd, allFrames(jd));
  Eigen::Matrix<double, 6, 6> N = ne.N;
  Eigen::Matrix<double, 6, 1> rhs = ne.g;
  const double lambda = kJointPrior * n;
  N.diagonal().array() += lambda;
  rhs.head<3>() += lambda * jd.jointRef;
  rhs.tail<3>() += lambda * jd.jointMov;
  const Eigen::Matrix<double, 6, 1> c = N.ldlt().solve(rhs);
  const Eigen::Vector3d cr = c.head<3>(), cm = c.tail<3>();
  if (!cr.allFinite() || !cm.allFinite()) return out;
  double ss = 0;
  for (int i = 0; i < n; ++i) ss += (cr - jd.Q(i) * cm - jd.q(i)).squaredNorm();
  out.rmsMm = std::sqrt(ss / n);
  out.refGapMm = (ref.shapeLocal.colwise() - cr).colwise().norm().minCoeff();
  out.movGapMm = (mov.shapeLocal.colwise() - cm).colwise().norm().minCoeff();
  return out;
}

// The screening's joint data of one cluster pair: the mean distance between the two cluster
// centroids over the frames where both have a pose is checked first (cheap, and most pairs stop
// there), then makeJointData pairs the poses (viewed when contiguous) without the moving markers.
// Returns that distance (+inf when fewer than `minFrames` frames have both poses).
double pairPoses(const Trial& trial, const SegmentPoses& ref, const SegmentPoses& mov, int minFrames, JointData& jd) {
  jd = JointData();
  const int F = static_cast<int>(ref.issue.size());
  int count = 0;
  double dist = 0;
  for (int f = 0; f < F; ++f)
    if (ref.hasPose(f) && mov.hasPose(f)) {
      ++count;
      dist += (ref.t[f] - mov.t[f]).norm();
    }
  if (count < minFrames) return kInf;
  dist /= count;
  if (!(dist < kMaxCentroidDistanceMm)) return dist;
  jd = makeJointData(trial, ref, mov, /*withMarkers=*/false);
  return dist;
}

}  // namespace

// Distances between two markers over n frames, each marker's coordinates as n x, then n y, then
// n z values: a loop without branches, which the compiler vectorises (NaN where one is missing).
void distances(const double* a, const double* b, int n, double* out) {
  for (int s = 0; s < n; ++s) {
    const double dx = a[s] - b[s], dy = a[n + s] - b[n + s], dz = a[2 * n + s] - b[2 * n + s];
    out[s] = std::sqrt(dx * dx + dy * dy + dz * dz);
  }
}

// Running sums of a pair's distance over the frames where both markers are visible, shifted by
// the first distance for accuracy (the variance is (sum2 - sum^2 / n) / (n - 1)); frames in order.
struct DistanceSums {
  int n = 0;
  double shift = 0, sum = 0, sum2 = 0;
  void add(const double* d, const std::uint8_t* va, const std::uint8_t* vb, int count) {
    for (int s = 0; s < count; ++s) {
      if (!(va[s] & vb[s])) continue;
      if (n == 0) shift = d[s];
      const double e = d[s] - shift;
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
};

std::string labelSubject(const std::string& label) {
  const std::size_t colon = label.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= label.size()) return "";
  return label.substr(0, colon);
}

SegmentSuggestion suggestSegments(const Trial& trial, const SegmentOptions& options) {
  SegmentSuggestion out;
  auto fail = [&](std::string msg) {
    out.ok = false;
    out.message = std::move(msg);
    out.reference = out.moving = -1;
    out.relativeRomDeg = 0;
    return out;
  };
  const int F = trial.frames, M = trial.markers;
  if (F <= 0) return fail("the trial has no frames");
  if (M < 6) return fail("fewer than 6 markers (" + std::to_string(std::max(M, 0)) +
                         "): two segments need at least 3 markers each");
  if (static_cast<std::size_t>(F) * static_cast<std::size_t>(M) * 3 != trial.xyz.size())
    return fail("trial data size does not match frames x markers x 3");
  if (!(options.maxDistanceSdMm > 0) || !std::isfinite(options.maxDistanceSdMm))
    return fail("maxDistanceSdMm must be a positive number");
  if (!std::isfinite(options.minVisibleFraction)) return fail("minVisibleFraction must be a number");
  if (std::isnan(options.maxJointResidualMm) || std::isnan(options.maxJointGapMm))
    return fail("maxJointResidualMm and maxJointGapMm must be numbers");
  const double minVis = std::min(1.0, std::max(0.0, options.minVisibleFraction));
  const double thr = options.maxDistanceSdMm;

  // ---- 1. sampled frames, usable markers, pair statistics -----------------------------------
  // Frames sampled evenly; if the usable markers are so many that the pair statistics would
  // exceed kPairFrameBudget distance evaluations, fewer frames are sampled (a second pass).
  int S = std::max(1, std::min(F, options.maxFrames));
  std::vector<int> sampled, visCount, cand;  // cand: candidate index -> trial marker index
  int minCommon = 0, anyVisible = 0;
  for (int pass = 0; pass < 2; ++pass) {
    sampled.resize(S);
    for (int i = 0; i < S; ++i)
      sampled[i] = S == 1 ? 0 : static_cast<int>((static_cast<long long>(i) * (F - 1)) / (S - 1));
    visCount.assign(M, 0);
    for (int s = 0; s < S; ++s)
      for (int m = 0; m < M; ++m) visCount[m] += trial.visible(sampled[s], m);
    minCommon = std::max(kMinCommonFrames, static_cast<int>(std::ceil(minVis * S - 1e-9)));
    cand.clear();
    anyVisible = 0;
    for (int m = 0; m < M; ++m) {
      anyVisible += visCount[m] > 0;
      if (visCount[m] >= minCommon) cand.push_back(m);
    }
    const double pairs = 0.5 * static_cast<double>(cand.size()) * (static_cast<double>(cand.size()) - 1);
    if (pass > 0 || pairs * S <= kPairFrameBudget) break;
    S = std::max(std::min(S, 4 * kMinCommonFrames), static_cast<int>(kPairFrameBudget / pairs));
  }
  out.sampledFrames = S;
  if (anyVisible == 0) return fail("no marker is visible in any frame (all samples missing)");
  if (S < kMinCommonFrames)
    return fail("too few frames (" + std::to_string(S) + "): the rigidity statistics need at least " +
                std::to_string(kMinCommonFrames));
  const int C = static_cast<int>(cand.size());
  if (C < 6)
    return fail("fewer than 6 markers are visible in enough frames (" + std::to_string(C) +
                " visible in at least " + std::to_string(minCommon) + " of " + std::to_string(S) +
                " sampled frames)");
  if (C > kMaxCandidates)
    return fail("too many markers (" + std::to_string(C) + ") for an automatic segment suggestion (limit " +
                std::to_string(kMaxCandidates) + ")");

  // Marker-major copy of the sampled positions (x, y and z apart: the distance loops vectorise),
  // and visibility.
  std::vector<double> pos(static_cast<std::size_t>(C) * S * 3);
  std::vector<std::uint8_t> vis(static_cast<std::size_t>(C) * S);
  for (int c = 0; c < C; ++c)
    for (int s = 0; s < S; ++s) {
      const std::size_t k = static_cast<std::size_t>(c) * S + s;
      vis[k] = trial.visible(sampled[s], cand[c]);
      const double* p = &trial.xyz[(static_cast<std::size_t>(sampled[s]) * M + cand[c]) * 3];
      double* q = &pos[static_cast<std::size_t>(c) * S * 3];
      q[s] = p[0]; q[S + s] = p[1]; q[2 * S + s] = p[2];
    }
  std::vector<double> dist(static_cast<std::size_t>(S));
  std::vector<std::string> subj(C);
  for (int c = 0; c < C; ++c)
    subj[c] = static_cast<std::size_t>(cand[c]) < trial.labels.size() ? labelSubject(trial.labels[cand[c]]) : "";

  // D: distance SD per pair (C x C, symmetric), +inf when unknown or across subjects.
  std::vector<double> D(static_cast<std::size_t>(C) * C, kInf);
  for (int i = 0; i < C; ++i) {
    const double* pi = &pos[static_cast<std::size_t>(i) * S * 3];
    const std::uint8_t* vi = &vis[static_cast<std::size_t>(i) * S];
    for (int j = i + 1; j < C; ++j) {
      if (subj[i] != subj[j]) continue;
      const double* pj = &pos[static_cast<std::size_t>(j) * S * 3];
      const std::uint8_t* vj = &vis[static_cast<std::size_t>(j) * S];
      distances(pi, pj, S, dist.data());
      DistanceSums ds;
      ds.add(dist.data(), vi, vj, S);
      const int n = ds.n;
      if (n < minCommon) continue;
      const double sum = ds.sum, sum2 = ds.sum2;
      const double var = (sum2 - sum * sum / n) / (n - 1);
      const double sd = std::sqrt(std::max(0.0, var));
      if (std::isfinite(sd)) D[static_cast<std::size_t>(i) * C + j] = D[static_cast<std::size_t>(j) * C + i] = sd;
    }
  }
  // The trial's noise: the median over markers of the second-smallest distance SD (a marker with
  // two rigid neighbours, the smallest cluster), and the adaptive threshold from it.
  {
    std::vector<double> second;
    for (int i = 0; i < C; ++i) {
      double a = kInf, b = kInf;
      for (int j = 0; j < C; ++j) {
        const double v = D[static_cast<std::size_t>(i) * C + j];
        if (j == i || !(v < kInf)) continue;
        if (v < a) { b = a; a = v; } else if (v < b) b = v;
      }
      if (b < kInf) second.push_back(b);
    }
    std::vector<double> scratch;
    if (!second.empty()) out.noiseMm = upperMedian(second, scratch);
  }
  const double thr0 = std::max(thr, kNoiseFactor * out.noiseMm);
  const double thrExt = std::max(thr0, kMaxAdaptiveSdMm);
  out.thresholdMm = thr0;

  // ---- 2. complete-linkage grouping ---------------------------------------------------------
  std::vector<double> G = D;  // group-to-group worst SD, indexed by the group's first candidate
  std::vector<std::vector<int>> members(C);
  std::vector<std::uint8_t> active(C, 1);
  for (int c = 0; c < C; ++c) members[c] = {c};
  std::vector<int> nn(C, -1);
  std::vector<double> nnd(C, kInf);
  auto refreshNn = [&](int i) {
    nn[i] = -1;
    nnd[i] = kInf;
    const double* row = &G[static_cast<std::size_t>(i) * C];
    for (int j = 0; j < C; ++j)
      if (j != i && active[j] && row[j] < nnd[i]) { nnd[i] = row[j]; nn[i] = j; }
  };
  for (int i = 0; i < C; ++i) refreshNn(i);
  for (;;) {
    int best = -1;
    double bestD = thrExt;
    for (int i = 0; i < C; ++i)
      if (active[i] && nn[i] >= 0 && nnd[i] < bestD) { bestD = nnd[i]; best = i; }
    if (best < 0) break;
    const int a = std::min(best, nn[best]), b = std::max(best, nn[best]);
    if (bestD >= thr0) {
      // Above the noise threshold: merge only a group that stays well apart from the rest.
      double sep = kInf;
      for (int k = 0; k < C; ++k)
        if (active[k] && k != a && k != b)
          sep = std::min(sep, std::max(G[static_cast<std::size_t>(a) * C + k], G[static_cast<std::size_t>(b) * C + k]));
      if (sep < kSeparation * bestD) {
        G[static_cast<std::size_t>(a) * C + b] = G[static_cast<std::size_t>(b) * C + a] = kInf;
        refreshNn(a);
        refreshNn(b);
        continue;
      }
    }
    for (int k = 0; k < C; ++k) {
      if (!active[k] || k == a || k == b) continue;
      const double v = std::max(G[static_cast<std::size_t>(a) * C + k], G[static_cast<std::size_t>(b) * C + k]);
      G[static_cast<std::size_t>(a) * C + k] = G[static_cast<std::size_t>(k) * C + a] = v;
    }
    active[b] = 0;
    members[a].insert(members[a].end(), members[b].begin(), members[b].end());
    members[b].clear();
    refreshNn(a);
    for (int k = 0; k < C; ++k)
      if (active[k] && k != a && (nn[k] == a || nn[k] == b)) refreshNn(k);
  }

  // Sub-trial of the sampled frames and candidate markers (the poses are computed on it).
  Trial sub;
  sub.frames = S;
  sub.markers = C;
  sub.rateHz = 0;
  sub.labels.resize(C);
  for (int c = 0; c < C; ++c)
    sub.labels[c] = static_cast<std::size_t>(cand[c]) < trial.labels.size() ? trial.labels[cand[c]]
                                                                            : "M" + std::to_string(cand[c] + 1);
  sub.xyz.resize(static_cast<std::size_t>(S) * C * 3);
  for (int s = 0; s < S; ++s)
    for (int c = 0; c < C; ++c)
      for (int k = 0; k < 3; ++k)
        sub.xyz[(static_cast<std::size_t>(s) * C + c) * 3 + k] = pos[(static_cast<std::size_t>(c) * 3 + k) * S + s];

  struct Work {
    Cluster cluster;
    std::vector<int> local;  // candidate indices, ascending
    SegmentPoses poses;
  };
  std::vector<Work> work;
  for (int g = 0; g < C; ++g) {
    if (!active[g] || members[g].size() < 3) continue;
    Work w;
    w.local = members[g];
    std::sort(w.local.begin(), w.local.end());
    // Per-marker rigidity (pose/marker_rigidity.h) without a joint angle (none is known yet):
    // markers far less rigid than their cluster's noise leave it; the chosen pair is tested
    // again against its joint angle below.
    if (w.local.size() <= static_cast<std::size_t>(kMaxRigidityMarkers)) {
      const ClusterRigidity cr = assessMarkerRigidity(sub, w.local, 0, S - 1);
      if (cr.assessed && !cr.nonRigid.empty()) {
        if (cr.core.size() < 3) continue;
        w.local = cr.core;
        std::sort(w.local.begin(), w.local.end());
      }
    }
    // Poses (and the collinearity test) on at most 64 markers: the most visible ones.
    std::vector<int> poseMarkers = w.local;
    if (static_cast<int>(poseMarkers.size()) > kMaxPoseMarkers) {
      std::stable_sort(poseMarkers.begin(), poseMarkers.end(),
                       [&](int x, int y) { return visCount[cand[x]] > visCount[cand[y]]; });
      poseMarkers.resize(kMaxPoseMarkers);
      std::sort(poseMarkers.begin(), poseMarkers.end());
    }
    w.poses = estimatePoses(sub, poseMarkers);
    if (w.poses.status == Status::Collinear) continue;
    Cluster& cl = w.cluster;
    for (int c : w.local) cl.markers.push_back(cand[c]);
    cl.rigidityMm = 0;
    for (std::size_t x = 0; x < w.local.size(); ++x)
      for (std::size_t y = x + 1; y < w.local.size(); ++y)
        cl.rigidityMm = std::max(cl.rigidityMm, D[static_cast<std::size_t>(w.local[x]) * C + w.local[y]]);
    int framesWith3 = 0;
    for (int s = 0; s < S; ++s) {
      int n = 0;
      for (int c : w.local) n += vis[static_cast<std::size_t>(c) * S + s];
      framesWith3 += n >= 3;
    }
    cl.visibleFraction = static_cast<double>(framesWith3) / S;
    cl.subject = subj[w.local.front()];
    cl.labRotationDeg = w.poses.status == Status::Ok ? labRotationRange(w.poses) : 0.0;
    {
      double ss = 0;
      long long n = 0;
      for (int c : w.local) {
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        int k = 0;
        const double* pc = &pos[static_cast<std::size_t>(c) * S * 3];
        for (int s = 0; s < S; ++s)
          if (vis[static_cast<std::size_t>(c) * S + s]) { mean += Eigen::Vector3d(pc[s], pc[S + s], pc[2 * S + s]); ++k; }
        if (k == 0) continue;
        mean /= k;
        for (int s = 0; s < S; ++s)
          if (vis[static_cast<std::size_t>(c) * S + s]) {
            ss += (Eigen::Vector3d(pc[s], pc[S + s], pc[2 * S + s]) - mean).squaredNorm();
            ++n;
          }
      }
      cl.labMotionMm = n > 0 ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
    }
    cl.part = partOfMarkers(trial, cl.markers);
    cl.side = sideOfMarkers(trial, cl.markers);
    // A still cluster (markers that do not move in the lab: the upper body of a seated knee
    // trial, a calibration object) is not a body segment of the joint: its markers are set aside.
    if (cl.labMotionMm < kStillMm && cl.labRotationDeg < kStillDeg) {
      out.stillMarkers.insert(out.stillMarkers.end(), cl.markers.begin(), cl.markers.end());
      continue;
    }
    work.push_back(std::move(w));
  }
  std::sort(out.stillMarkers.begin(), out.stillMarkers.end());
  std::stable_sort(work.begin(), work.end(), [](const Work& x, const Work& y) {
    if (x.cluster.markers.size() != y.cluster.markers.size()) return x.cluster.markers.size() > y.cluster.markers.size();
    return x.cluster.markers.front() < y.cluster.markers.front();
  });
  for (const Work& w : work) out.clusters.push_back(w.cluster);
  const int K = static_cast<int>(work.size());
  if (K < 2)
    return fail("no two rigid clusters found (" + std::to_string(K) + " moving cluster" + (K == 1 ? "" : "s") +
                " of >= 3 markers whose distances vary by less than " + fmt(thr0) + " mm SD" +
                (out.stillMarkers.empty() ? std::string()
                                          : "; " + std::to_string(out.stillMarkers.size()) +
                                                " markers stand still in the lab and are not a body segment") + ")");

  // ---- 3. the pair: a joint, plausible anatomy, the largest relative rotation ----------------
  // The joint the user or the file name asks for, if any.
  const JointName wantedJoint = options.joint != JointName::Unknown ? options.joint : jointFromFileName(options.fileName);
  const Side wantedSide = options.side != Side::Unknown ? options.side : sideFromFileName(options.fileName);
  // Anatomy of a pair from the clusters' labels: 2 = pelvis -> thigh or thigh -> shank of one side
  // (and of the wanted joint and side when they are known), 1 = such a pair of another joint or
  // side than the wanted one, 0 = labels name no such pair. `proximalFirst` orders the pair.
  auto anatomyOf = [&](const Cluster& x, const Cluster& y, bool& xProximal, JointName& joint) {
    joint = JointName::Unknown;
    // A thigh: the labels' majority, or (for a hip) a whole straight leg whose thigh and shank
    // markers moved as one (>= 2 thigh markers, no pelvis marker).
    auto is = [&](const Cluster& c, BodyPart p) {
      if (c.part == p) return true;
      if (p != BodyPart::Thigh || c.part != BodyPart::Shank) return false;
      int thigh = 0;
      for (int m : c.markers) {
        const BodyPart q = readLabel(trial.labels[static_cast<std::size_t>(m)]).part;
        if (q == BodyPart::Pelvis) return false;
        thigh += q == BodyPart::Thigh;
      }
      return thigh >= 2 && ((&c == &x && y.part == BodyPart::Pelvis) || (&c == &y && x.part == BodyPart::Pelvis));
    };
    if (is(x, BodyPart::Pelvis) && is(y, BodyPart::Thigh)) { xProximal = true; joint = JointName::Hip; }
    else if (is(y, BodyPart::Pelvis) && is(x, BodyPart::Thigh)) { xProximal = false; joint = JointName::Hip; }
    else if (is(x, BodyPart::Thigh) && is(y, BodyPart::Shank)) { xProximal = true; joint = JointName::Knee; }
    else if (is(y, BodyPart::Thigh) && is(x, BodyPart::Shank)) { xProximal = false; joint = JointName::Knee; }
    else return 0;
    // One limb: the thigh and the shank of one side (a pelvis carries both sides).
    const Side limb = joint == JointName::Hip ? (xProximal ? y.side : x.side) : x.side;
    if (joint == JointName::Knee && x.side != Side::Unknown && y.side != Side::Unknown && x.side != y.side) return 0;
    if (wantedJoint != JointName::Unknown && joint != wantedJoint) return 1;
    if (wantedSide != Side::Unknown && limb != Side::Unknown && limb != wantedSide) return 1;
    return 2;
  };
  int bestRef = -1, bestMov = -1;
  double bestRom = -1;
  std::size_t bestSize = 0;
  int eligiblePairs = 0;
  bool bestJointLike = false;
  int bestAnatomy = -1;
  JointFit bestFit;
  JointData jd;
  for (int a = 0; a < K; ++a) {
    if (work[a].poses.status != Status::Ok || work[a].cluster.visibleFraction < minVis) continue;
    for (int b = a + 1; b < K; ++b) {
      if (work[b].poses.status != Status::Ok || work[b].cluster.visibleFraction < minVis) continue;
      // Reference: the proximal segment when the labels say which; else the one whose lab
      // orientation varies less.
      int r = a, m = b;
      bool aProximal = false;
      JointName pairJoint = JointName::Unknown;
      const int anatomy = anatomyOf(work[a].cluster, work[b].cluster, aProximal, pairJoint);
      if (anatomy > 0) {
        if (!aProximal) std::swap(r, m);
      } else if (work[b].cluster.labRotationDeg < work[a].cluster.labRotationDeg) {
        std::swap(r, m);
      }
      if (!(pairPoses(sub, work[r].poses, work[m].poses, kMinCommonFrames, jd) < kMaxCentroidDistanceMm)) continue;
      ++eligiblePairs;
      double rom = motionRange(jd).primaryDeg;
      if (!std::isfinite(rom)) rom = 0;
      const JointFit jf = fitJoint(jd, work[r].poses, work[m].poses);
      const bool jointLike = rom > kMinRelativeRomDeg && jf.rmsMm <= options.maxJointResidualMm &&
                             std::max(jf.refGapMm, jf.movGapMm) <= options.maxJointGapMm;
      const std::size_t size = work[r].cluster.markers.size() + work[m].cluster.markers.size();
      // The most plausible anatomy first (only for pairs that rotate, > 5 deg), then joint-like
      // pairs, then the larger range (0.5 deg ties: more markers).
      const int anat = rom > kMinRelativeRomDeg ? anatomy : 0;
      bool better = bestRef < 0 || anat > bestAnatomy;
      if (!better && anat == bestAnatomy) {
        if (jointLike != bestJointLike) better = jointLike;
        else better = rom > bestRom + kRomTieDeg || (rom >= bestRom - kRomTieDeg && size > bestSize);
      }
      if (better) {
        bestRef = r;
        bestMov = m;
        bestRom = rom;
        bestSize = size;
        bestJointLike = jointLike;
        bestAnatomy = anat;
        bestFit = jf;
      }
    }
  }
  if (eligiblePairs == 0)
    return fail("no two rigid clusters are visible in enough frames within " + fmt(kMaxCentroidDistanceMm, 0) +
                " mm of each other (" + std::to_string(K) + " clusters found)");
  if (!(bestRom > kMinRelativeRomDeg))
    return fail("no pair of rigid clusters rotates more than " + fmt(kMinRelativeRomDeg, 0) +
                " deg relative to each other (largest " + fmt(bestRom) + " deg)");
  // The chosen pair against its own joint angle: markers that slide with it leave their
  // cluster (when >= 3 markers remain).
  if (pairPoses(sub, work[bestRef].poses, work[bestMov].poses, kMinCommonFrames, jd) < kMaxCentroidDistanceMm) {
    const MotionRange mr = motionRange(jd);
    std::vector<double> angle(static_cast<std::size_t>(S), std::numeric_limits<double>::quiet_NaN());
    for (std::size_t k = 0; k < mr.angleDeg.size() && k < jd.frames.size(); ++k)
      angle[static_cast<std::size_t>(jd.frames[k])] = mr.angleDeg[k];
    for (int w : {bestRef, bestMov}) {
      if (work[w].local.size() > static_cast<std::size_t>(kMaxRigidityMarkers)) continue;
      const ClusterRigidity cr = assessMarkerRigidity(sub, work[w].local, 0, S - 1, &angle);
      if (!cr.assessed || cr.nonRigid.empty() || cr.core.size() < 3) continue;
      std::vector<int> keep = cr.core;
      std::sort(keep.begin(), keep.end());
      work[w].local = keep;
      Cluster& cl = out.clusters[static_cast<std::size_t>(w)];
      cl.markers.clear();
      for (int c : keep) cl.markers.push_back(cand[c]);
      cl.rigidityMm = 0;
      for (std::size_t x = 0; x < keep.size(); ++x)
        for (std::size_t y = x + 1; y < keep.size(); ++y)
          cl.rigidityMm = std::max(cl.rigidityMm, D[static_cast<std::size_t>(keep[x]) * C + keep[y]]);
      work[w].cluster = cl;
    }
  }
  // Side, joint and the default method of the chosen pair.
  {
    const Cluster& cr = out.clusters[static_cast<std::size_t>(bestRef)];
    const Cluster& cm = out.clusters[static_cast<std::size_t>(bestMov)];
    bool refProximal = false;
    JointName pj = JointName::Unknown;
    out.anatomical = anatomyOf(cr, cm, refProximal, pj) > 0;
    if (options.side != Side::Unknown) { out.side = options.side; out.sideSource = "user"; }
    else if ((out.side = cm.side != Side::Unknown ? cm.side : cr.side) != Side::Unknown) out.sideSource = "labels";
    else if ((out.side = sideFromFileName(options.fileName)) != Side::Unknown) out.sideSource = "file-name";
    if (options.joint != JointName::Unknown) { out.joint = options.joint; out.jointSource = "user"; }
    else if (out.anatomical) { out.joint = pj; out.jointSource = "labels"; }
    else if ((out.joint = jointFromFileName(options.fileName)) != JointName::Unknown) out.jointSource = "file-name";
    if (out.joint == JointName::Hip) out.defaultMethod = "score";
    else if (out.joint == JointName::Knee) out.defaultMethod = "sara";
    else {
      // No joint named: the hinge-or-ball reading of the pair's motion (joint_reading.h).
      const JointData pair = makeJointData(sub, work[bestRef].poses, work[bestMov].poses, false);
      const JointReading reading = readJoint(pair, allFrames(pair));
      out.defaultMethod = reading.valid && reading.kind == JointKind::Ball ? "score" : "sara";
    }
    if (out.joint != JointName::Hip && out.side != Side::Unknown) out.landmarks = proposeLandmarks(trial, out.side);
  }
  // Confirmation on every frame (the clustering used the sampled ones).
  std::string unconfirmed;
  for (int w : {bestRef, bestMov}) {
    Cluster& cl = out.clusters[static_cast<std::size_t>(w)];
    // The cluster's markers are gathered a block of frames at a time, so that the pair loops
    // read them in order rather than two far-apart samples of every frame per pair; each pair's
    // sums run over the frames in order, as one pass would.
    constexpr int kBlock = 2048;
    const std::size_t K = cl.markers.size(), P = K * (K - 1) / 2;
    std::vector<DistanceSums> sums(P);
    std::vector<double> xyz(static_cast<std::size_t>(kBlock) * K * 3), d(kBlock);  // per marker: x, y, z apart
    std::vector<std::uint8_t> vis(static_cast<std::size_t>(kBlock) * K);
    for (int f0 = 0; f0 < F; f0 += kBlock) {
      const int nf = std::min(kBlock, F - f0);
      for (int j = 0; j < nf; ++j)
        for (std::size_t k = 0; k < K; ++k) {
          const double* p = &trial.xyz[(static_cast<std::size_t>(f0 + j) * M + cl.markers[k]) * 3];
          double* q = &xyz[k * 3 * nf];
          q[j] = p[0]; q[nf + j] = p[1]; q[2 * nf + j] = p[2];
          vis[k * nf + j] = trial.visible(f0 + j, cl.markers[k]);
        }
      std::size_t pr = 0;
      for (std::size_t x = 0; x < K; ++x)
        for (std::size_t y = x + 1; y < K; ++y, ++pr) {
          distances(&xyz[x * 3 * nf], &xyz[y * 3 * nf], nf, d.data());
          sums[pr].add(d.data(), &vis[x * nf], &vis[y * nf], nf);
        }
    }
    double worst = 0;
    for (const DistanceSums& ps : sums) {
      const int n = ps.n;
      if (n > 1) worst = std::max(worst, std::sqrt(std::max(0.0, (ps.sum2 - ps.sum * ps.sum / n) / (n - 1))));
    }
    cl.confirmedRigidityMm = worst;
    if (worst > 1.5 * thrExt)
      unconfirmed += std::string(unconfirmed.empty() ? "" : "; ") + (w == bestRef ? "reference" : "moving") +
                     " cluster's distances vary by " + fmt(worst) + " mm SD over all frames";
  }
  out.ok = true;
  out.reference = bestRef;
  out.moving = bestMov;
  out.relativeRomDeg = bestRom;
  out.jointLike = bestJointLike;
  out.jointResidualMm = bestFit.rmsMm;
  out.jointGapMm = std::max(bestFit.refGapMm, bestFit.movGapMm);
  out.message = "reference " + std::to_string(work[bestRef].cluster.markers.size()) + " markers, moving " +
                std::to_string(work[bestMov].cluster.markers.size()) + " markers, relative rotation " +
                fmt(bestRom) + " deg" +
                (bestJointLike ? ", joint residual " + fmt(out.jointResidualMm) + " mm"
                               : "; no pair of clusters behaves like a joint (residual <= " +
                                     fmt(options.maxJointResidualMm) + " mm, centre within " +
                                     fmt(options.maxJointGapMm, 0) + " mm of both), so this is only the pair "
                                     "that rotates most");
  if (out.joint != JointName::Unknown || out.side != Side::Unknown)
    out.message += std::string("; ") + (out.side != Side::Unknown ? sideName(out.side) : "side unknown") + " " +
                   (out.joint != JointName::Unknown ? jointName(out.joint) : "joint");
  out.message += ", default method " + out.defaultMethod;
  if (!unconfirmed.empty()) out.message += "; not confirmed on all frames: " + unconfirmed;
  return out;
}

}  // namespace jointfit
