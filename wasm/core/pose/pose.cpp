#include "pose/pose.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "pose/qcp_kernels.h"
#include "pose/rigid_fit.h"
#include "util/lanes.h"
#include "util/statistics.h"

namespace jointfit {

const char* frameIssueCode(FrameIssue issue) {
  switch (issue) {
    case FrameIssue::None: return "none";
    case FrameIssue::TooFewMarkers: return "too-few-markers";
    case FrameIssue::Collinear: return "collinear-markers";
    case FrameIssue::NonRigid: return "non-rigid";
    case FrameIssue::Excluded: return "excluded";
  }
  return "unknown";
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMaxCachedMarkers = 16;  // visibility masks cached up to 2^16
constexpr double kDegPerRad = 57.295779513082323;

using lanes::F64x2;
using qcp_kernels::CentredShape;
using qcp_kernels::FrameMarkers;
using qcp_kernels::laneOf;

// Second singular value of the centred columns, divided by sqrt(n): how far the points are
// from lying on one line (mm).
double planarity(const Eigen::Matrix3Xd& pts) {
  if (pts.cols() < 3) return 0.0;
  const Eigen::Vector3d c = pts.rowwise().mean();
  const Eigen::Matrix3Xd centred = pts.colwise() - c;
  const Eigen::Matrix3d scatter = centred * centred.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scatter, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, es.eigenvalues()[1]) / static_cast<double>(pts.cols()));
}

// Least-squares pose of `local` (columns, the reference shape's visible markers) onto `lab`.
// The fast path is QCP; Eigen::umeyama is the fallback and the reference.
void fitPose(const Eigen::Ref<const Eigen::Matrix3Xd>& local, const Eigen::Ref<const Eigen::Matrix3Xd>& lab,
             bool fast, Eigen::Matrix3d& R, Eigen::Vector3d& t) {
  const Eigen::Index n = local.cols();
  const Eigen::Vector3d ca = local.rowwise().mean();
  const Eigen::Vector3d cb = lab.rowwise().mean();
  if (fast) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    double G = 0.0;
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Vector3d a = local.col(k) - ca, b = lab.col(k) - cb;
      H.noalias() += a * b.transpose();
      G += a.squaredNorm() + b.squaredNorm();
    }
    if (qcpRotation(H, 0.5 * G, R)) {
      t = cb - R * ca;
      return;
    }
  }
  umeyamaRotation(local, lab, R, t);
}

// No pose is defined: out's status and message, and identity poses in its arrays (which were
// only sized, if at all).
SegmentPoses refused(SegmentPoses& out, Status s, std::string msg) {
  out.status = s;
  out.message = std::move(msg);
  Eigen::Matrix3d* Rw = out.R.writable();
  Eigen::Vector3d* tw = out.t.writable();
  Eigen::Quaterniond* qw = out.q.writable();
  for (std::size_t f = 0; f < out.R.size(); ++f) { Rw[f].setIdentity(); tw[f].setZero(); }
  for (std::size_t f = 0; f < out.q.size(); ++f) qw[f].setIdentity();
  return std::move(out);
}

// Why the segment `markers` of frames [first, last] has no poses (Status::Ok: the input is
// valid), in `why`.
Status invalidSegment(const Trial& trial, const std::vector<int>& markers, int first, int last, std::string& why) {
  const int F = trial.frames;
  const int K = static_cast<int>(markers.size());
  if (K < 3) {
    why = "a segment needs at least 3 markers; " + std::to_string(K) + " given";
    return Status::TooFewMarkers;
  }
  for (int i = 0; i < K; ++i) {
    if (markers[i] < 0 || markers[i] >= trial.markers) {
      why = "marker index " + std::to_string(markers[i]) + " is not in the trial";
      return Status::InvalidInput;
    }
    for (int j = 0; j < i; ++j)
      if (markers[i] == markers[j]) {
        why = "marker " + trial.labels[markers[i]] + " is listed twice in one segment";
        return Status::InvalidInput;
      }
  }
  if (F <= 0) {
    why = "the trial has no frames";
    return Status::TooFewFrames;
  }
  if (first < 0 || last >= F || first > last) {
    why = "frame range " + std::to_string(first) + "-" + std::to_string(last) + " is outside the trial's 0-" +
          std::to_string(F - 1);
    return Status::InvalidInput;
  }
  if (static_cast<std::size_t>(F) * trial.markers * 3 != trial.xyz.size()) {
    why = "trial data size does not match frames x markers x 3";
    return Status::InvalidInput;
  }
  return Status::Ok;
}

