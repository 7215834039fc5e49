#include "analysis/segments.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "analysis/plausibility.h"
#include "analysis/prior.h"
#include "estimators/estimators.h"
#include "estimators/joint_data.h"
#include "estimators/joint_reading.h"
#include "pose/marker_rigidity.h"
#include "pose/pose.h"
#include "util/format.h"
#include "util/statistics.h"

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
// Phase 2 of the linkage, for the markers left over: a segment under large skin artefact.
constexpr double kOrphanSdMm = 15.0;
constexpr double kOrphanSeparation = 1.5;
// Still clusters (2.): markers that stay within kStillMm RMS of their mean lab position and turn
// less than kStillDeg are not a moving body segment.
constexpr double kStillMm = 8.0;
constexpr double kStillDeg = 5.0;
// A label group (markers whose labels name one body part of one side) is one segment; a marker
// leaves it only when it is loose (withoutLooseMarkers): it moves against the group far more than
// the group's markers move against each other (a thigh's skin moves 5-20 mm, Cappozzo et al.
// 1996; the ordinary per-marker rule, made for the noise of rigid clusters, would split it).
constexpr double kLooseMinMm = 3.0;  // and kLooseFactor, analysis/plausibility.h
// The joint residual against what the two clusters' own deformation explains: the limits of
// analysis/plausibility.h (kResidualFactor, kResidualFloorMm).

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
  Eigen::Vector3d refPoint = Eigen::Vector3d::Zero(), movPoint = Eigen::Vector3d::Zero();  // local frames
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
  out.refPoint = cr;
  out.movPoint = cm;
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

