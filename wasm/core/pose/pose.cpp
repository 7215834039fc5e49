#include "pose/pose.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <type_traits>

#include "pose/rigid_fit.h"
#include "util/lanes.h"
#include "util/selection.h"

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

}  // namespace

SegmentPoses estimatePoses(const Trial& trial, const std::vector<int>& markers, int first, int last,
                           const PoseOptions& options) {
  SegmentPoses out;
  out.markers = markers;
  const int F = trial.frames;
  const int K = static_cast<int>(markers.size());
  auto fail = [&](Status s, std::string msg) {
    out.status = s;
    out.message = std::move(msg);
    // No pose is defined (the arrays were only sized).
    Eigen::Matrix3d* Rw = out.R.writable();
    Eigen::Vector3d* tw = out.t.writable();
    Eigen::Quaterniond* qw = out.q.writable();
    for (std::size_t f = 0; f < out.R.size(); ++f) { Rw[f].setIdentity(); tw[f].setZero(); }
    for (std::size_t f = 0; f < out.q.size(); ++f) qw[f].setIdentity();
    return out;
  };
  if (K < 3) return fail(Status::TooFewMarkers, "a segment needs at least 3 markers; " + std::to_string(K) + " given");
  for (int i = 0; i < K; ++i) {
    if (markers[i] < 0 || markers[i] >= trial.markers)
      return fail(Status::InvalidInput, "marker index " + std::to_string(markers[i]) + " is not in the trial");
    for (int j = 0; j < i; ++j)
      if (markers[i] == markers[j])
        return fail(Status::InvalidInput, "marker " + trial.labels[markers[i]] + " is listed twice in one segment");
  }
  if (F <= 0) return fail(Status::TooFewFrames, "the trial has no frames");
  if (first < 0 || last >= F || first > last)
    return fail(Status::InvalidInput, "frame range " + std::to_string(first) + "-" + std::to_string(last) +
                                          " is outside the trial's 0-" + std::to_string(F - 1));
  if (static_cast<std::size_t>(F) * trial.markers * 3 != trial.xyz.size())
    return fail(Status::InvalidInput, "trial data size does not match frames x markers x 3");

  // Every frame's pose is written once below (identity where there is none), so the arrays are
  // sized, not filled.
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

  // Visibility is a bit mask over the segment's markers (K <= 64 assumed for masks; larger
  // clusters are refused above 64 markers, far beyond any real cluster).
  if (K > 64) return fail(Status::InvalidInput, "a segment may have at most 64 markers");
  const std::uint64_t full = (K == 64) ? ~0ULL : ((1ULL << K) - 1);
  // The reference shape is built from the frames with every marker visible, spread evenly over
  // them (at most maxShapeFrames).
  const int maxShape = std::max(1, options.maxShapeFrames);
  std::vector<int> shapeFrames;
  auto spreadOver = [&](int n, auto frameAt) {
    shapeFrames.clear();
    if (n <= maxShape) {
      for (int i = 0; i < n; ++i) shapeFrames.push_back(frameAt(i));
    } else {
      for (int i = 0; i < maxShape; ++i)
        shapeFrames.push_back(frameAt(static_cast<int>((static_cast<long long>(i) * (n - 1)) / (maxShape - 1))));
    }
  };
  // One pass over the frames in the usual case, every marker visible in every frame of the range
  // (the full-visibility fast path): the shape from frames spread over the whole range, then each
  // frame's pose, its markers tested as they are read. The first frame with a marker missing ends
  // that pass, and the general path runs instead (correct with gaps, and slower): a visibility
  // pass, the shape from the frames with every marker visible, the poses. When every frame is
  // full the two paths give the same frames, shape and poses.
  bool fused = true;
  spreadOver(last - first + 1, [&](int i) { return first + i; });
  for (const int f : shapeFrames)
    for (int k = 0; k < K && fused; ++k) fused = trial.visible(f, markers[k]);
  std::vector<std::uint64_t> mask;  // the general path's visibility masks, per frame
  std::vector<int> fullFrames;      // and its frames with every marker visible
  Eigen::Matrix3Xd shape;
  std::vector<double> maxima, selectScratch;
  for (;;) {
    if (!fused) {
      mask.assign(F, 0);
      fullFrames.clear();
      for (int f = first; f <= last; ++f) {
        std::uint64_t m = 0;
        int count = 0;
        for (int k = 0; k < K; ++k) {
          const int v = trial.visible(f, markers[k]);
          m |= static_cast<std::uint64_t>(v) << k;
          count += v;
        }
        mask[f] = m;
        out.visibleCount[f] = static_cast<std::uint8_t>(count);
        if (m == full) fullFrames.push_back(f);
      }
      if (fullFrames.empty())
        return fail(Status::TooFewFrames, "no frame in the range has all " + std::to_string(K) +
                                              " markers of the segment visible, so its shape cannot be built");
      spreadOver(static_cast<int>(fullFrames.size()), [&](int i) { return fullFrames[static_cast<std::size_t>(i)]; });
    }
    // ---- reference shape: generalised Procrustes over (a spread-out subset of) full frames ----
    auto frameMatrix = [&](int f, Eigen::Matrix3Xd& X) {
      for (int k = 0; k < K; ++k) X.col(k) = trial.at(f, markers[k]);
    };
    // Buffers of the fixed-size hot loops below (no heap traffic per frame). The full-visibility
    // path fits two frames at a time, one in each lane of lanes::F64x2 (wasm SIMD, or the
    // compiler's two-double vector natively, the same bits), and a lone frame with plain doubles,
    // by the same code: each lane sums over the markers in their order, so a frame's pose has the
    // same bits whichever way it was fitted, and no sum is split across lanes.
    using lanes::F64x2;
    std::vector<double> shapeCoords(3 * static_cast<std::size_t>(K));
    double *const ax = shapeCoords.data(), *const ay = ax + K, *const az = ay + K;  // shape, centred
    std::vector<F64x2> lab2(3 * static_cast<std::size_t>(K));   // two frames' markers (lab x, y, z per marker)
    std::vector<double> lab1(3 * static_cast<std::size_t>(K));  // one frame's
    std::vector<int> idx(K);
    std::vector<Eigen::Vector3d> labBuf(K), localBuf(K);  // the general path's visible markers
    Eigen::Matrix3Xd localN(3, K), labN(3, K);
    Eigen::Vector3d shapeMean;
    double shapeSs = 0.0;
    const double* xyz = trial.xyz.data();
    const std::size_t rowStride = static_cast<std::size_t>(trial.markers) * 3;
    auto rowOf = [&](int f) { return xyz + static_cast<std::size_t>(f) * rowStride; };
    // The value type's buffer, a lane of a value, and a value with one lane replaced (V = double:
    // the value itself).
    auto labOf = [&](auto zero) {
      if constexpr (std::is_same_v<decltype(zero), double>) return lab1.data();
      else return lab2.data();
    };
    auto laneOf = [](auto v, int i) {
      if constexpr (std::is_same_v<decltype(v), double>) return v;
      else return i ? v.lane1() : v.lane0();
    };
    auto setLane = [](auto& v, int i, double x) {
      if constexpr (std::is_same_v<std::decay_t<decltype(v)>, double>) v = x;
      else v = i ? F64x2::of(v.lane0(), x) : F64x2::of(x, v.lane1());
    };
    auto loadAt = [](auto zero, const double* const* rows, int o) {
      if constexpr (std::is_same_v<decltype(zero), double>) return rows[0][o];
      else return F64x2::of(rows[0][o], rows[1][o]);
    };
    // The reference shape's centred columns and their sum of squares are the same in every frame
    // with all markers visible: computed once per shape.
    auto setShape = [&](const Eigen::Matrix3Xd& sh) {
      shapeMean = sh.rowwise().mean();
      shapeSs = 0.0;
      for (int k = 0; k < K; ++k) {
        const Eigen::Vector3d c = sh.col(k) - shapeMean;
        ax[k] = c.x(); ay[k] = c.y(); az[k] = c.z();
        shapeSs += c.squaredNorm();
      }
    };
    // The rotation of full frame rows[0] (V = double) or of rows[0] and rows[1] (V = F64x2, lane
    // i the frame rows[i]) against the shape set by setShape: the markers read straight from the
    // trial into labOf(V), their centroid cb, H = sum_k a_k (b_k - cb)^T and G = sum_k |a_k|^2 +
    // |b_k - cb|^2, then QCP (rigid_fit.h) on H and G / 2, R row-major. ok[i]: lane i's rotation
    // is QCP's (else poseOf fits that frame with umeyama). With testVisible, false (and nothing
    // fitted) when a marker is missing in a frame. unit (may be null): QCP's unit quaternions.
    auto fitFull = [&](auto zero, const double* const* rows, auto* cb, auto* R, bool* ok, bool testVisible,
                       decltype(zero)* unit = nullptr) {
      using V = decltype(zero);
      const auto b = [](double x) { return lanes::broadcast<V>(x); };
      V* const lab = labOf(zero);
      V cx = zero, cy = zero, cz = zero;
      for (int k = 0; k < K; ++k) {
        const int o = 3 * markers[k];
        const V x = loadAt(zero, rows, o), y = loadAt(zero, rows, o + 1), z = loadAt(zero, rows, o + 2);
        lab[3 * k] = x; lab[3 * k + 1] = y; lab[3 * k + 2] = z;
        cx += x; cy += y; cz += z;
      }
      // A non-finite coordinate (a missing marker) makes its sum non-finite, and s - s is then
      // NaN, not 0. (A sum of finite coordinates that overflows ends the fast path too, to the
      // same effect: the general path.)
      if (testVisible) {
        const V s = cx + cy + cz;
        if (lanes::any(lanes::notEqual(s - s, zero))) return false;
      }
      const V n = b(static_cast<double>(K));
      cb[0] = cx / n; cb[1] = cy / n; cb[2] = cz / n;
      V h[9], g = zero;
      for (V& e : h) e = zero;
      for (int k = 0; k < K; ++k) {
        const V ux = lab[3 * k] - cb[0], uy = lab[3 * k + 1] - cb[1], uz = lab[3 * k + 2] - cb[2];
        const V xa = b(ax[k]), ya = b(ay[k]), za = b(az[k]);
        h[0] += xa * ux; h[1] += xa * uy; h[2] += xa * uz;
        h[3] += ya * ux; h[4] += ya * uy; h[5] += ya * uz;
        h[6] += za * ux; h[7] += za * uy; h[8] += za * uz;
        g += ux * ux + uy * uy + uz * uz;
      }
      ok[0] = ok[1] = false;
      if (!options.fastRotation) return true;
      const V E0 = b(0.5) * (b(shapeSs) + g);
      if constexpr (std::is_same_v<V, double>) ok[0] = qcpRotation(h, E0, R, unit);
      else qcpRotation(h, E0, R, ok, unit);
      return true;
    };
    // Lane i's pose from fitFull: Ri from R and ti = cb - Ri mean a; umeyama (the fallback) on
    // the frame's markers where QCP declined, its rotation then written into lane i of R.
    auto poseOf = [&](auto* R, const auto* cb, bool ok, int i, const Eigen::Matrix3Xd& sh, Eigen::Matrix3d& Ri,
                      Eigen::Vector3d& ti) {
      if (ok) {
        for (int r = 0; r < 9; ++r) Ri(r / 3, r % 3) = laneOf(R[r], i);
        ti = Eigen::Vector3d(laneOf(cb[0], i), laneOf(cb[1], i), laneOf(cb[2], i)) - Ri * shapeMean;
        return;
      }
      const auto* lab = labOf(R[0]);
      for (int j = 0; j < K; ++j)
        labN.col(j) = Eigen::Vector3d(laneOf(lab[3 * j], i), laneOf(lab[3 * j + 1], i), laneOf(lab[3 * j + 2], i));
      umeyamaRotation(sh, labN, Ri, ti);
      for (int r = 0; r < 9; ++r) setLane(R[r], i, Ri(r / 3, r % 3));
    };
    Eigen::Matrix3Xd firstLab(3, K);
    frameMatrix(fused ? first : fullFrames.front(), firstLab);
    const Eigen::Matrix3Xd firstCentred = firstLab.colwise() - firstLab.rowwise().mean();
    shape = firstCentred;
    if (planarity(shape) < options.collinearToleranceMm)
      return fail(Status::Collinear, "the segment's markers are (nearly) collinear: its orientation is undefined");
    std::vector<std::uint8_t> outlier(shapeFrames.size(), 0);
    std::vector<double> maxRes(shapeFrames.size()), dev(shapeFrames.size());
    // The shape frames' local coordinates summed per marker: two frames' in lanes (sum2, lane i
    // the frames fitted in lane i), a lone last frame's in sum1.
    std::vector<F64x2> sum2(3 * static_cast<std::size_t>(K));
    std::vector<double> sum1(3 * static_cast<std::size_t>(K));
    for (int pass = 0; pass < std::max(1, options.shapePasses); ++pass) {
      setShape(shape);
      std::fill(sum2.begin(), sum2.end(), F64x2::splat(0.0));
      std::fill(sum1.begin(), sum1.end(), 0.0);
      int used = 0;
      // Shape frames posed by fitFull (R, cb; their markers in labOf(V)), one or two: each in
      // local coordinates, R^T (b_k - t) = R^T (b_k - cb) + mean a (as t = cb - R mean a), added
      // to `sums` where keep, and its largest squared distance from the shape, worst.
      auto accumulate = [&](const auto* R, const auto* cb, auto keep, auto& worst, auto* sums) {
        using V = std::decay_t<decltype(worst)>;
        const auto b = [](double x) { return lanes::broadcast<V>(x); };
        const V* const lab = labOf(b(0.0));
        const V zero = b(0.0);
        worst = zero;
        for (int k = 0; k < K; ++k) {
          const V ux = lab[3 * k] - cb[0], uy = lab[3 * k + 1] - cb[1], uz = lab[3 * k + 2] - cb[2];
          const V lx = R[0] * ux + R[3] * uy + R[6] * uz + b(shapeMean.x());
          const V ly = R[1] * ux + R[4] * uy + R[7] * uz + b(shapeMean.y());
          const V lz = R[2] * ux + R[5] * uy + R[8] * uz + b(shapeMean.z());
          const V dx = lx - b(shape(0, k)), dy = ly - b(shape(1, k)), dz = lz - b(shape(2, k));
          worst = lanes::max(worst, dx * dx + dy * dy + dz * dz);
          sums[3 * k] += lanes::select(keep, lx, zero);
          sums[3 * k + 1] += lanes::select(keep, ly, zero);
          sums[3 * k + 2] += lanes::select(keep, lz, zero);
        }
      };
      // Where QCP declined, umeyama's rotation (poseOf writes it into R's lane).
      auto fallBack = [&](auto* R, const auto* cb, const bool* ok, int lanesUsed) {
        for (int i = 0; i < lanesUsed; ++i)
          if (!ok[i]) {
            Eigen::Matrix3d Ri;
            Eigen::Vector3d ti;
            poseOf(R, cb, false, i, shape, Ri, ti);
          }
      };
      std::size_t s = 0;
      for (; s + 1 < shapeFrames.size(); s += 2) {
        const double* rows[2] = {rowOf(shapeFrames[s]), rowOf(shapeFrames[s + 1])};
        F64x2 cb[3], R[9], worst;
        bool ok[2];
        fitFull(F64x2::splat(0.0), rows, cb, R, ok, false);
        fallBack(R, cb, ok, 2);
        const bool keep0 = !outlier[s], keep1 = !outlier[s + 1];
        accumulate(R, cb, lanes::notEqual(F64x2::of(keep0, keep1), F64x2::splat(0.0)), worst, sum2.data());
        maxRes[s] = std::sqrt(worst.lane0());
        maxRes[s + 1] = std::sqrt(worst.lane1());
        used += keep0 + keep1;
      }
      if (s < shapeFrames.size()) {
        const double* rows[1] = {rowOf(shapeFrames[s])};
        double cb[3], R[9], worst;
        bool ok[2];
        fitFull(0.0, rows, cb, R, ok, false);
        fallBack(R, cb, ok, 1);
        const bool keep = !outlier[s];
        accumulate(R, cb, keep, worst, sum1.data());
        maxRes[s] = std::sqrt(worst);
        used += keep;
      }
      if (used == 0) break;
      Eigen::Matrix3Xd mean(3, K);
      for (int k = 0; k < K; ++k)
        for (int c = 0; c < 3; ++c) mean(c, k) = (lanes::total(sum2[3 * k + c]) + sum1[3 * k + c]) / used;
      mean = mean.colwise() - mean.rowwise().mean();
      // Express the mean in the orientation of the first full frame (local axes = lab axes there).
      Eigen::Matrix3d R0;
      Eigen::Vector3d t0;
      fitPose(mean, firstCentred, options.fastRotation, R0, t0);
      shape = R0 * mean;
      // Frames far from the mean shape do not shape the next pass.
      const double med = upperMedian(maxRes, selectScratch);
      for (std::size_t s = 0; s < maxRes.size(); ++s) dev[s] = std::abs(maxRes[s] - med);
      const double thr = std::max(options.rigidityFloorMm, med + options.rigidityMadFactor * 1.4826 * upperMedian(dev, selectScratch));
      for (std::size_t s = 0; s < maxRes.size(); ++s) outlier[s] = maxRes[s] > thr;
    }
    out.shapeLocal = shape;
    out.shapeFrames = static_cast<int>(shapeFrames.size());

    // ---- per-frame poses ----------------------------------------------------------------------
    // Collinearity of each visible subset depends only on the mask: cache it for small clusters.
    std::vector<std::int8_t> maskCollinear;
    if (K <= kMaxCachedMarkers) maskCollinear.assign(std::size_t(1) << K, -1);
    auto subsetCollinear = [&](std::uint64_t m) {
      if (!maskCollinear.empty() && maskCollinear[m] >= 0) return maskCollinear[m] == 1;
      Eigen::Matrix3Xd pts(3, __builtin_popcountll(m));
      int j = 0;
      for (int k = 0; k < K; ++k)
        if (m & (1ULL << k)) pts.col(j++) = shape.col(k);
      const bool c = planarity(pts) < options.collinearToleranceMm;
      if (!maskCollinear.empty()) maskCollinear[m] = c ? 1 : 0;
      return c;
    };
    // Hot loop: plain fixed-size arithmetic over the visible markers, no heap traffic. Frames with
    // every marker visible (the usual case) take the fast path above (fitFull): the markers
    // are read straight from the trial with no gather.
    maxima.clear();
    maxima.reserve(static_cast<std::size_t>(last - first + 1));
    bool gapFound = false;
    setShape(shape);
    // The residuals of fitFull's frames (R, cb; the markers in labOf(V)): R a_k + t - b_k =
    // R (a_k - mean a) - (b_k - cb), as t = cb - R mean a, in marker order in each lane: their sum
    // of squares ss and the first largest, worst, at marker worstK (a double).
    auto residuals = [&](const auto* R, const auto* cb, auto& ss, auto& worst, auto& worstK) {
      using V = std::decay_t<decltype(ss)>;
      const auto b = [](double x) { return lanes::broadcast<V>(x); };
      const V* const lab = labOf(b(0.0));
      ss = b(0.0);
      worst = b(-1.0);
      worstK = b(-1.0);
      for (int k = 0; k < K; ++k) {
        const V xa = b(ax[k]), ya = b(ay[k]), za = b(az[k]);
        const V rx = R[0] * xa + R[1] * ya + R[2] * za - (lab[3 * k] - cb[0]);
        const V ry = R[3] * xa + R[4] * ya + R[5] * za - (lab[3 * k + 1] - cb[1]);
        const V rz = R[6] * xa + R[7] * ya + R[8] * za - (lab[3 * k + 2] - cb[2]);
        const V r2 = rx * rx + ry * ry + rz * rz;
        ss += r2;
        const auto larger = lanes::greater(r2, worst);
        worst = lanes::select(larger, r2, worst);
        worstK = lanes::select(larger, b(static_cast<double>(k)), worstK);
      }
    };
    // A frame's rotation as a unit quaternion: QCP's (w, x, y, z) where it fitted the frame (ok),
    // else converted from R (umeyama's, and the frames with markers missing).
    auto quaternionOf = [](bool ok, double w, double x, double y, double z, const Eigen::Matrix3d& R) {
      return ok ? Eigen::Quaterniond(w, x, y, z) : Eigen::Quaterniond(R).normalized();
    };
    // Frame f's residuals into the output (its pose is written where it is found): their RMS and
    // largest, and the marker of the largest.
    auto keepResiduals = [&](int f, double rms, double largest, int worstK) {
      out.rmsResidualMm[f] = rms;
      out.maxResidualMm[f] = largest;
      out.worstMarker[f] = worstK;
      out.issue[f] = FrameIssue::None;
      maxima.push_back(largest);
    };
    int f = first;
    // The full-visibility path fits two frames at a time (fitFull in two lanes); a frame with a
    // marker missing ends it.
    if (fused) {
      for (; f + 1 <= last; f += 2) {
        const double* rows[2] = {rowOf(f), rowOf(f + 1)};
        F64x2 cb[3], R[9], unit[4];
        bool ok[2];
        if (!fitFull(F64x2::splat(0.0), rows, cb, R, ok, true, unit)) { gapFound = true; break; }
        for (int i = 0; i < 2; ++i) {
          poseOf(R, cb, ok[i], i, shape, poseR[f + i], poseT[f + i]);
          poseQ[f + i] = quaternionOf(ok[i], laneOf(unit[0], i), laneOf(unit[1], i), laneOf(unit[2], i),
                                      laneOf(unit[3], i), poseR[f + i]);
        }
        F64x2 ss, worst, worstK;
        residuals(R, cb, ss, worst, worstK);
        const F64x2 rms = lanes::sqrt(ss / F64x2::splat(static_cast<double>(K))), largest = lanes::sqrt(worst);
        for (int i = 0; i < 2; ++i) {
          out.visibleCount[f + i] = static_cast<std::uint8_t>(K);
          keepResiduals(f + i, laneOf(rms, i), laneOf(largest, i), static_cast<int>(laneOf(worstK, i)));
        }
      }
    }
    for (; f <= last && !gapFound; ++f) {
      const std::uint64_t m = fused ? full : mask[f];
      const int n = fused ? K : out.visibleCount[f];
      Eigen::Matrix3d R;
      Eigen::Vector3d t;
      Eigen::Quaterniond q;
      double ss = 0.0, worst = -1.0;
      int worstK = -1;
      if (m == full) {
        const double* rows[1] = {rowOf(f)};
        double cb[3], Rr[9], at, unit[4];
        bool ok[2];
        if (!fitFull(0.0, rows, cb, Rr, ok, fused, unit)) { gapFound = true; break; }
        if (fused) out.visibleCount[f] = static_cast<std::uint8_t>(K);
        poseOf(Rr, cb, ok[0], 0, shape, R, t);
        q = quaternionOf(ok[0], unit[0], unit[1], unit[2], unit[3], R);
        residuals(Rr, cb, ss, worst, at);
        worstK = static_cast<int>(at);
      } else {
        if (n < 3 || subsetCollinear(m)) {
          out.issue[f] = n < 3 ? FrameIssue::TooFewMarkers : FrameIssue::Collinear;
          poseR[f].setIdentity();
          poseT[f].setZero();
          poseQ[f].setIdentity();
          continue;
        }
        Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
        int j = 0;
        for (int k = 0; k < K; ++k)
          if (m & (1ULL << k)) {
            idx[j] = k;
            localBuf[j] = shape.col(k);
            labBuf[j] = trial.at(f, markers[k]);
            ca += localBuf[j];
            cb += labBuf[j];
            ++j;
          }
        ca /= n;
        cb /= n;
        Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
        double G = 0.0;
        for (int c = 0; c < n; ++c) {
          const Eigen::Vector3d a = localBuf[c] - ca, b = labBuf[c] - cb;
          H.noalias() += a * b.transpose();
          G += a.squaredNorm() + b.squaredNorm();
        }
        if (options.fastRotation && qcpRotation(H, 0.5 * G, R)) {
          t = cb - R * ca;
        } else {
          for (int c = 0; c < n; ++c) { localN.col(c) = localBuf[c]; labN.col(c) = labBuf[c]; }
          umeyamaRotation(localN.leftCols(n), labN.leftCols(n), R, t);
        }
        for (int c = 0; c < n; ++c) {
          const double r2 = (R * localBuf[c] + t - labBuf[c]).squaredNorm();
          ss += r2;
          if (r2 > worst) { worst = r2; worstK = idx[c]; }
        }
        q = quaternionOf(false, 0, 0, 0, 0, R);
      }
      poseR[f] = R;
      poseT[f] = t;
      poseQ[f] = q;
      keepResiduals(f, std::sqrt(ss / n), std::sqrt(worst), worstK);
    }
    if (fused && gapFound) { fused = false; continue; }  // a marker missing: the general path
    break;
  }
  // ---- rigidity: frames whose worst marker residual is an outlier ---------------------------
  // (util/selection.h: exact medians in about one pass over the frames.)
  const double med = upperMedian(maxima, selectScratch);
  for (double& x : maxima) x = std::abs(x - med);
  out.rigidityThresholdMm = std::max(options.rigidityFloorMm, med + options.rigidityMadFactor * 1.4826 * upperMedian(maxima, selectScratch));
  // One pass: the frames' classification, and the noise from the full frames that keep a pose.
  double noiseSs = 0, noiseDof = 0;
  for (int f = first; f <= last; ++f) {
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
  out.framesExcluded = F - (last - first + 1);
  if (out.framesWithPose == 0) return fail(Status::TooFewFrames, "no frame has a usable pose of the segment");
  // ---- near-collinearity relative to the noise ----------------------------------------------
  // With isotropic noise sigma per coordinate, the least-squares pose's rotation error has
  // covariance sigma^2 J^-1, J = sum_k (|a_k|^2 I - a_k a_k^T) the shape's inertia; about the
  // principal line (largest scatter eigenvalue lambda1) J = lambda2 + lambda3, so the rotation
  // about the line is known to sigma / sqrt(lambda2 + lambda3) rad per frame. An absolute
  // spread test (collinearToleranceMm) cannot see this: 5 mm off a 150 mm line is fine at
  // 0.1 mm noise and several degrees per frame at 1 mm.
  {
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
      return fail(Status::Collinear, buf);
    }
  }
  return out;
}

}  // namespace jointfit