// The output's per-frame arrays for F frames. Every frame's pose is written once (identity
// where there is none: here outside [first, last]), so the pose arrays are sized, not filled.
void sizeOutput(SegmentPoses& out, int F, int first, int last) {
  out.R.resize(F);
  out.t.resize(F);
  out.q.resize(F);
  Eigen::Matrix3d* const poseR = out.R.writable();
  Eigen::Vector3d* const poseT = out.t.writable();
  Eigen::Quaterniond* const poseQ = out.q.writable();
  for (int f = 0; f < F; ++f)
    if (f < first || f > last) { poseR[f].setIdentity(); poseT[f].setZero(); poseQ[f].setIdentity(); }
  out.issue.assign(F, FrameIssue::Excluded);
  out.rmsResidualMm.assign(F, kNaN);
  out.maxResidualMm.assign(F, kNaN);
  out.worstMarker.assign(F, -1);
  out.visibleCount.assign(F, 0);
  out.nonRigid.assign(F, 0);
}

// What estimatePoses' stages share: the segment and its output, the frames that build the
// reference shape, the shape, and the buffers of the fixed-size hot loops (sized once: no heap
// traffic per frame).
struct PoseWork {
  PoseWork(const Trial& tr, const std::vector<int>& m, int f0, int f1, const PoseOptions& o, SegmentPoses& po)
      : trial(tr), markers(m), first(f0), last(f1), K(static_cast<int>(m.size())), options(o), out(po),
        full(K == 64 ? ~0ULL : ((1ULL << K) - 1)), centred(K), lab(K), idx(K), labBuf(K), localBuf(K), localN(3, K),
        labN(3, K), rowStride(static_cast<std::size_t>(tr.markers) * 3) {}

  const Trial& trial;
  const std::vector<int>& markers;
  const int first, last, K;
  const PoseOptions& options;
  SegmentPoses& out;
  // Visibility is a bit mask over the segment's markers (K <= 64).
  const std::uint64_t full;
  // The full-visibility fast path while true (see estimatePoses); the general path's visibility
  // masks per frame and its frames with every marker visible.
  bool fused = true;
  std::vector<std::uint64_t> mask;
  std::vector<int> fullFrames;
  std::vector<int> shapeFrames;  // the frames that build the reference shape
  Eigen::Matrix3Xd shape;        // the reference shape (local frame)
  CentredShape centred;          // its centred columns (qcp_kernels.h), set per shape
  FrameMarkers lab;              // the fast path's frames' markers
  std::vector<int> idx;          // the general path's visible markers
  std::vector<Eigen::Vector3d> labBuf, localBuf;
  Eigen::Matrix3Xd localN, labN;
  std::vector<double> maxima, selectScratch;  // each posed frame's largest residual; selection scratch
  const std::size_t rowStride;

  const double* rowOf(int f) const { return trial.xyz.data() + static_cast<std::size_t>(f) * rowStride; }
};

// The reference shape is built from the frames with every marker visible, spread evenly over
// them (at most maxShapeFrames): of the n frames frameAt(0..n), `frames`.
template <class FrameAt>
void spreadOver(int n, const PoseOptions& options, FrameAt frameAt, std::vector<int>& frames) {
  const int maxShape = std::max(1, options.maxShapeFrames);
  frames.clear();
  if (n <= maxShape) {
    for (int i = 0; i < n; ++i) frames.push_back(frameAt(i));
  } else {
    for (int i = 0; i < maxShape; ++i)
      frames.push_back(frameAt(static_cast<int>((static_cast<long long>(i) * (n - 1)) / (maxShape - 1))));
  }
}

// The general path's visibility pass: each frame's mask and visible count, the frames with
// every marker visible, and the shape frames spread over those. False when there is none.
bool visibilityPass(PoseWork& w) {
  w.mask.assign(w.trial.frames, 0);
  w.fullFrames.clear();
  for (int f = w.first; f <= w.last; ++f) {
    std::uint64_t m = 0;
    int count = 0;
    for (int k = 0; k < w.K; ++k) {
      const int v = w.trial.visible(f, w.markers[k]);
      m |= static_cast<std::uint64_t>(v) << k;
      count += v;
    }
    w.mask[f] = m;
    w.out.visibleCount[f] = static_cast<std::uint8_t>(count);
    if (m == w.full) w.fullFrames.push_back(f);
  }
  if (w.fullFrames.empty()) return false;
  spreadOver(static_cast<int>(w.fullFrames.size()), w.options,
             [&](int i) { return w.fullFrames[static_cast<std::size_t>(i)]; }, w.shapeFrames);
  return true;
}

