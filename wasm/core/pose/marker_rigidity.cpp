#include "pose/marker_rigidity.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace jointfit {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMinFrames = 10;            // frames a marker (or pair) needs to be assessed
constexpr int kAngleDegree = 3;           // the "smooth function of the angle": a cubic
constexpr double kMinTriplePlanarityMm = 2.0;  // seed triples closer to a line are skipped (PoseOptions' floor)

// Fraction of the variance of the rows of D (frames x dims, already centred) explained by a
// cubic polynomial of the angle, fitted by least squares per column. NaN: fewer than
// kMinFrames frames with an angle, or no angle variation.
double angleR2(const Eigen::MatrixXd& D, const std::vector<double>& angle) {
  const int n = static_cast<int>(D.rows());
  std::vector<int> rows;
  for (int i = 0; i < n; ++i)
    if (std::isfinite(angle[static_cast<std::size_t>(i)])) rows.push_back(i);
  const int m = static_cast<int>(rows.size());
  if (m < kMinFrames) return kNaN;
  double mean = 0, sd = 0;
  for (int i : rows) mean += angle[static_cast<std::size_t>(i)];
  mean /= m;
  for (int i : rows) sd += std::pow(angle[static_cast<std::size_t>(i)] - mean, 2);
  sd = std::sqrt(sd / m);
  if (!(sd > 1e-9)) return kNaN;
  static_assert(kAngleDegree == 3, "the design rows below are a cubic's");
  // Least squares through the normal equations, (A^T A) X = A^T Y with A's rows the powers of
  // the standardised angle (which keeps the 4 x 4 system well conditioned), Y the rows of D
  // centred over these frames (the fit's constant term absorbs the mean). The fitted sum of
  // squares is |A X|^2 = sum_c (A^T Y)_c . X_c. A 4 x 4 column-pivoting QR solves it, so too
  // few distinct angles still give the projection (onto the powers they span).
  using Row = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, 3>;
  const int dims = static_cast<int>(D.cols());
  if (dims > 3) return kNaN;
  Row ym = Row::Zero(dims);
  for (int i : rows) ym += D.row(i);
  ym /= m;
  Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
  Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, 3> AtY = Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, 3>::Zero(4, dims);
  double total = 0;
  for (int i : rows) {
    const double u = (angle[static_cast<std::size_t>(i)] - mean) / sd;
    const Eigen::Vector4d a(1.0, u, u * u, u * u * u);
    const Row y = D.row(i) - ym;
    AtA.noalias() += a * a.transpose();
    AtY.noalias() += a * y;
    total += y.squaredNorm();
  }
  if (!(total > 0)) return kNaN;
  // Pivots below 1e-10 of the largest are taken as zero: a cubic in the standardised angle keeps
  // its smallest well above that, and rounding leaves a rank-deficient design's (fewer than four
  // distinct angles) near 1e-16.
  Eigen::ColPivHouseholderQR<Eigen::Matrix4d> qr(AtA);
  qr.setThreshold(1e-10);
  const Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, 3> X = qr.solve(AtY);
  const double fitted = AtY.cwiseProduct(X).sum();
  return std::min(1.0, std::max(0.0, fitted) / total);
}

bool flagged(const MarkerMotion& m, const MarkerRigidityOptions& o) {
  if (!(m.motionMm >= o.minMotionMm)) return false;
  const double ratio = m.rmsMm / std::max(m.expectedRmsMm, 1e-12);
  if (ratio >= o.strongRatio) return true;
  return ratio >= o.ratio && std::isfinite(m.angleR2) && m.angleR2 >= o.minAngleR2;
}
double ratioOf(const MarkerMotion& m) { return m.rmsMm / std::max(m.expectedRmsMm, 1e-12); }

void finish(MarkerMotion& m) {
  m.motionMm = std::sqrt(std::max(0.0, m.rmsMm * m.rmsMm - m.expectedRmsMm * m.expectedRmsMm));
}

// The core's poses and what the test needs of them.
struct Core {
  std::vector<int> markers;
  SegmentPoses poses;
  double sigma = 0;        // per-coordinate noise SD (mm)
  Eigen::Matrix3d Jinv;    // inverse inertia of the reference shape about its centroid (mm^-2)
  bool ok = false;
};