namespace {

// ---- 1. pair statistics ------------------------------------------------------------------------
// The sampled frames, the usable markers and the distance SD of every pair of them.
struct PairStats {
  int S = 0;                       // sampled frames
  std::vector<int> sampled;        // trial frame of each sample
  std::vector<int> visCount;       // per trial marker: samples where it is visible
  std::vector<int> cand;           // candidate index -> trial marker index
  int minCommon = 0;
  std::vector<double> pos;         // marker-major: per candidate S x, S y, S z
  std::vector<std::uint8_t> vis;   // per candidate S flags
  std::vector<std::string> subj;   // per candidate
  std::vector<double> D;           // C x C distance SDs, +inf when unknown or across subjects
  double noiseMm = 0;
  int C() const { return static_cast<int>(cand.size()); }
  double d(int i, int j) const { return D[static_cast<std::size_t>(i) * cand.size() + j]; }
};

// Fills `ps`; returns "" or why no statistics could be made.
std::string pairStatistics(const Trial& trial, const SegmentOptions& options, double minVis, PairStats& ps) {
  const int F = trial.frames, M = trial.markers;
  // Frames sampled evenly; if the usable markers are so many that the pair statistics would
  // exceed kPairFrameBudget distance evaluations, fewer frames are sampled (a second pass).
  int S = std::max(1, std::min(F, options.maxFrames));
  int anyVisible = 0;
  for (int pass = 0; pass < 2; ++pass) {
    ps.sampled.resize(S);
    for (int i = 0; i < S; ++i)
      ps.sampled[i] = S == 1 ? 0 : static_cast<int>((static_cast<long long>(i) * (F - 1)) / (S - 1));
    ps.visCount.assign(M, 0);
    for (int s = 0; s < S; ++s)
      for (int m = 0; m < M; ++m) ps.visCount[m] += trial.visible(ps.sampled[s], m);
    ps.minCommon = std::max(kMinCommonFrames, static_cast<int>(std::ceil(minVis * S - 1e-9)));
    ps.cand.clear();
    anyVisible = 0;
    for (int m = 0; m < M; ++m) {
      anyVisible += ps.visCount[m] > 0;
      if (ps.visCount[m] >= ps.minCommon) ps.cand.push_back(m);
    }
    const double pairs = 0.5 * static_cast<double>(ps.cand.size()) * (static_cast<double>(ps.cand.size()) - 1);
    if (pass > 0 || pairs * S <= kPairFrameBudget) break;
    S = std::max(std::min(S, 4 * kMinCommonFrames), static_cast<int>(kPairFrameBudget / pairs));
  }
  ps.S = S;
  if (anyVisible == 0) return "no marker is visible in any frame (all samples missing)";
  if (S < kMinCommonFrames)
    return "too few frames (" + std::to_string(S) + "): the rigidity statistics need at least " +
           std::to_string(kMinCommonFrames);
  const int C = ps.C();
  if (C < 6)
    return "fewer than 6 markers are visible in enough frames (" + std::to_string(C) + " visible in at least " +
           std::to_string(ps.minCommon) + " of " + std::to_string(S) + " sampled frames)";
  if (C > kMaxCandidates)
    return "too many markers (" + std::to_string(C) + ") for an automatic segment suggestion (limit " +
           std::to_string(kMaxCandidates) + ")";

  // Marker-major copy of the sampled positions (x, y and z apart: the distance loops vectorise),
  // and visibility.
  ps.pos.assign(static_cast<std::size_t>(C) * S * 3, 0.0);
  ps.vis.assign(static_cast<std::size_t>(C) * S, 0);
  for (int c = 0; c < C; ++c)
    for (int s = 0; s < S; ++s) {
      const std::size_t k = static_cast<std::size_t>(c) * S + s;
      ps.vis[k] = trial.visible(ps.sampled[s], ps.cand[c]);
      const double* p = &trial.xyz[(static_cast<std::size_t>(ps.sampled[s]) * M + ps.cand[c]) * 3];
      double* q = &ps.pos[static_cast<std::size_t>(c) * S * 3];
      q[s] = p[0]; q[S + s] = p[1]; q[2 * S + s] = p[2];
    }
  std::vector<double> dist(static_cast<std::size_t>(S));
  ps.subj.assign(C, "");
  for (int c = 0; c < C; ++c)
    ps.subj[c] = static_cast<std::size_t>(ps.cand[c]) < trial.labels.size() ? labelSubject(trial.labels[ps.cand[c]]) : "";
  ps.D.assign(static_cast<std::size_t>(C) * C, kInf);
  for (int i = 0; i < C; ++i) {
    const double* pi = &ps.pos[static_cast<std::size_t>(i) * S * 3];
    const std::uint8_t* vi = &ps.vis[static_cast<std::size_t>(i) * S];
    for (int j = i + 1; j < C; ++j) {
      if (ps.subj[i] != ps.subj[j]) continue;
      const double* pj = &ps.pos[static_cast<std::size_t>(j) * S * 3];
      const std::uint8_t* vj = &ps.vis[static_cast<std::size_t>(j) * S];
      distances(pi, pj, S, dist.data());
      DistanceSums ds;
      ds.add(dist.data(), vi, vj, S);
      const int n = ds.n;
      if (n < ps.minCommon) continue;
      const double var = (ds.sum2 - ds.sum * ds.sum / n) / (n - 1);
      const double sd = std::sqrt(std::max(0.0, var));
      if (std::isfinite(sd)) ps.D[static_cast<std::size_t>(i) * C + j] = ps.D[static_cast<std::size_t>(j) * C + i] = sd;
    }
  }
  // The trial's noise: the median over markers of the second-smallest distance SD (a marker with
  // two rigid neighbours, the smallest cluster).
  std::vector<double> second;
  for (int i = 0; i < C; ++i) {
    double a = kInf, b = kInf;
    for (int j = 0; j < C; ++j) {
      const double v = ps.d(i, j);
      if (j == i || !(v < kInf)) continue;
      if (v < a) { b = a; a = v; } else if (v < b) b = v;
    }
    if (b < kInf) second.push_back(b);
  }
  std::vector<double> scratch;
  if (!second.empty()) ps.noiseMm = upperMedian(second, scratch);
  return "";
}

// ---- 2a. label groups --------------------------------------------------------------------------
// Markers whose labels name one body part (of one side, for the limbs; of one subject) form one
// group. Bony landmarks (the epicondyles) are left out of a group that keeps >= 3 other markers:
// they are landmarks for the axis, not tracking markers (they slide under the skin with the joint
// angle). A group of < 3 markers is no segment by itself: its markers go to the linkage.
// `inGroup[c]` marks the candidates a group (or a group's landmark) took.
std::vector<std::vector<int>> labelGroups(const Trial& trial, const PairStats& ps, std::vector<std::uint8_t>& inGroup) {
  const int C = ps.C();
  inGroup.assign(C, 0);
  std::vector<std::string> keys;
  std::vector<std::vector<int>> groups, landmarks;
  for (int c = 0; c < C; ++c) {
    const int m = ps.cand[c];
    if (static_cast<std::size_t>(m) >= trial.labels.size()) continue;
    const LabelReading L = readLabel(trial.labels[static_cast<std::size_t>(m)]);
    if (L.part == BodyPart::Other) continue;
    const bool midline = L.part == BodyPart::Pelvis || L.part == BodyPart::Trunk || L.part == BodyPart::Head;
    const std::string key = ps.subj[c] + "|" + bodyPartName(L.part) + "|" + (midline ? "" : sideName(L.side));
    std::size_t g = std::find(keys.begin(), keys.end(), key) - keys.begin();
    if (g == keys.size()) {
      keys.push_back(key);
      groups.emplace_back();
      landmarks.emplace_back();
    }
    (isLandmarkStem(L.stem) ? landmarks[g] : groups[g]).push_back(c);
  }
  std::vector<std::vector<int>> out;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    std::vector<int> members = groups[g];
    if (members.size() < 3) members.insert(members.end(), landmarks[g].begin(), landmarks[g].end());
    else
      for (int c : landmarks[g]) inGroup[c] = 1;  // a landmark: in no cluster
    if (members.size() < 3) continue;
    std::sort(members.begin(), members.end());
    for (int c : members) inGroup[c] = 1;
    out.push_back(std::move(members));
  }
  return out;
}

std::vector<int> withoutLooseMarkers(const PairStats& ps, std::vector<int> local);