// Where QCP declined, umeyama's rotation (lanePose writes it into R's lane).
template <class V>
void fallBack(PoseWork& w, V* R, const V* cb, const bool* ok, int lanesUsed) {
  for (int i = 0; i < lanesUsed; ++i)
    if (!ok[i]) {
      Eigen::Matrix3d Ri;
      Eigen::Vector3d ti;
      qcp_kernels::lanePose(R, cb, w.lab.of<V>(), false, i, w.centred, w.shape, w.labN, Ri, ti);
    }
}

// One pass of generalised Procrustes over the shape frames: each frame fitted to the current
// shape (two at a time, in lanes, and a lone last frame), its largest distance from the shape
// in maxRes, and the frames not `outlier` summed per marker in local coordinates (sum2, lane i
// the frames fitted in lane i; sum1 the lone frame). Returns how many were summed.
int procrustesPass(PoseWork& w, const std::vector<std::uint8_t>& outlier, std::vector<double>& maxRes,
                   std::vector<F64x2>& sum2, std::vector<double>& sum1) {
  using qcp_kernels::fitFrames;
  using qcp_kernels::localCoordinates;
  const std::vector<int>& frames = w.shapeFrames;
  int used = 0;
  std::size_t s = 0;
  for (; s + 1 < frames.size(); s += 2) {
    const double* rows[2] = {w.rowOf(frames[s]), w.rowOf(frames[s + 1])};
    F64x2 cb[3], R[9], worst;
    bool ok[2];
    F64x2* const lab = w.lab.of<F64x2>();
    fitFrames(w.centred, w.markers.data(), rows, lab, cb, R, ok, false, w.options.fastRotation);
    fallBack(w, R, cb, ok, 2);
    const bool keep0 = !outlier[s], keep1 = !outlier[s + 1];
    localCoordinates(R, cb, lab, w.centred, w.shape, lanes::notEqual(F64x2::of(keep0, keep1), F64x2::splat(0.0)), worst,
                     sum2.data());
    maxRes[s] = std::sqrt(worst.lane0());
    maxRes[s + 1] = std::sqrt(worst.lane1());
    used += keep0 + keep1;
  }
  if (s < frames.size()) {
    const double* rows[1] = {w.rowOf(frames[s])};
    double cb[3], R[9], worst;
    bool ok[2];
    double* const lab = w.lab.of<double>();
    fitFrames(w.centred, w.markers.data(), rows, lab, cb, R, ok, false, w.options.fastRotation);
    fallBack(w, R, cb, ok, 1);
    const bool keep = !outlier[s];
    localCoordinates(R, cb, lab, w.centred, w.shape, keep, worst, sum1.data());
    maxRes[s] = std::sqrt(worst);
    used += keep;
  }
  return used;
}