Core makeCore(const Trial& trial, const std::vector<int>& markers, int first, int last, const PoseOptions& po) {
  Core c;
  c.markers = markers;
  c.poses = estimatePoses(trial, markers, first, last, po);
  if (c.poses.status != Status::Ok) return c;
  const int n = static_cast<int>(markers.size());
  double ss = 0, dof = 0;
  for (int f = first; f <= last; ++f) {
    if (!c.poses.hasPose(f) || c.poses.visibleCount[f] != n) continue;
    ss += n * c.poses.rmsResidualMm[f] * c.poses.rmsResidualMm[f];
    dof += 3.0 * n - 6.0;
  }
  if (!(dof > 0)) return c;
  c.sigma = std::sqrt(ss / dof);
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d a = c.poses.shapeLocal.col(k);
    J += a.squaredNorm() * Eigen::Matrix3d::Identity() - a * a.transpose();
  }
  c.Jinv = J.inverse();
  c.ok = c.Jinv.allFinite();
  return c;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// Marker `m` in the core's frame over the frames where the core is complete and m visible.
MarkerMotion testAgainst(const Trial& trial, const Core& core, int m, int first, int last,
                         const std::vector<double>* angle) {
  MarkerMotion out;
  out.marker = m;
  out.relativeTo = core.markers;
  const int n = static_cast<int>(core.markers.size());
  std::vector<Eigen::Vector3d> p;
  std::vector<double> ang;
  for (int f = first; f <= last; ++f) {
    if (!core.poses.hasPose(f) || core.poses.visibleCount[f] != n || !trial.visible(f, m)) continue;
    p.push_back(core.poses.R[f].transpose() * (trial.at(f, m) - core.poses.t[f]));
    ang.push_back(angle ? (*angle)[static_cast<std::size_t>(f)] : kNaN);
  }
  out.frames = static_cast<int>(p.size());
  if (out.frames < kMinFrames) { out.rmsMm = out.expectedRmsMm = kNaN; out.angleR2 = kNaN; return out; }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : p) mean += x;
  mean /= out.frames;
  Eigen::MatrixXd D(out.frames, 3);
  double ss = 0;
  for (int i = 0; i < out.frames; ++i) {
    D.row(i) = (p[static_cast<std::size_t>(i)] - mean).transpose();
    ss += D.row(i).squaredNorm();
  }
  out.rmsMm = std::sqrt(ss / out.frames);
  // E|p_f - mean|^2 = sigma^2 (3 + 3/n + tr([p]x J^-1 [p]x^T)) (header).
  const Eigen::Matrix3d P = skew(mean);
  const double lever = (P * core.Jinv * P.transpose()).trace();
  out.expectedRmsMm = core.sigma * std::sqrt(3.0 + 3.0 / n + lever);
  out.angleR2 = angle ? angleR2(D, ang) : kNaN;
  finish(out);
  return out;
}

double distanceSd(const Trial& trial, int a, int b, int first, int last) {
  int n = 0;
  double s = 0, s2 = 0, shift = 0;
  for (int f = first; f <= last; ++f) {
    if (!trial.visible(f, a) || !trial.visible(f, b)) continue;
    const double d = (trial.at(f, a) - trial.at(f, b)).norm();
    if (n == 0) shift = d;
    s += d - shift;
    s2 += (d - shift) * (d - shift);
    ++n;
  }
  if (n < kMinFrames) return kInf;
  return std::sqrt(std::max(0.0, (s2 - s * s / n) / (n - 1)));
}

// The three-marker test (header): marker c's identifiable position (x along a->b, r from the
// line) from the three distances, its RMS displacement, and the noise from var(d_ab) / 2.
MarkerMotion triangleTest(const Trial& trial, int c, int a, int b, int first, int last,
                          const std::vector<double>* angle) {
  MarkerMotion out;
  out.marker = c;
  out.relativeTo = {a, b};
  out.triangle = true;
  std::vector<double> xs, rs, dab, ang;
  for (int f = first; f <= last; ++f) {
    if (!trial.visible(f, a) || !trial.visible(f, b) || !trial.visible(f, c)) continue;
    const double ab = (trial.at(f, a) - trial.at(f, b)).norm();
    const double ac = (trial.at(f, a) - trial.at(f, c)).norm();
    const double bc = (trial.at(f, b) - trial.at(f, c)).norm();
    if (!(ab > 0)) continue;
    const double x = (ac * ac - bc * bc + ab * ab) / (2 * ab);
    xs.push_back(x);
    rs.push_back(std::sqrt(std::max(0.0, ac * ac - x * x)));
    dab.push_back(ab);
    ang.push_back(angle ? (*angle)[static_cast<std::size_t>(f)] : kNaN);
  }
  out.frames = static_cast<int>(xs.size());
  if (out.frames < kMinFrames) { out.rmsMm = out.expectedRmsMm = out.angleR2 = kNaN; return out; }
  const int N = out.frames;
  double mx = 0, mr = 0, md = 0;
  for (int i = 0; i < N; ++i) { mx += xs[i]; mr += rs[i]; md += dab[i]; }
  mx /= N; mr /= N; md /= N;
  Eigen::MatrixXd D(N, 2);
  double ss = 0, vd = 0;
  for (int i = 0; i < N; ++i) {
    D(i, 0) = xs[i] - mx;
    D(i, 1) = rs[i] - mr;
    ss += D.row(i).squaredNorm();
    vd += (dab[i] - md) * (dab[i] - md);
  }
  out.rmsMm = std::sqrt(ss / N);
  const double sigma2 = vd / (N - 1) / 2.0;  // var(d_ab) = 2 sigma^2
  // x and r each see c's own noise (1) and the line's noise, a and b weighted by where c
  // projects on it (s = x / d_ab): var = sigma^2 (1 + (1 - s)^2 + s^2) per component.
  const double s = md > 0 ? mx / md : 0.5;
  out.expectedRmsMm = std::sqrt(sigma2 * 2.0 * (1.0 + (1 - s) * (1 - s) + s * s));
  out.angleR2 = angle ? angleR2(D, ang) : kNaN;
  finish(out);
  return out;
}