// ---- 2b. complete-linkage grouping of the markers no label places ------------------------------
std::vector<std::vector<int>> linkage(const PairStats& ps, const std::vector<std::uint8_t>& taken, double thr0,
                                      double thrExt) {
  const int C = ps.C();
  std::vector<double> G = ps.D;  // group-to-group worst SD, indexed by the group's first candidate
  std::vector<std::vector<int>> members(C);
  std::vector<std::uint8_t> active(C, 1);
  for (int c = 0; c < C; ++c) {
    members[c] = {c};
    if (taken[c]) active[c] = 0;
  }
  std::vector<int> nn(C, -1);
  std::vector<double> nnd(C, kInf);
  auto refreshNn = [&](int i) {
    nn[i] = -1;
    nnd[i] = kInf;
    const double* row = &G[static_cast<std::size_t>(i) * C];
    for (int j = 0; j < C; ++j)
      if (j != i && active[j] && row[j] < nnd[i]) { nnd[i] = row[j]; nn[i] = j; }
  };
  // The smallest over the other active groups k (not those `skip` marks) of the merged group's
  // worst pair SD to k: how far the group a + b would stay from the rest.
  auto separation = [&](int a, int b, const std::vector<std::uint8_t>* skip) {
    double sep = kInf;
    for (int k = 0; k < C; ++k)
      if (active[k] && k != a && k != b && !(skip && (*skip)[k]))
        sep = std::min(sep, std::max(G[static_cast<std::size_t>(a) * C + k], G[static_cast<std::size_t>(b) * C + k]));
    return sep;
  };
  // Group b into group a (complete linkage: a's worst pair SD to every other group).
  auto merge = [&](int a, int b) {
    for (int k = 0; k < C; ++k) {
      if (!active[k] || k == a || k == b) continue;
      const double v = std::max(G[static_cast<std::size_t>(a) * C + k], G[static_cast<std::size_t>(b) * C + k]);
      G[static_cast<std::size_t>(a) * C + k] = G[static_cast<std::size_t>(k) * C + a] = v;
    }
    active[b] = 0;
    members[a].insert(members[a].end(), members[b].begin(), members[b].end());
    members[b].clear();
  };
  for (int i = 0; i < C; ++i) refreshNn(i);
  for (;;) {
    int best = -1;
    double bestD = thrExt;
    for (int i = 0; i < C; ++i)
      if (active[i] && nn[i] >= 0 && nnd[i] < bestD) { bestD = nnd[i]; best = i; }
    if (best < 0) break;
    const int a = std::min(best, nn[best]), b = std::max(best, nn[best]);
    // Above the noise threshold: merge only a group that stays well apart from the rest.
    if (bestD >= thr0 && separation(a, b, nullptr) < kSeparation * bestD) {
      G[static_cast<std::size_t>(a) * C + b] = G[static_cast<std::size_t>(b) * C + a] = kInf;
      refreshNn(a);
      refreshNn(b);
      continue;
    }
    merge(a, b);
    refreshNn(a);
    for (int k = 0; k < C; ++k)
      if (active[k] && k != a && (nn[k] == a || nn[k] == b)) refreshNn(k);
  }
  // Phase 2, the markers left over (groups of < 3): a limb segment whose skin moves by more than
  // the 8 mm above (a thigh during hip motion, its distances varying by 5-20 mm) still moves with
  // itself far more than against its neighbours. Left-over groups merge with each other while the
  // merged group's worst pair SD is below kOrphanSdMm and every cluster already formed is
  // kOrphanSeparation times farther from it; never with such a cluster.
  // Group x's complete-linkage SD to every other active group, from the pair SDs.
  auto linkFromPairs = [&](int x) {
    for (int y = 0; y < C; ++y) {
      if (y == x || !active[y]) continue;
      double w = 0;
      for (int i : members[x])
        for (int j : members[y]) w = std::max(w, ps.d(i, j));
      G[static_cast<std::size_t>(x) * C + y] = G[static_cast<std::size_t>(y) * C + x] = w;
    }
  };
  // A group of >= 4 first gives up its loose markers (withoutLooseMarkers): a thigh marker that a
  // nearly straight leg's shank group took in phase 1 deforms against it, and goes back.
  for (int g = 0; g < C; ++g) {
    if (!active[g] || members[g].size() < 4) continue;
    const std::vector<int> kept = withoutLooseMarkers(ps, members[g]);
    if (kept.size() == members[g].size()) continue;
    std::vector<int> loose;
    for (int c : members[g])
      if (std::find(kept.begin(), kept.end(), c) == kept.end()) loose.push_back(c);
    members[g] = kept;
    // Each loose marker becomes a group of its own, in a free slot (a group merged away).
    int slot = 0;
    for (int c : loose) {
      while (slot < C && (active[slot] || !members[slot].empty() || taken[slot])) ++slot;
      if (slot == C) break;
      members[slot] = {c};
      active[slot] = 1;
    }
    linkFromPairs(g);
  }
  std::vector<std::uint8_t> orphan(C, 0);
  for (int g = 0; g < C; ++g) orphan[g] = active[g] && members[g].size() < 3;
  // A refused phase-1 merge left its pair at +inf: the left-over groups' distances are taken
  // afresh from the pair SDs.
  for (int x = 0; x < C; ++x)
    if (orphan[x]) linkFromPairs(x);
  for (;;) {
    int a = -1, b = -1;
    double bestD = kOrphanSdMm;
    for (int i = 0; i < C; ++i) {
      if (!active[i] || !orphan[i]) continue;
      for (int j = i + 1; j < C; ++j) {
        const double d = G[static_cast<std::size_t>(i) * C + j];
        if (active[j] && orphan[j] && d < bestD) { bestD = d; a = i; b = j; }
      }
    }
    if (a < 0) break;
    // Apart from the clusters already formed (the other left-over markers may be of this segment).
    if (separation(a, b, &orphan) < kOrphanSeparation * bestD) {
      G[static_cast<std::size_t>(a) * C + b] = G[static_cast<std::size_t>(b) * C + a] = kInf;
      continue;
    }
    merge(a, b);
  }
  std::vector<std::vector<int>> out;
  for (int g = 0; g < C; ++g)
    if (active[g] && members[g].size() >= 3) {
      std::sort(members[g].begin(), members[g].end());
      out.push_back(members[g]);
    }
  return out;
}