// ---- reference shape: generalised Procrustes over (a spread-out subset of) full frames ----
// Started from the first full frame, centred; each pass (procrustesPass) aligns the shape
// frames to the current shape and takes their mean, expressed in the orientation of the first
// full frame. Frames far from the mean shape (a MAD rule on their largest distance) do not
// shape the next pass. False when the segment's markers are (nearly) collinear.
bool referenceShape(PoseWork& w) {
  const int K = w.K;
  Eigen::Matrix3Xd firstLab(3, K);
  const int f0 = w.fused ? w.first : w.fullFrames.front();
  for (int k = 0; k < K; ++k) firstLab.col(k) = w.trial.at(f0, w.markers[k]);
  const Eigen::Matrix3Xd firstCentred = firstLab.colwise() - firstLab.rowwise().mean();
  w.shape = firstCentred;
  if (planarity(w.shape) < w.options.collinearToleranceMm) return false;
  const std::size_t frames = w.shapeFrames.size();
  std::vector<std::uint8_t> outlier(frames, 0);
  std::vector<double> maxRes(frames), dev(frames);
  std::vector<F64x2> sum2(3 * static_cast<std::size_t>(K));
  std::vector<double> sum1(3 * static_cast<std::size_t>(K));
  for (int pass = 0; pass < std::max(1, w.options.shapePasses); ++pass) {
    w.centred.set(w.shape);
    std::fill(sum2.begin(), sum2.end(), F64x2::splat(0.0));
    std::fill(sum1.begin(), sum1.end(), 0.0);
    const int used = procrustesPass(w, outlier, maxRes, sum2, sum1);
    if (used == 0) break;
    Eigen::Matrix3Xd mean(3, K);
    for (int k = 0; k < K; ++k)
      for (int c = 0; c < 3; ++c) mean(c, k) = (lanes::total(sum2[3 * k + c]) + sum1[3 * k + c]) / used;
    mean = mean.colwise() - mean.rowwise().mean();
    // Express the mean in the orientation of the first full frame (local axes = lab axes there).
    Eigen::Matrix3d R0;
    Eigen::Vector3d t0;
    fitPose(mean, firstCentred, w.options.fastRotation, R0, t0);
    w.shape = R0 * mean;
    // Frames far from the mean shape do not shape the next pass.
    const double med = upperMedian(maxRes, w.selectScratch);
    for (std::size_t s = 0; s < maxRes.size(); ++s) dev[s] = std::abs(maxRes[s] - med);
    const double thr = std::max(w.options.rigidityFloorMm,
                                med + w.options.rigidityMadFactor * 1.4826 * upperMedian(dev, w.selectScratch));
    for (std::size_t s = 0; s < maxRes.size(); ++s) outlier[s] = maxRes[s] > thr;
  }
  w.out.shapeLocal = w.shape;
  w.out.shapeFrames = static_cast<int>(frames);
  return true;
}

// A frame's rotation as a unit quaternion: QCP's (w, x, y, z) where it fitted the frame (ok),
// else converted from R (umeyama's, and the frames with markers missing).
Eigen::Quaterniond quaternionOf(bool ok, double w, double x, double y, double z, const Eigen::Matrix3d& R) {
  return ok ? Eigen::Quaterniond(w, x, y, z) : Eigen::Quaterniond(R).normalized();
}

// Frame f's residuals into the output (its pose is written where it is found): their RMS and
// largest, and the marker of the largest.
void keepResiduals(PoseWork& w, int f, double rms, double largest, int worstK) {
  w.out.rmsResidualMm[f] = rms;
  w.out.maxResidualMm[f] = largest;
  w.out.worstMarker[f] = worstK;
  w.out.issue[f] = FrameIssue::None;
  w.maxima.push_back(largest);
}

// Whether the subset m of the shape's markers is collinear. It depends only on the mask:
// cached for small clusters (maskCollinear, -1 where not yet known).
bool subsetCollinear(const PoseWork& w, std::uint64_t m, std::vector<std::int8_t>& maskCollinear) {
  if (!maskCollinear.empty() && maskCollinear[m] >= 0) return maskCollinear[m] == 1;
  Eigen::Matrix3Xd pts(3, __builtin_popcountll(m));
  int j = 0;
  for (int k = 0; k < w.K; ++k)
    if (m & (1ULL << k)) pts.col(j++) = w.shape.col(k);
  const bool c = planarity(pts) < w.options.collinearToleranceMm;
  if (!maskCollinear.empty()) maskCollinear[m] = c ? 1 : 0;
  return c;
}