std::string joinLabels(const Trial& trial, const std::vector<int>& idx) {
  std::string s;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    if (i) s += ",";
    s += static_cast<std::size_t>(idx[i]) < trial.labels.size() ? trial.labels[idx[i]] : "M" + std::to_string(idx[i] + 1);
  }
  return s;
}

ClusterRigidity assessOn(const Trial& trial, const std::vector<int>& markers, int first, int last,
                         const std::vector<double>* angleDeg, const MarkerRigidityOptions& o);

}  // namespace

ClusterRigidity assessMarkerRigidity(const Trial& trial, const std::vector<int>& markers, int first, int last,
                                     const std::vector<double>* angleDeg, const MarkerRigidityOptions& o) {
  if (first < 0) first = 0;
  if (last < 0 || last >= trial.frames) last = trial.frames - 1;
  const int span = last - first + 1;
  const int K = static_cast<int>(markers.size());
  bool valid = K >= 3 && span > 0;
  for (int m : markers) valid = valid && m >= 0 && m < trial.markers;
  if (!valid || o.maxFrames < kMinFrames || span <= o.maxFrames) return assessOn(trial, markers, first, last, angleDeg, o);
  // A long range: the cluster's markers on maxFrames evenly spaced frames, as a trial of their own.
  const int n = o.maxFrames;
  Trial sub;
  sub.frames = n;
  sub.markers = K;
  sub.rateHz = trial.rateHz;
  sub.xyz.resize(static_cast<std::size_t>(n) * K * 3);
  for (int k = 0; k < K; ++k) sub.labels.push_back(trial.labels[markers[k]]);
  std::vector<double> angle;
  if (angleDeg && angleDeg->size() == static_cast<std::size_t>(trial.frames)) angle.resize(n);
  for (int j = 0; j < n; ++j) {
    const int f = first + static_cast<int>(static_cast<long long>(j) * (span - 1) / (n - 1));
    for (int k = 0; k < K; ++k) {
      const double* p = &trial.xyz[(static_cast<std::size_t>(f) * trial.markers + markers[k]) * 3];
      std::copy(p, p + 3, &sub.xyz[(static_cast<std::size_t>(j) * K + k) * 3]);
    }
    if (!angle.empty()) angle[j] = (*angleDeg)[static_cast<std::size_t>(f)];
  }
  std::vector<int> local(K);
  for (int k = 0; k < K; ++k) local[k] = k;
  ClusterRigidity out = assessOn(sub, local, 0, n - 1, angle.empty() ? nullptr : &angle, o);
  // Back to the trial's marker indices.
  for (int& m : out.core) m = markers[m];
  for (int& m : out.nonRigid) m = markers[m];
  for (MarkerMotion& mm : out.markers) {
    if (mm.marker >= 0) mm.marker = markers[mm.marker];
    for (int& r : mm.relativeTo) r = markers[r];
  }
  return out;
}