// Loose markers of a label group: a marker whose median distance SD to the group's other markers
// exceeds kLooseFactor times the median pair SD among those others (and kLooseMinMm) moves
// against the group, not with it (a sacral marker on the lumbar skin, a marker come off); the
// worst such marker leaves, and the test is repeated while >= 4 markers remain. Skin artefact
// that deforms the whole group (a thigh, 5-20 mm) raises every pair alike and removes none.
std::vector<int> withoutLooseMarkers(const PairStats& ps, std::vector<int> local) {
  std::vector<double> v, scratch;
  while (local.size() >= 4) {
    int worst = -1;
    double worstRatio = 0;
    for (std::size_t x = 0; x < local.size(); ++x) {
      v.clear();
      for (std::size_t y = 0; y < local.size(); ++y)
        if (y != x) v.push_back(ps.d(local[x], local[y]));
      const double own = upperMedian(v, scratch);
      v.clear();
      for (std::size_t y = 0; y < local.size(); ++y)
        for (std::size_t z = y + 1; z < local.size(); ++z)
          if (y != x && z != x) v.push_back(ps.d(local[y], local[z]));
      const double others = std::max(upperMedian(v, scratch), ps.noiseMm);
      const double ratio = own / std::max(others, 1e-9);
      if (own > kLooseMinMm && ratio > kLooseFactor && ratio > worstRatio) {
        worstRatio = ratio;
        worst = static_cast<int>(x);
      }
    }
    if (worst < 0) break;
    local.erase(local.begin() + worst);
  }
  return local;
}

struct Work {
  Cluster cluster;
  std::vector<int> local;  // candidate indices, ascending
  SegmentPoses poses;
  bool labelled = false;   // a label group
};

double worstPairSd(const PairStats& ps, const std::vector<int>& local) {
  double worst = 0;
  for (std::size_t x = 0; x < local.size(); ++x)
    for (std::size_t y = x + 1; y < local.size(); ++y) worst = std::max(worst, ps.d(local[x], local[y]));
  return worst;
}

// RMS distance of a cluster's markers from their mean lab position over the sampled frames (mm).
double labMotion(const PairStats& ps, const std::vector<int>& local) {
  const int S = ps.S;
  double ss = 0;
  long long n = 0;
  for (int c : local) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    int k = 0;
    const double* pc = &ps.pos[static_cast<std::size_t>(c) * S * 3];
    const std::uint8_t* vc = &ps.vis[static_cast<std::size_t>(c) * S];
    for (int s = 0; s < S; ++s)
      if (vc[s]) { mean += Eigen::Vector3d(pc[s], pc[S + s], pc[2 * S + s]); ++k; }
    if (k == 0) continue;
    mean /= k;
    for (int s = 0; s < S; ++s)
      if (vc[s]) {
        ss += (Eigen::Vector3d(pc[s], pc[S + s], pc[2 * S + s]) - mean).squaredNorm();
        ++n;
      }
  }
  return n > 0 ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
}

// One group -> a cluster with its poses, or false (collinear, too few rigid markers).
bool makeCluster(const Trial& trial, const Trial& sub, const PairStats& ps, std::vector<int> local, bool labelled,
                 double noiseThresholdMm, Work& w) {
  w = Work();
  w.labelled = labelled;
  w.local = std::move(local);
  // A label group loses only its loose markers. Another cluster of rigid markers (worst pair SD
  // below the noise threshold) gets the per-marker rigidity test (pose/marker_rigidity.h) without a joint angle (none is known yet): markers far less
  // rigid than their cluster's noise leave it; the chosen pair is tested again against its joint
  // angle later.
  // A cluster the linkage merged above the noise threshold (skin artefact: every marker moves)
  // is treated the same way, since the per-marker test's noise model (independent noise about
  // a rigid core) does not hold there.
  w.local = withoutLooseMarkers(ps, w.local);
  if (!labelled && worstPairSd(ps, w.local) < noiseThresholdMm &&
      w.local.size() <= static_cast<std::size_t>(kMaxRigidityMarkers)) {
    const ClusterRigidity cr = assessMarkerRigidity(sub, w.local, 0, ps.S - 1);
    if (cr.assessed && !cr.nonRigid.empty()) {
      if (cr.core.size() < 3) return false;
      w.local = cr.core;
      std::sort(w.local.begin(), w.local.end());
    }
  }
  // Poses (and the collinearity test) on at most 64 markers: the most visible ones.
  std::vector<int> poseMarkers = w.local;
  if (static_cast<int>(poseMarkers.size()) > kMaxPoseMarkers) {
    std::stable_sort(poseMarkers.begin(), poseMarkers.end(),
                     [&](int x, int y) { return ps.visCount[ps.cand[x]] > ps.visCount[ps.cand[y]]; });
    poseMarkers.resize(kMaxPoseMarkers);
    std::sort(poseMarkers.begin(), poseMarkers.end());
  }
  w.poses = estimatePoses(sub, poseMarkers);
  if (w.poses.status == Status::Collinear) return false;
  Cluster& cl = w.cluster;
  for (int c : w.local) cl.markers.push_back(ps.cand[c]);
  cl.rigidityMm = worstPairSd(ps, w.local);
  int framesWith3 = 0;
  for (int s = 0; s < ps.S; ++s) {
    int n = 0;
    for (int c : w.local) n += ps.vis[static_cast<std::size_t>(c) * ps.S + s];
    framesWith3 += n >= 3;
  }
  cl.visibleFraction = static_cast<double>(framesWith3) / ps.S;
  cl.subject = ps.subj[w.local.front()];
  cl.labRotationDeg = w.poses.status == Status::Ok ? labRotationRange(w.poses) : 0.0;
  cl.labMotionMm = labMotion(ps, w.local);
  cl.part = partOfMarkers(trial, cl.markers);
  cl.side = sideOfMarkers(trial, cl.markers);
  cl.labelled = labelled;
  return true;
}