// The pose of frame f from its n visible markers (mask m, not all of them): the least-squares
// fit of their part of the shape, QCP on the cross-covariance about the two centroids
// (umeyama where it declines), and its residuals' sum of squares ss and first largest, worst,
// at marker worstK.
void partialFramePose(PoseWork& w, int f, std::uint64_t m, int n, Eigen::Matrix3d& R, Eigen::Vector3d& t, double& ss,
                      double& worst, int& worstK) {
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  int j = 0;
  for (int k = 0; k < w.K; ++k)
    if (m & (1ULL << k)) {
      w.idx[j] = k;
      w.localBuf[j] = w.shape.col(k);
      w.labBuf[j] = w.trial.at(f, w.markers[k]);
      ca += w.localBuf[j];
      cb += w.labBuf[j];
      ++j;
    }
  ca /= n;
  cb /= n;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  double G = 0.0;
  for (int c = 0; c < n; ++c) {
    const Eigen::Vector3d a = w.localBuf[c] - ca, b = w.labBuf[c] - cb;
    H.noalias() += a * b.transpose();
    G += a.squaredNorm() + b.squaredNorm();
  }
  if (w.options.fastRotation && qcpRotation(H, 0.5 * G, R)) {
    t = cb - R * ca;
  } else {
    for (int c = 0; c < n; ++c) { w.localN.col(c) = w.localBuf[c]; w.labN.col(c) = w.labBuf[c]; }
    umeyamaRotation(w.localN.leftCols(n), w.labN.leftCols(n), R, t);
  }
  for (int c = 0; c < n; ++c) {
    const double r2 = (R * w.localBuf[c] + t - w.labBuf[c]).squaredNorm();
    ss += r2;
    if (r2 > worst) { worst = r2; worstK = w.idx[c]; }
  }
}

// The fast path's frames two at a time (fitFrames in two lanes), from frame f on, f advanced
// past them. False when a frame with a marker missing ends it.
bool fullFramesInLanes(PoseWork& w, int& f) {
  // (Everything the loop reads is read once, here: its stores, of bytes among them, could
  // otherwise alias it. keepResiduals' stores are written out in the same order.)
  SegmentPoses& out = w.out;
  Eigen::Matrix3d* const poseR = out.R.writable();
  Eigen::Vector3d* const poseT = out.t.writable();
  Eigen::Quaterniond* const poseQ = out.q.writable();
  double* const rmsOut = out.rmsResidualMm.data();
  double* const largestOut = out.maxResidualMm.data();
  int* const worstOut = out.worstMarker.data();
  FrameIssue* const issueOut = out.issue.data();
  std::uint8_t* const visibleOut = out.visibleCount.data();
  std::vector<double>& maxima = w.maxima;
  F64x2* const lab = w.lab.of<F64x2>();
  const CentredShape& centred = w.centred;
  const Eigen::Matrix3Xd& shape = w.shape;
  Eigen::Matrix3Xd& labN = w.labN;
  const int K = w.K, last = w.last;
  const int* const markers = w.markers.data();
  const bool fast = w.options.fastRotation;
  const double* const xyz = w.trial.xyz.data();
  const std::size_t rowStride = w.rowStride;
  for (; f + 1 <= last; f += 2) {
    const double* rows[2] = {xyz + static_cast<std::size_t>(f) * rowStride, xyz + static_cast<std::size_t>(f + 1) * rowStride};
    F64x2 cb[3], R[9], unit[4];
    bool ok[2];
    if (!qcp_kernels::fitFrames(centred, markers, rows, lab, cb, R, ok, true, fast, unit)) return false;
    for (int i = 0; i < 2; ++i) {
      qcp_kernels::lanePose(R, cb, lab, ok[i], i, centred, shape, labN, poseR[f + i], poseT[f + i]);
      poseQ[f + i] = quaternionOf(ok[i], laneOf(unit[0], i), laneOf(unit[1], i), laneOf(unit[2], i), laneOf(unit[3], i),
                                  poseR[f + i]);
    }
    F64x2 ss, worst, worstK;
    qcp_kernels::fitResiduals(R, cb, lab, centred, ss, worst, worstK);
    const F64x2 rms = lanes::sqrt(ss / F64x2::splat(static_cast<double>(K))), largest = lanes::sqrt(worst);
    for (int i = 0; i < 2; ++i) {
      visibleOut[f + i] = static_cast<std::uint8_t>(K);
      rmsOut[f + i] = laneOf(rms, i);
      largestOut[f + i] = laneOf(largest, i);
      worstOut[f + i] = static_cast<int>(laneOf(worstK, i));
      issueOut[f + i] = FrameIssue::None;
      maxima.push_back(laneOf(largest, i));
    }
  }
  return true;
}

