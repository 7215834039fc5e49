#include "pose/pose.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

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
    for (std::size_t f = 0; f < out.R.size(); ++f) { Rw[f].setIdentity(); tw[f].setZero(); }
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
  Eigen::Matrix3d* const poseR = out.R.writable();
  Eigen::Vector3d* const poseT = out.t.writable();
  for (int f = 0; f < F; ++f)
    if (f < first || f > last) { poseR[f].setIdentity(); poseT[f].setZero(); }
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
    // Buffers of the fixed-size hot loops below (no heap traffic per frame). A full frame's markers
    // and the shape's centred columns are kept as coordinate arrays (structure of arrays), so that
    // the sums over markers take two markers at a time (lanes::F64x2: wasm SIMD, or the compiler's
    // two-double vector natively, the same bits): lane 0 the even markers, lane 1 the odd ones, an
    // odd last marker added into lane 0, then the two lanes added.
    std::vector<Eigen::Vector3d> labBuf(K), localBuf(K);
    // Two frames' markers (slots 0 and 1: the full-visibility path fits two frames at a time).
    std::vector<double> coords(9 * static_cast<std::size_t>(K));
    double *const ax = coords.data(), *const ay = ax + K, *const az = ay + K;  // shape, centred
    double* const labSlot[2] = {az + K, az + 4 * K};                          // a frame's markers, lab: x, y, z
    std::vector<int> idx(K);
    Eigen::Matrix3Xd localN(3, K), labN(3, K);
    Eigen::Vector3d shapeMean;
    double shapeSs = 0.0;
    const double* xyz = trial.xyz.data();
    const std::size_t rowStride = static_cast<std::size_t>(trial.markers) * 3;
    using lanes::F64x2;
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
    // The sums of full frame f against the shape set by setShape: the markers read straight from
    // the trial into slot `slot` (x, y, z arrays), their centroid cb; H = sum_k a_k (b_k - cb)^T
    // and G = sum |a_k|^2 + |b_k - cb|^2, two markers at a time. With testVisible, false (and no
    // sums) when a marker is missing in the frame.
    auto frameSums = [&](int f, int slot, Eigen::Vector3d& cb, Eigen::Matrix3d& H, double& G, bool testVisible) {
      double *const bx = labSlot[slot], *const by = bx + K, *const bz = by + K;
      const double* row = xyz + static_cast<std::size_t>(f) * rowStride;
      double cx = 0.0, cy = 0.0, cz = 0.0;
      for (int k = 0; k < K; ++k) {
        const double* p = row + 3 * markers[k];
        bx[k] = p[0]; by[k] = p[1]; bz[k] = p[2];
        cx += p[0]; cy += p[1]; cz += p[2];
      }
      // A non-finite coordinate (a missing marker) makes its sum non-finite. (A sum of finite
      // coordinates that overflows ends the fast path too, to the same effect: the general path.)
      if (testVisible && !std::isfinite(cx + cy + cz)) return false;
      cb = Eigen::Vector3d(cx, cy, cz) / K;
      // One marker (doubles) or two (F64x2) into the nine sums of H (row-major) and G's.
      auto add = [](auto xa, auto ya, auto za, auto ux, auto uy, auto uz, auto* h, auto& g) {
        h[0] += xa * ux; h[1] += xa * uy; h[2] += xa * uz;
        h[3] += ya * ux; h[4] += ya * uy; h[5] += ya * uz;
        h[6] += za * ux; h[7] += za * uy; h[8] += za * uz;
        g += ux * ux + uy * uy + uz * uz;
      };
      F64x2 h2[9], g2 = F64x2::splat(0.0);
      for (F64x2& v : h2) v = F64x2::splat(0.0);
      const F64x2 cx2 = F64x2::splat(cb.x()), cy2 = F64x2::splat(cb.y()), cz2 = F64x2::splat(cb.z());
      int k = 0;
      for (; k + 1 < K; k += 2)
        add(F64x2::load(ax + k), F64x2::load(ay + k), F64x2::load(az + k), F64x2::load(bx + k) - cx2,
            F64x2::load(by + k) - cy2, F64x2::load(bz + k) - cz2, h2, g2);
      double h[9], g = g2.lane0();
      for (int i = 0; i < 9; ++i) h[i] = h2[i].lane0();
      if (k < K) add(ax[k], ay[k], az[k], bx[k] - cb.x(), by[k] - cb.y(), bz[k] - cb.z(), h, g);
      H << h[0] + h2[0].lane1(), h[1] + h2[1].lane1(), h[2] + h2[2].lane1(), h[3] + h2[3].lane1(), h[4] + h2[4].lane1(),
          h[5] + h2[5].lane1(), h[6] + h2[6].lane1(), h[7] + h2[7].lane1(), h[8] + h2[8].lane1();
      G = shapeSs + (g + g2.lane1());
      return true;
    };
    // The pose of `sh` from a frame's sums (slot: its markers, for umeyama, the fallback); `fitted`:
    // QCP's rotation already found.
    auto finishPose = [&](const Eigen::Matrix3Xd& sh, int slot, const Eigen::Vector3d& cb, Eigen::Matrix3d& R,
                          Eigen::Vector3d& t, bool fitted) {
      if (fitted) {
        t = cb - R * shapeMean;
        return;
      }
      const double *const bx = labSlot[slot], *const by = bx + K, *const bz = by + K;
      for (int j = 0; j < K; ++j) labN.col(j) = Eigen::Vector3d(bx[j], by[j], bz[j]);
      umeyamaRotation(sh, labN, R, t);
    };
    // Pose of `sh` in full frame f (its markers in slot 0): QCP, with umeyama as the fallback.
    auto fullFramePose = [&](const Eigen::Matrix3Xd& sh, int f, Eigen::Vector3d& cb, Eigen::Matrix3d& R, Eigen::Vector3d& t,
                             bool testVisible) {
      Eigen::Matrix3d H;
      double G;
      if (!frameSums(f, 0, cb, H, G, testVisible)) return false;
      finishPose(sh, 0, cb, R, t, options.fastRotation && qcpRotation(H, 0.5 * G, R));
      return true;
    };
    // The same for full frames f0 and f1 at once (slots 0 and 1), QCP in two lanes
    // (qcpRotation2: the same bits as two calls of qcpRotation).
    auto fullFramePose2 = [&](const Eigen::Matrix3Xd& sh, int f0, int f1, Eigen::Vector3d* cb, Eigen::Matrix3d* R,
                              Eigen::Vector3d* t, bool testVisible) {
      Eigen::Matrix3d H[2];
      double G[2];
      if (!frameSums(f0, 0, cb[0], H[0], G[0], testVisible) || !frameSums(f1, 1, cb[1], H[1], G[1], testVisible)) return false;
      bool fitted[2] = {false, false};
      if (options.fastRotation) qcpRotation2(H[0], 0.5 * G[0], H[1], 0.5 * G[1], R[0], R[1], fitted);
      finishPose(sh, 0, cb[0], R[0], t[0], fitted[0]);
      finishPose(sh, 1, cb[1], R[1], t[1], fitted[1]);
      return true;
    };
    Eigen::Matrix3Xd firstLab(3, K);
    frameMatrix(fused ? first : fullFrames.front(), firstLab);
    const Eigen::Matrix3Xd firstCentred = firstLab.colwise() - firstLab.rowwise().mean();
    shape = firstCentred;
    if (planarity(shape) < options.collinearToleranceMm)
      return fail(Status::Collinear, "the segment's markers are (nearly) collinear: its orientation is undefined");
    std::vector<std::uint8_t> outlier(shapeFrames.size(), 0);
    std::vector<double> maxRes(shapeFrames.size()), dev(shapeFrames.size());
    std::vector<Eigen::Vector3d> sum(K);
    for (int pass = 0; pass < std::max(1, options.shapePasses); ++pass) {
      setShape(shape);
      std::fill(sum.begin(), sum.end(), Eigen::Vector3d::Zero());
      int used = 0;
      // Shape frame s posed (its markers in slot `slot`): the frame in local coordinates,
      // R^T (b_k - t), added to the sums, and its largest distance from the shape.
      auto accumulate = [&](std::size_t s, int slot, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
        const double *const bx = labSlot[slot], *const by = bx + K, *const bz = by + K;
        double worst = 0.0;
        const bool keep = !outlier[s];
        for (int k = 0; k < K; ++k) {
          const Eigen::Vector3d aligned = R.transpose() * (Eigen::Vector3d(bx[k], by[k], bz[k]) - t);
          worst = std::max(worst, (aligned - shape.col(k)).squaredNorm());
          if (keep) sum[k] += aligned;
        }
        maxRes[s] = std::sqrt(worst);
        used += keep;
      };
      std::size_t s = 0;
      for (; s + 1 < shapeFrames.size(); s += 2) {
        Eigen::Matrix3d R[2];
        Eigen::Vector3d t[2], cb[2];
        fullFramePose2(shape, shapeFrames[s], shapeFrames[s + 1], cb, R, t, false);
        accumulate(s, 0, R[0], t[0]);
        accumulate(s + 1, 1, R[1], t[1]);
      }
      if (s < shapeFrames.size()) {
        Eigen::Matrix3d R;
        Eigen::Vector3d t, cb;
        fullFramePose(shape, shapeFrames[s], cb, R, t, false);
        accumulate(s, 0, R, t);
      }
      if (used == 0) break;
      Eigen::Matrix3Xd mean(3, K);
      for (int k = 0; k < K; ++k) mean.col(k) = sum[k] / used;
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
    // every marker visible (the usual case) take the fast path above (fullFramePose): the markers
    // are read straight from the trial with no gather.
    maxima.clear();
    maxima.reserve(static_cast<std::size_t>(last - first + 1));
    bool gapFound = false;
    setShape(shape);
    // A full frame's residuals, its markers in slot `slot`: R a_k + t - b_k = R (a_k - mean a) -
    // (b_k - cb), as t = cb - R mean a, two markers at a time. Each lane keeps its sum and its
    // first largest residual (with its marker, as a double), and the lanes are merged into the
    // first largest overall.
    auto fullFrameResidual = [&](int slot, const Eigen::Matrix3d& R, const Eigen::Vector3d& cb, double& ss, double& worst,
                                 int& worstK) {
      const double *const bx = labSlot[slot], *const by = bx + K, *const bz = by + K;
      auto residual2 = [&](auto xa, auto ya, auto za, auto ux, auto uy, auto uz) {
        using V = decltype(xa);
        const auto b = [](double v) { return lanes::broadcast<V>(v); };
        const V rx = b(R(0, 0)) * xa + b(R(0, 1)) * ya + b(R(0, 2)) * za - (ux - b(cb.x()));
        const V ry = b(R(1, 0)) * xa + b(R(1, 1)) * ya + b(R(1, 2)) * za - (uy - b(cb.y()));
        const V rz = b(R(2, 0)) * xa + b(R(2, 1)) * ya + b(R(2, 2)) * za - (uz - b(cb.z()));
        return rx * rx + ry * ry + rz * rz;
      };
      F64x2 ss2 = F64x2::splat(0.0), worst2 = F64x2::splat(-1.0), at2 = F64x2::splat(-1.0);
      F64x2 k2 = F64x2::of(0.0, 1.0);
      const F64x2 two = F64x2::splat(2.0);
      int k = 0;
      for (; k + 1 < K; k += 2, k2 += two) {
        const F64x2 r2 = residual2(F64x2::load(ax + k), F64x2::load(ay + k), F64x2::load(az + k), F64x2::load(bx + k),
                                   F64x2::load(by + k), F64x2::load(bz + k));
        ss2 += r2;
        const auto larger = lanes::greater(r2, worst2);
        worst2 = lanes::select(larger, r2, worst2);
        at2 = lanes::select(larger, k2, at2);
      }
      ss = ss2.lane0();
      // The first largest of the two lanes: lane 1 when larger, or as large at an earlier marker.
      const double w0 = worst2.lane0(), w1 = worst2.lane1(), i0 = at2.lane0(), i1 = at2.lane1();
      const bool odd = w1 > w0 || (w1 == w0 && i1 >= 0 && (i0 < 0 || i1 < i0));
      worst = odd ? w1 : w0;
      worstK = static_cast<int>(odd ? i1 : i0);
      if (k < K) {
        const double r2 = residual2(ax[k], ay[k], az[k], bx[k], by[k], bz[k]);
        ss += r2;
        if (r2 > worst) { worst = r2; worstK = k; }
      }
      ss += ss2.lane1();
    };
    // Frame f's pose and residuals (n markers) into the output.
    auto keepPose = [&](int f, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double ss, double worst, int worstK,
                        int n) {
      poseR[f] = R;
      poseT[f] = t;
      out.rmsResidualMm[f] = std::sqrt(ss / n);
      out.maxResidualMm[f] = std::sqrt(worst);
      out.worstMarker[f] = worstK;
      out.issue[f] = FrameIssue::None;
      maxima.push_back(out.maxResidualMm[f]);
    };
    int f = first;
    // The full-visibility path fits two frames at a time (fullFramePose2); a frame with a marker
    // missing ends it.
    if (fused) {
      for (; f + 1 <= last; f += 2) {
        Eigen::Matrix3d R[2];
        Eigen::Vector3d t[2], cb[2];
        if (!fullFramePose2(shape, f, f + 1, cb, R, t, true)) { gapFound = true; break; }
        for (int i = 0; i < 2; ++i) {
          double ss, worst;
          int worstK;
          out.visibleCount[f + i] = static_cast<std::uint8_t>(K);
          fullFrameResidual(i, R[i], cb[i], ss, worst, worstK);
          keepPose(f + i, R[i], t[i], ss, worst, worstK, K);
        }
      }
    }
    for (; f <= last && !gapFound; ++f) {
      const std::uint64_t m = fused ? full : mask[f];
      const int n = fused ? K : out.visibleCount[f];
      Eigen::Matrix3d R;
      Eigen::Vector3d t;
      double ss = 0.0, worst = -1.0;
      int worstK = -1;
      if (m == full) {
        Eigen::Vector3d cb;
        if (!fullFramePose(shape, f, cb, R, t, fused)) { gapFound = true; break; }
        if (fused) out.visibleCount[f] = static_cast<std::uint8_t>(K);
        fullFrameResidual(0, R, cb, ss, worst, worstK);
      } else {
        if (n < 3 || subsetCollinear(m)) {
          out.issue[f] = n < 3 ? FrameIssue::TooFewMarkers : FrameIssue::Collinear;
          poseR[f].setIdentity();
          poseT[f].setZero();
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
      }
      keepPose(f, R, t, ss, worst, worstK, n);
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