// ---- 3. the pair -------------------------------------------------------------------------------
// What the clusters' own deformation explains of a joint residual (analysis/plausibility.h).
double explainedResidual(const Cluster& a, const SegmentPoses& pa, const Eigen::Vector3d& pointA, const Cluster& b,
                         const SegmentPoses& pb, const Eigen::Vector3d& pointB) {
  return std::sqrt(explainedResidualTerm(pa.shapeLocal, std::max(a.rigidityMm, pa.noiseMm), pointA) +
                   explainedResidualTerm(pb.shapeLocal, std::max(b.rigidityMm, pb.noiseMm), pointB));
}

// Anatomy of a pair from the clusters' labels. Named parts: adjacent parts of one limb form
// their joint (`joint`, `xProximal`); other named pairs are no joint (`refusal` says why).
// rank: 2 = a joint of the wanted joint and side (or none wanted), 1 = a joint of another one,
// 0 = labels name no joint for the pair (one or both unnamed), -1 = refused.
struct PairAnatomy {
  int rank = 0;
  bool xProximal = true;
  JointName joint = JointName::Unknown;
  std::string refusal;
};
PairAnatomy anatomyOf(const Cluster& x, const Cluster& y, JointName wantedJoint, Side wantedSide) {
  PairAnatomy pa;
  if (x.part == BodyPart::Other || y.part == BodyPart::Other) return pa;
  pa.joint = adjacentJoint(x.part, y.part, pa.xProximal);
  const std::string both = std::string(bodyPartName(x.part)) + " and " + bodyPartName(y.part);
  if (pa.joint == JointName::Unknown) {
    pa.rank = -1;
    pa.refusal = both + (x.part == y.part ? " are the same body part on two sides" : " are not adjacent segments");
    return pa;
  }
  // One limb: the two of one side (a pelvis or a trunk carries both sides).
  const bool xMid = x.part == BodyPart::Pelvis || x.part == BodyPart::Trunk;
  const bool yMid = y.part == BodyPart::Pelvis || y.part == BodyPart::Trunk;
  if (!xMid && !yMid && x.side != Side::Unknown && y.side != Side::Unknown && x.side != y.side) {
    pa.rank = -1;
    pa.refusal = both + " are of different sides";
    return pa;
  }
  const Side limb = xMid ? y.side : x.side;
  pa.rank = (wantedJoint != JointName::Unknown && pa.joint != wantedJoint) ||
                    (wantedSide != Side::Unknown && limb != Side::Unknown && limb != wantedSide)
                ? 1
                : 2;
  return pa;
}

struct PairChoice {
  int ref = -1, mov = -1;
  double rom = -1;
  std::size_t size = 0;
  bool jointLike = false;
  int anatomy = -1;
  JointFit fit;
  double explainedMm = 0;
  int eligible = 0;
  std::vector<std::string> refusals;  // named pairs that rotate but are no joint
};