// ---- per-frame poses ----------------------------------------------------------------------
// Hot loop: plain fixed-size arithmetic over the visible markers, no heap traffic. Frames with
// every marker visible (the usual case) take the fast path (qcp_kernels::fitFrames): the
// markers are read straight from the trial with no gather. Returns whether the fast path met a
// frame with a marker missing (the general path must then run instead).
bool framePoses(PoseWork& w) {
  const int K = w.K;
  Eigen::Matrix3d* const poseR = w.out.R.writable();
  Eigen::Vector3d* const poseT = w.out.t.writable();
  Eigen::Quaterniond* const poseQ = w.out.q.writable();
  // Collinearity of each visible subset depends only on the mask: cache it for small clusters.
  std::vector<std::int8_t> maskCollinear;
  if (K <= kMaxCachedMarkers) maskCollinear.assign(std::size_t(1) << K, -1);
  w.maxima.clear();
  w.maxima.reserve(static_cast<std::size_t>(w.last - w.first + 1));
  w.centred.set(w.shape);
  int f = w.first;
  // The full-visibility path fits two frames at a time; a frame with a marker missing ends it.
  if (w.fused && !fullFramesInLanes(w, f)) return true;
  for (; f <= w.last; ++f) {
    const std::uint64_t m = w.fused ? w.full : w.mask[f];
    const int n = w.fused ? K : w.out.visibleCount[f];
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    Eigen::Quaterniond q;
    double ss = 0.0, worst = -1.0;
    int worstK = -1;
    if (m == w.full) {
      const double* rows[1] = {w.rowOf(f)};
      double cb[3], Rr[9], at, unit[4];
      bool ok[2];
      double* const lab = w.lab.of<double>();
      if (!qcp_kernels::fitFrames(w.centred, w.markers.data(), rows, lab, cb, Rr, ok, w.fused, w.options.fastRotation, unit))
        return true;
      if (w.fused) w.out.visibleCount[f] = static_cast<std::uint8_t>(K);
      qcp_kernels::lanePose(Rr, cb, lab, ok[0], 0, w.centred, w.shape, w.labN, R, t);
      q = quaternionOf(ok[0], unit[0], unit[1], unit[2], unit[3], R);
      qcp_kernels::fitResiduals(Rr, cb, lab, w.centred, ss, worst, at);
      worstK = static_cast<int>(at);
    } else {
      if (n < 3 || subsetCollinear(w, m, maskCollinear)) {
        w.out.issue[f] = n < 3 ? FrameIssue::TooFewMarkers : FrameIssue::Collinear;
        poseR[f].setIdentity();
        poseT[f].setZero();
        poseQ[f].setIdentity();
        continue;
      }
      partialFramePose(w, f, m, n, R, t, ss, worst, worstK);
      q = quaternionOf(false, 0, 0, 0, 0, R);
    }
    poseR[f] = R;
    poseT[f] = t;
    poseQ[f] = q;
    keepResiduals(w, f, std::sqrt(ss / n), std::sqrt(worst), worstK);
  }
  return false;
}

// ---- rigidity: frames whose worst marker residual is an outlier ---------------------------
// (util/selection.h: exact medians in about one pass over the frames.) One pass: the frames'
// classification, and the noise (sum of squares, degrees of freedom) from the full frames that
// keep a pose.
void classifyFrames(PoseWork& w, double& noiseSs, double& noiseDof) {
  SegmentPoses& out = w.out;
  const PoseOptions& options = w.options;
  const int K = w.K;
  std::vector<double>& maxima = w.maxima;
  const double med = upperMedian(maxima, w.selectScratch);
  for (double& x : maxima) x = std::abs(x - med);
  out.rigidityThresholdMm = std::max(options.rigidityFloorMm, med + options.rigidityMadFactor * 1.4826 * upperMedian(maxima, w.selectScratch));
  for (int f = w.first; f <= w.last; ++f) {
    switch (out.issue[f]) {
      case FrameIssue::None:
        if (out.maxResidualMm[f] > out.rigidityThresholdMm) {
          out.nonRigid[f] = 1;
          ++out.framesNonRigid;
          if (!options.keepNonRigid) { out.issue[f] = FrameIssue::NonRigid; break; }
        }
        ++out.framesWithPose;
        if (out.visibleCount[f] == K) {
          noiseSs += K * out.rmsResidualMm[f] * out.rmsResidualMm[f];
          noiseDof += 3.0 * K - 6.0;
        }
        break;
      case FrameIssue::TooFewMarkers: ++out.framesTooFewMarkers; break;
      case FrameIssue::Collinear: ++out.framesCollinear; break;
      default: break;
    }
  }
}