namespace {

ClusterRigidity assessOn(const Trial& trial, const std::vector<int>& markers, int first, int last,
                         const std::vector<double>* angleDeg, const MarkerRigidityOptions& o) {
  ClusterRigidity out;
  const int K = static_cast<int>(markers.size());
  if (K < 3) { out.message = "fewer than 3 markers"; return out; }
  if (first < 0) first = 0;
  if (last < 0 || last >= trial.frames) last = trial.frames - 1;
  if (first > last) { out.message = "empty frame range"; return out; }
  for (int m : markers)
    if (m < 0 || m >= trial.markers) { out.message = "marker index out of range"; return out; }
  if (angleDeg && angleDeg->size() != static_cast<std::size_t>(trial.frames)) angleDeg = nullptr;
  PoseOptions po = o.pose;
  po.maxShapeFrames = std::max(1, std::min(po.maxShapeFrames, o.coreShapeFrames));

  // 1. Seed: the non-collinear triple with the smallest worst pair-distance SD.
  std::vector<double> sd(static_cast<std::size_t>(K) * K, kInf);
  for (int i = 0; i < K; ++i)
    for (int j = i + 1; j < K; ++j)
      sd[static_cast<std::size_t>(i) * K + j] = sd[static_cast<std::size_t>(j) * K + i] =
          distanceSd(trial, markers[i], markers[j], first, last);
  // A frame where all markers (else: the most) are visible gives the triples' planarity.
  int shapeFrame = -1, bestVis = -1;
  for (int f = first; f <= last; ++f) {
    int v = 0;
    for (int m : markers) v += trial.visible(f, m);
    if (v > bestVis) { bestVis = v; shapeFrame = f; }
    if (v == K) break;
  }
  auto planar = [&](int i, int j, int k) {
    if (!trial.visible(shapeFrame, markers[i]) || !trial.visible(shapeFrame, markers[j]) ||
        !trial.visible(shapeFrame, markers[k]))
      return true;  // unknown here; estimatePoses decides
    const Eigen::Vector3d a = trial.at(shapeFrame, markers[i]), b = trial.at(shapeFrame, markers[j]),
                          c = trial.at(shapeFrame, markers[k]);
    // Distance of c from the line ab, spread as planarity() measures it (sqrt(lambda2 / 3)).
    Eigen::Matrix3d X;
    X << a, b, c;
    const Eigen::Matrix3d C = X.colwise() - X.rowwise().mean();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C * C.transpose(), Eigen::EigenvaluesOnly);
    return std::sqrt(std::max(0.0, es.eigenvalues()[1]) / 3.0) >= kMinTriplePlanarityMm;
  };
  int si = -1, sj = -1, sk = -1;
  double best = kInf;
  for (int i = 0; i < K; ++i)
    for (int j = i + 1; j < K; ++j)
      for (int k = j + 1; k < K; ++k) {
        const double w = std::max({sd[static_cast<std::size_t>(i) * K + j], sd[static_cast<std::size_t>(i) * K + k],
                                   sd[static_cast<std::size_t>(j) * K + k]});
        if (w < best && planar(i, j, k)) { best = w; si = i; sj = j; sk = k; }
      }
  if (si < 0) { out.message = "no three markers are visible together in enough frames, off one line"; return out; }

  std::vector<int> core = {markers[si], markers[sj], markers[sk]};
  std::vector<int> outside;
  for (int i = 0; i < K; ++i)
    if (i != si && i != sj && i != sk) outside.push_back(markers[i]);

  // 2. Growth: add the most rigid candidate while it passes the rule.
  std::vector<MarkerMotion> outsideMotion;
  std::vector<Core> made;  // the smaller cores grown out of: step 3 tests against the last of them again
  Core c = makeCore(trial, core, first, last, po);
  if (!c.ok) { out.message = "the seed triple has no poses: " + c.poses.message; return out; }
  while (!outside.empty()) {
    outsideMotion.clear();
    int bestIdx = -1;
    double bestRatio = kInf;
    for (std::size_t i = 0; i < outside.size(); ++i) {
      outsideMotion.push_back(testAgainst(trial, c, outside[i], first, last, angleDeg));
      const MarkerMotion& mm = outsideMotion.back();
      const double r = ratioOf(mm);
      if (std::isfinite(r) && r < bestRatio && !flagged(mm, o)) { bestRatio = r; bestIdx = static_cast<int>(i); }
    }
    if (bestIdx < 0) break;
    std::vector<int> grown = core;
    grown.push_back(outside[static_cast<std::size_t>(bestIdx)]);
    Core next = makeCore(trial, grown, first, last, po);
    if (!next.ok) break;
    core = grown;
    made.push_back(std::move(c));
    c = std::move(next);
    outside.erase(outside.begin() + bestIdx);
    outsideMotion.clear();
  }
  for (MarkerMotion& mm : outsideMotion) mm.rigid = !flagged(mm, o) && std::isfinite(mm.rmsMm);
  // Outside markers with too few frames are not judged (rigid = true, NaN figures).
  for (MarkerMotion& mm : outsideMotion) if (!std::isfinite(mm.rmsMm)) mm.rigid = true;