PairChoice choosePair(const Trial& sub, std::vector<Work>& work, const SegmentOptions& options, double minVis) {
  const JointName wantedJoint = options.joint != JointName::Unknown ? options.joint : jointFromFileName(options.fileName);
  const Side wantedSide = options.side != Side::Unknown ? options.side : sideFromFileName(options.fileName);
  PairChoice best;
  JointData jd;
  const int K = static_cast<int>(work.size());
  for (int a = 0; a < K; ++a) {
    if (work[a].poses.status != Status::Ok || work[a].cluster.visibleFraction < minVis) continue;
    for (int b = a + 1; b < K; ++b) {
      if (work[b].poses.status != Status::Ok || work[b].cluster.visibleFraction < minVis) continue;
      // Reference: the proximal segment when the labels say which; else the one whose lab
      // orientation varies less.
      int r = a, m = b;
      const PairAnatomy pa = anatomyOf(work[a].cluster, work[b].cluster, wantedJoint, wantedSide);
      if (pa.rank > 0) {
        if (!pa.xProximal) std::swap(r, m);
      } else if (work[b].cluster.labRotationDeg < work[a].cluster.labRotationDeg) {
        std::swap(r, m);
      }
      if (!(pairPoses(sub, work[r].poses, work[m].poses, kMinCommonFrames, jd) < kMaxCentroidDistanceMm)) continue;
      double rom = motionRange(jd).primaryDeg;
      if (!std::isfinite(rom)) rom = 0;
      if (pa.rank < 0) {
        if (rom > kMinRelativeRomDeg) best.refusals.push_back(pa.refusal);
        continue;
      }
      ++best.eligible;
      const JointFit jf = fitJoint(jd, work[r].poses, work[m].poses);
      const double explained = explainedResidual(work[r].cluster, work[r].poses, jf.refPoint, work[m].cluster,
                                                 work[m].poses, jf.movPoint);
      const bool jointLike = rom > kMinRelativeRomDeg && jf.rmsMm <= options.maxJointResidualMm &&
                             std::max(jf.refGapMm, jf.movGapMm) <= options.maxJointGapMm;
      const std::size_t size = work[r].cluster.markers.size() + work[m].cluster.markers.size();
      // The most plausible anatomy first (only for pairs that rotate, > 5 deg), then joint-like
      // pairs, then the larger range (0.5 deg ties: more markers).
      const int anat = rom > kMinRelativeRomDeg ? pa.rank : 0;
      bool better = best.ref < 0 || anat > best.anatomy;
      if (!better && anat == best.anatomy) {
        if (jointLike != best.jointLike) better = jointLike;
        else better = rom > best.rom + kRomTieDeg || (rom >= best.rom - kRomTieDeg && size > best.size);
      }
      if (better) {
        best.ref = r;
        best.mov = m;
        best.rom = rom;
        best.size = size;
        best.jointLike = jointLike;
        best.anatomy = anat;
        best.fit = jf;
        best.explainedMm = explained;
      }
    }
  }
  return best;
}

// The chosen pair against its own joint angle: markers that slide with it leave their cluster
// (when >= 3 markers remain). A label group, or a cluster merged above the noise threshold, keeps
// its markers: it lost its loose ones already, and its skin artefact is no slide of one marker.
void retestAgainstAngle(const Trial& sub, const PairStats& ps, std::vector<Work>& work, std::vector<Cluster>& clusters,
                        int ref, int mov, double noiseThresholdMm) {
  JointData jd;
  if (!(pairPoses(sub, work[ref].poses, work[mov].poses, kMinCommonFrames, jd) < kMaxCentroidDistanceMm)) return;
  const MotionRange mr = motionRange(jd);
  std::vector<double> angle(static_cast<std::size_t>(ps.S), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t k = 0; k < mr.angleDeg.size() && k < jd.frames.size(); ++k)
    angle[static_cast<std::size_t>(jd.frames[k])] = mr.angleDeg[k];
  for (int w : {ref, mov}) {
    if (work[w].labelled || work[w].cluster.rigidityMm >= noiseThresholdMm ||
        work[w].local.size() > static_cast<std::size_t>(kMaxRigidityMarkers))
      continue;
    const ClusterRigidity cr = assessMarkerRigidity(sub, work[w].local, 0, ps.S - 1, &angle);
    if (!cr.assessed || cr.nonRigid.empty() || cr.core.size() < 3) continue;
    std::vector<int> keep = cr.core;
    std::sort(keep.begin(), keep.end());
    work[w].local = keep;
    Cluster& cl = clusters[static_cast<std::size_t>(w)];
    cl.markers.clear();
    for (int c : keep) cl.markers.push_back(ps.cand[c]);
    cl.rigidityMm = worstPairSd(ps, keep);
    work[w].cluster = cl;
  }
}