// ---- near-collinearity relative to the noise ----------------------------------------------
// With isotropic noise sigma per coordinate, the least-squares pose's rotation error has
// covariance sigma^2 J^-1, J = sum_k (|a_k|^2 I - a_k a_k^T) the shape's inertia; about the
// principal line (largest scatter eigenvalue lambda1) J = lambda2 + lambda3, so the rotation
// about the line is known to sigma / sqrt(lambda2 + lambda3) rad per frame. An absolute
// spread test (collinearToleranceMm) cannot see this: 5 mm off a 150 mm line is fine at
// 0.1 mm noise and several degrees per frame at 1 mm. Sets out's noise and line figures;
// true (and why) when the segment is too collinear for its noise.
bool collinearForNoise(SegmentPoses& out, const Eigen::Matrix3Xd& shape, int K, const PoseOptions& options,
                       double noiseSs, double noiseDof, std::string& why) {
  out.noiseMm = noiseDof > 0 ? std::sqrt(noiseSs / noiseDof) : 0.0;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(shape * shape.transpose(), Eigen::EigenvaluesOnly);
  const double perp = std::max(0.0, es.eigenvalues()[0] + es.eigenvalues()[1]);
  out.offLineMm = std::sqrt(perp / K);
  out.lineRotationSdDeg = perp > 0 ? out.noiseMm / std::sqrt(perp) * kDegPerRad : 180.0;
  const double best = std::max(0.0, es.eigenvalues()[2] + es.eigenvalues()[1]);
  out.lineRotationRatio = perp > 0 ? std::sqrt(best / perp) : 1e9;
  if (out.lineRotationSdDeg > options.maxLineRotationSdDeg && out.lineRotationRatio >= options.minLineRotationRatio) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "the segment's markers are nearly collinear for their noise: %.1f mm RMS off their common line "
                  "with %.2f mm noise, so its rotation about that line is known only to +-%.0f deg per frame",
                  out.offLineMm, out.noiseMm, out.lineRotationSdDeg);
    why = buf;
    return true;
  }
  return false;
}

}  // namespace

SegmentPoses estimatePoses(const Trial& trial, const std::vector<int>& markers, int first, int last,
                           const PoseOptions& options) {
  SegmentPoses out;
  out.markers = markers;
  const int F = trial.frames;
  const int K = static_cast<int>(markers.size());
  std::string why;
  const Status invalid = invalidSegment(trial, markers, first, last, why);
  if (invalid != Status::Ok) return refused(out, invalid, why);
  sizeOutput(out, F, first, last);
  // Visibility is a bit mask over the segment's markers (K <= 64 assumed for masks; larger
  // clusters are refused above 64 markers, far beyond any real cluster).
  if (K > 64) return refused(out, Status::InvalidInput, "a segment may have at most 64 markers");
  PoseWork w(trial, markers, first, last, options, out);
  // One pass over the frames in the usual case, every marker visible in every frame of the range
  // (the full-visibility fast path): the shape from frames spread over the whole range, then each
  // frame's pose, its markers tested as they are read. The first frame with a marker missing ends
  // that pass, and the general path runs instead (correct with gaps, and slower): a visibility
  // pass, the shape from the frames with every marker visible, the poses. When every frame is
  // full the two paths give the same frames, shape and poses.
  spreadOver(last - first + 1, options, [&](int i) { return first + i; }, w.shapeFrames);
  for (const int f : w.shapeFrames)
    for (int k = 0; k < K && w.fused; ++k) w.fused = trial.visible(f, markers[k]);
  for (;;) {
    if (!w.fused && !visibilityPass(w))
      return refused(out, Status::TooFewFrames, "no frame in the range has all " + std::to_string(K) +
                                                    " markers of the segment visible, so its shape cannot be built");
    if (!referenceShape(w))
      return refused(out, Status::Collinear, "the segment's markers are (nearly) collinear: its orientation is undefined");
    const bool gapFound = framePoses(w);
    if (w.fused && gapFound) { w.fused = false; continue; }  // a marker missing: the general path
    break;
  }
  double noiseSs = 0, noiseDof = 0;
  classifyFrames(w, noiseSs, noiseDof);
  out.framesExcluded = F - (last - first + 1);
  if (out.framesWithPose == 0) return refused(out, Status::TooFewFrames, "no frame has a usable pose of the segment");
  if (collinearForNoise(out, w.shape, K, options, noiseSs, noiseDof, why)) return refused(out, Status::Collinear, why);
  return out;
}

}  // namespace jointfit