  // 3. The core's own markers.
  std::vector<MarkerMotion> coreMotion;
  const int n = static_cast<int>(core.size());
  if (n >= 4) {
    for (int k = 0; k < n; ++k) {
      std::vector<int> others;
      for (int j = 0; j < n; ++j) if (j != k) others.push_back(core[j]);
      // Without its last-added marker, the core is the one it grew from (the same markers in
      // the same order, so the same poses): that one is reused.
      const Core* grownFrom = nullptr;
      for (const Core& m : made)
        if (m.markers == others) grownFrom = &m;
      Core fresh;
      if (!grownFrom) fresh = makeCore(trial, others, first, last, po);
      const Core& ck = grownFrom ? *grownFrom : fresh;
      MarkerMotion mm = ck.ok ? testAgainst(trial, ck, core[k], first, last, angleDeg) : MarkerMotion{};
      if (!ck.ok) { mm.marker = core[k]; mm.relativeTo = others; mm.rmsMm = mm.expectedRmsMm = mm.angleR2 = kNaN; }
      mm.rigid = !flagged(mm, o);
      coreMotion.push_back(mm);
    }
  } else {
    // Triangle: each marker against the other two; the marker opposite the steadiest distance
    // is the only one that can be named (header).
    for (int k = 0; k < 3; ++k)
      coreMotion.push_back(triangleTest(trial, core[k], core[(k + 1) % 3], core[(k + 2) % 3], first, last, angleDeg));
    // Only a cluster of exactly three is judged this way: in a larger cluster whose core stayed
    // at three, those three are the reference the others were measured against. The noise
    // here comes from one distance, the steadiest, which is biased low and blind to skin motion
    // across it, and all skin motion follows the joint angle: so only the triangle ratio counts.
    int worst = -1;
    if (K == 3)
      for (int k = 0; k < 3; ++k) {
        const MarkerMotion& mm = coreMotion[k];
        const bool bad = mm.motionMm >= o.minMotionMm && ratioOf(mm) >= o.triangleRatio;
        if (bad && (worst < 0 || ratioOf(mm) > ratioOf(coreMotion[worst]))) worst = k;
      }
    for (int k = 0; k < 3; ++k) coreMotion[k].rigid = k != worst;
  }
  // Leave at least 3 rigid markers in a core: if more than n - 3 core markers fail, only the
  // worst n - 3 are named.
  {
    std::vector<int> failing;
    for (int k = 0; k < n; ++k) if (!coreMotion[k].rigid) failing.push_back(k);
    std::sort(failing.begin(), failing.end(), [&](int x, int y) { return ratioOf(coreMotion[x]) > ratioOf(coreMotion[y]); });
    const int keepMax = std::max(0, n - 3);
    for (std::size_t i = static_cast<std::size_t>(n >= 4 ? keepMax : 1); i < failing.size(); ++i) coreMotion[failing[i]].rigid = true;
  }

  out.assessed = true;
  out.noiseMm = c.sigma;
  for (int m : markers) {
    const MarkerMotion* src = nullptr;
    for (const auto& mm : coreMotion) if (mm.marker == m) src = &mm;
    for (const auto& mm : outsideMotion) if (mm.marker == m) src = &mm;
    MarkerMotion mm = src ? *src : MarkerMotion{};
    if (!src) { mm.marker = m; mm.rmsMm = mm.expectedRmsMm = mm.angleR2 = kNaN; }
    // The reference markers in the cluster's own order.
    std::vector<int> ordered;
    for (int r : markers)
      if (std::find(mm.relativeTo.begin(), mm.relativeTo.end(), r) != mm.relativeTo.end()) ordered.push_back(r);
    mm.relativeTo = ordered;
    if (mm.rigid) out.core.push_back(m);
    else out.nonRigid.push_back(m);
    out.markers.push_back(mm);
  }
  return out;
}

}  // namespace

std::string nonRigidWarning(const Trial& trial, const MarkerMotion& m) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f", m.rmsMm);
  std::string s = joinLabels(trial, {m.marker}) + " moves " + buf + " mm RMS relative to " + joinLabels(trial, m.relativeTo) + " (";
  if (std::isfinite(m.angleR2)) {
    std::snprintf(buf, sizeof buf, "%.0f", 100 * m.angleR2);
    s += std::string(buf) + "% of it follows the joint angle; ";
  }
  std::snprintf(buf, sizeof buf, "%.1f", m.expectedRmsMm);
  s += "a rigid marker would show about " + std::string(buf) + " mm";
  if (m.triangle) s += "; from distances only, motion about their line is not seen";
  return s + ")";
}

}  // namespace jointfit