// The worst pair SD of a cluster's markers over every frame of the trial (the clustering used
// the sampled ones). The markers are gathered a block of frames at a time, so that the pair loops
// read them in order; each pair's sums run over the frames in order, as one pass would.
double confirmedRigidity(const Trial& trial, const std::vector<int>& markers) {
  constexpr int kBlock = 2048;
  const int F = trial.frames, M = trial.markers;
  const std::size_t K = markers.size(), P = K * (K - 1) / 2;
  std::vector<DistanceSums> sums(P);
  std::vector<double> xyz(static_cast<std::size_t>(kBlock) * K * 3), d(kBlock);  // per marker: x, y, z apart
  std::vector<std::uint8_t> vis(static_cast<std::size_t>(kBlock) * K);
  for (int f0 = 0; f0 < F; f0 += kBlock) {
    const int nf = std::min(kBlock, F - f0);
    for (int j = 0; j < nf; ++j)
      for (std::size_t k = 0; k < K; ++k) {
        const double* p = &trial.xyz[(static_cast<std::size_t>(f0 + j) * M + markers[k]) * 3];
        double* q = &xyz[k * 3 * nf];
        q[j] = p[0]; q[nf + j] = p[1]; q[2 * nf + j] = p[2];
        vis[k * nf + j] = trial.visible(f0 + j, markers[k]);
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
  return worst;
}

// The sub-trial of the sampled frames and candidate markers (the poses are computed on it).
Trial sampledTrial(const Trial& trial, const PairStats& ps) {
  const int S = ps.S, C = ps.C();
  Trial sub;
  sub.frames = S;
  sub.markers = C;
  sub.rateHz = 0;
  sub.labels.resize(C);
  for (int c = 0; c < C; ++c)
    sub.labels[c] = static_cast<std::size_t>(ps.cand[c]) < trial.labels.size() ? trial.labels[ps.cand[c]]
                                                                               : "M" + std::to_string(ps.cand[c] + 1);
  sub.xyz.resize(static_cast<std::size_t>(S) * C * 3);
  for (int s = 0; s < S; ++s)
    for (int c = 0; c < C; ++c)
      for (int k = 0; k < 3; ++k)
        sub.xyz[(static_cast<std::size_t>(s) * C + c) * 3 + k] = ps.pos[(static_cast<std::size_t>(c) * 3 + k) * S + s];
  return sub;
}

}  // namespace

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

  // ---- 1. sampled frames, usable markers, pair statistics ----
  PairStats ps;
  const std::string bad = pairStatistics(trial, options, minVis, ps);
  out.sampledFrames = ps.S;
  out.noiseMm = ps.noiseMm;
  if (!bad.empty()) return fail(bad);
  const double thr0 = std::max(options.maxDistanceSdMm, kNoiseFactor * ps.noiseMm);
  const double thrExt = std::max(thr0, kMaxAdaptiveSdMm);
  out.thresholdMm = thr0;

  // ---- 2. clusters: label groups, then the linkage of the other markers ----
  std::vector<std::uint8_t> taken;
  const std::vector<std::vector<int>> named = labelGroups(trial, ps, taken);
  const std::vector<std::vector<int>> linked = linkage(ps, taken, thr0, thrExt);
  const Trial sub = sampledTrial(trial, ps);
  std::vector<Work> work;
  for (int pass = 0; pass < 2; ++pass)
    for (const std::vector<int>& g : pass == 0 ? named : linked) {
      Work w;
      if (!makeCluster(trial, sub, ps, g, pass == 0, thr0, w)) continue;
      // A still cluster (markers that do not move in the lab: the upper body of a seated knee
      // trial, a calibration object) is not a body segment of the joint: its markers are set aside.
      if (w.cluster.labMotionMm < kStillMm && w.cluster.labRotationDeg < kStillDeg) {
        out.stillMarkers.insert(out.stillMarkers.end(), w.cluster.markers.begin(), w.cluster.markers.end());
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
                " of >= 3 markers whose distances vary by less than " + roundedDecimals(thr0) + " mm SD" +
                (out.stillMarkers.empty() ? std::string()
                                          : "; " + std::to_string(out.stillMarkers.size()) +
                                                " markers stand still in the lab and are not a body segment") + ")");

  // ---- 3. the pair: adjacent segments, a joint, the largest relative rotation ----
  const PairChoice pc = choosePair(sub, work, options, minVis);
  auto refusedNote = [&]() {
    std::string s;
    for (std::size_t k = 0; k < pc.refusals.size() && k < 3; ++k) s += (k ? "; " : "") + pc.refusals[k];
    return s.empty() ? s : " (rotating pairs refused as no joint: " + s + ")";
  };
  if (pc.eligible == 0)
    return fail("no two rigid clusters that can form a joint are visible in enough frames within " +
                roundedDecimals(kMaxCentroidDistanceMm, 0) + " mm of each other (" + std::to_string(K) + " clusters found)" +
                refusedNote());
  if (!(pc.rom > kMinRelativeRomDeg))
    return fail("no pair of rigid clusters rotates more than " + roundedDecimals(kMinRelativeRomDeg, 0) +
                " deg relative to each other (largest " + roundedDecimals(pc.rom) + " deg)" + refusedNote());
  const int bestRef = pc.ref, bestMov = pc.mov;
  out.jointResidualMm = pc.fit.rmsMm;
  out.explainedResidualMm = pc.explainedMm;
  out.jointGapMm = std::max(pc.fit.refGapMm, pc.fit.movGapMm);
  // A residual several times what the clusters' deformation explains: two rigid bodies do not
  // turn about one joint. Without labels that name the joint this is no suggestion; with them
  // the pair stands, with a warning.
  const bool implausible = !(pc.fit.rmsMm <= kResidualFactor * pc.explainedMm + kResidualFloorMm);
  std::string residualWords = "the joint residual " + roundedDecimals(pc.fit.rmsMm) + " mm is " +
                              roundedDecimals(pc.fit.rmsMm / std::max(pc.explainedMm, 1e-9)) +
                              " times what the two clusters' own deformation explains (" + roundedDecimals(pc.explainedMm) + " mm)";
  if (pc.anatomy <= 0 && !(out.jointGapMm <= options.maxJointGapMm))
    return fail("no pair of clusters behaves like one joint: for the pair that rotates most (" + roundedDecimals(pc.rom) +
                " deg), the point fixed in both is " + roundedDecimals(out.jointGapMm, 0) + " mm from the nearest marker of a "
                "cluster (a joint lies within " + roundedDecimals(options.maxJointGapMm, 0) + " mm), so the clusters are not two "
                "bones meeting at a joint; choose the segments by hand" + refusedNote());
  if (implausible && pc.anatomy <= 0)
    return fail("no pair of clusters behaves like one joint: for the pair that rotates most (" +
                roundedDecimals(pc.rom) + " deg), " + residualWords +
                ", so the clusters are not two rigid bones meeting at a joint (several bones, or both legs, in one "
                "cluster); choose the segments by hand" + refusedNote());
  if (implausible)
    out.warnings.push_back(residualWords + ": a segment may not be one bone, or a marker may be loose; check the segments");
  retestAgainstAngle(sub, ps, work, out.clusters, bestRef, bestMov, thr0);
  // Side, joint and the default method of the chosen pair.
  {
    const Cluster& cr = out.clusters[static_cast<std::size_t>(bestRef)];
    const Cluster& cm = out.clusters[static_cast<std::size_t>(bestMov)];
    const PairAnatomy pa = anatomyOf(cr, cm, JointName::Unknown, Side::Unknown);
    out.anatomical = pa.rank > 0;
    if (options.side != Side::Unknown) { out.side = options.side; out.sideSource = "user"; }
    else if ((out.side = cm.side != Side::Unknown ? cm.side : cr.side) != Side::Unknown) out.sideSource = "labels";
    else if ((out.side = sideFromFileName(options.fileName)) != Side::Unknown) out.sideSource = "file-name";
    if (options.joint != JointName::Unknown) { out.joint = options.joint; out.jointSource = "user"; }
    else if (out.anatomical) { out.joint = pa.joint; out.jointSource = "labels"; }
    else if ((out.joint = jointFromFileName(options.fileName)) != JointName::Unknown) out.jointSource = "file-name";
    out.defaultMethod = defaultMethodFor(out.joint);
    if (out.defaultMethod.empty()) {
      // No joint named: the hinge-or-ball reading of the pair's motion (joint_reading.h).
      const JointData pair = makeJointData(sub, work[bestRef].poses, work[bestMov].poses, false);
      const JointReading reading = readJoint(pair, allFrames(pair));
      out.defaultMethod = functionalMethodFor(out.joint, reading.valid, reading.kind).method;
    }
    if (out.joint != JointName::Hip && out.side != Side::Unknown) out.landmarks = proposeLandmarks(trial, out.side);
    // A hip with its pelvis landmarks, or a knee with its epicondyles: the functional estimate
    // fused with the anatomical prediction (analysis/fusion.h) is the default.
    out.functionalMethod = out.defaultMethod;
    if ((out.joint == JointName::Hip && out.side != Side::Unknown && findPelvisLandmarks(trial).ok()) ||
        (out.joint == JointName::Knee && out.landmarks.size() == 2))
      out.defaultMethod = "fused";
  }
  // Confirmation on every frame (the clustering used the sampled ones).
  std::string unconfirmed;
  for (int w : {bestRef, bestMov}) {
    Cluster& cl = out.clusters[static_cast<std::size_t>(w)];
    cl.confirmedRigidityMm = confirmedRigidity(trial, cl.markers);
    if (cl.confirmedRigidityMm > 1.5 * std::max(thrExt, cl.labelled ? cl.rigidityMm : 0.0))
      unconfirmed += std::string(unconfirmed.empty() ? "" : "; ") + (w == bestRef ? "reference" : "moving") +
                     " cluster's distances vary by " + roundedDecimals(cl.confirmedRigidityMm) + " mm SD over all frames";
  }
  out.ok = true;
  out.reference = bestRef;
  out.moving = bestMov;
  out.relativeRomDeg = pc.rom;
  out.jointLike = pc.jointLike;
  out.message = "reference " + std::to_string(work[bestRef].cluster.markers.size()) + " markers, moving " +
                std::to_string(work[bestMov].cluster.markers.size()) + " markers, relative rotation " +
                roundedDecimals(pc.rom) + " deg" +
                (pc.jointLike ? ", joint residual " + roundedDecimals(out.jointResidualMm) + " mm"
                              : "; no pair of clusters behaves like a joint (residual <= " +
                                    roundedDecimals(options.maxJointResidualMm) + " mm, centre within " +
                                    roundedDecimals(options.maxJointGapMm, 0) + " mm of both), so this is only the pair "
                                    "that rotates most");
  if (out.joint != JointName::Unknown || out.side != Side::Unknown)
    out.message += std::string("; ") + (out.side != Side::Unknown ? sideName(out.side) : "side unknown") + " " +
                   (out.joint != JointName::Unknown ? jointName(out.joint) : "joint");
  out.message += ", default method " + out.defaultMethod;
  if (!unconfirmed.empty()) out.message += "; not confirmed on all frames: " + unconfirmed;
  return out;
}

std::string defaultMethodFor(JointName joint) {
  switch (joint) {
    case JointName::Hip:
    case JointName::Shoulder:
    case JointName::Wrist: return "score";  // ball-like joints: a centre
    case JointName::Knee:
    case JointName::Ankle:
    case JointName::Elbow: return "sara";   // hinge-like joints: an axis
    default: return "";
  }
}

MethodChoice functionalMethodFor(JointName joint, bool readingValid, JointKind kind) {
  const std::string named = defaultMethodFor(joint);
  if (!named.empty()) return {named, jointName(joint)};
  if (readingValid && kind == JointKind::Ball) return {"score", "ball-like motion"};
  if (readingValid && kind == JointKind::Hinge) return {"sara", "hinge-like motion"};
  return {"sara", "no joint named and the motion is not ball-like"};
}

}  // namespace jointfit
