#include "analysis/accuracy.h"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>

#include "estimators/block_bootstrap.h"
#include "analysis/anatomy.h"
#include "estimators/geometry.h"
#include "estimators/line_parameters.h"
#include "pose/rigid_fit.h"
#include "simulation/virtual_joint.h"
#include "util/rng.h"
#include "util/so3.h"
#include "util/statistics.h"

namespace jointfit {

namespace {

constexpr int kPilotTrials = 4;                   ///< independent-noise-only trials for the collective excess
constexpr std::uint64_t kAccuracyStream = 0x616363ULL;  ///< "acc"
constexpr std::uint64_t kPilotStream = 0x70696cULL;     ///< "pil"
constexpr std::uint64_t kCalibrationStream = 0x63616cULL;  ///< "cal"
constexpr std::uint64_t kSplitStream = 0x73706cULL;        ///< "spl"
constexpr double kMaxCalibrationGain = 10.0;  ///< most a spectrum bin is scaled up by the calibration
constexpr double kIdentityAngle = 1e-15;      ///< rad: a rotation vector this short is the identity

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

/// The median and the 95th percentile, interpolated (util/statistics.h).
ErrorQuantiles quantiles(const std::vector<double>& v) { return {interpolatedQuantile(v, 0.5), interpolatedQuantile(v, 0.95)}; }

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

/// Swing-twist split of the relative rotations about the axis a, with the swing's cubic fit in
/// the twist angle: Q_i = exp(s_i) Rot(a, theta_i), s_i = fit_i + residual_i.
struct SwingTwist {
  std::vector<double> theta;
  std::vector<Eigen::Vector3d> fit, residual;
  Eigen::Vector3d e1, e2;  ///< a basis perpendicular to a
};
SwingTwist swingTwist(const std::vector<Eigen::Matrix3d>& Q, const Eigen::Vector3d& axis) {
  SwingTwist st;
  const Eigen::Vector3d a = axis.normalized();
  const int n = static_cast<int>(Q.size());
  st.e1 = a.unitOrthogonal();
  st.e2 = a.cross(st.e1);
  std::vector<Eigen::Vector3d> swing(static_cast<std::size_t>(n));
  st.theta.resize(static_cast<std::size_t>(n));
  double mean = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q(Q[i]);
    const Eigen::Quaterniond twist = twistAbout(q, a);  // util/so3.h
    st.theta[i] = twistAngle(twist, a);
    swing[i] = logRotation(q * twist.conjugate());
    mean += st.theta[i] / n;
  }
  // The swing as a cubic in the (centred, scaled) twist angle: the rotation that follows the angle.
  double sd = 0;
  for (double t : st.theta) sd += (t - mean) * (t - mean) / n;
  sd = std::sqrt(sd) > 1e-9 ? std::sqrt(sd) : 1.0;
  Eigen::MatrixXd A(n, 4);
  Eigen::MatrixXd B(n, 3);
  for (int i = 0; i < n; ++i) {
    const double u = (st.theta[i] - mean) / sd;
    A.row(i) << 1.0, u, u * u, u * u * u;
    B.row(i) = swing[i].transpose();
  }
  const Eigen::MatrixXd C = A.colPivHouseholderQr().solve(B);
  const Eigen::MatrixXd F = A * C;
  st.fit.resize(static_cast<std::size_t>(n));
  st.residual.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    st.fit[i] = F.row(i).transpose();
    st.residual[i] = swing[i] - st.fit[i];
  }
  return st;
}

/// In-place iterative radix-2 FFT (size a power of two); inverse without the 1/N factor. The
/// complex products are written out: std::complex's operator* checks for infinities and NaNs
/// (C99 Annex G, __muldc3), which made this loop several times slower; for finite values the
/// results are the same.
void fft(std::vector<std::complex<double>>& a, bool inverse) {
  const std::size_t N = a.size();
  for (std::size_t i = 1, j = 0; i < N; ++i) {
    std::size_t bit = N >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  double* x = reinterpret_cast<double*>(a.data());  // interleaved re, im ([complex.numbers.general])
  for (std::size_t len = 2; len <= N; len <<= 1) {
    const double ang = 2 * kPi / static_cast<double>(len) * (inverse ? 1 : -1);
    const double wlr = std::cos(ang), wli = std::sin(ang);
    const std::size_t half = len / 2;
    for (std::size_t i = 0; i < N; i += len) {
      double wr = 1, wi = 0;
      for (std::size_t k = 0; k < half; ++k) {
        double* u = x + 2 * (i + k);
        double* v = x + 2 * (i + k + half);
        const double vr = v[0] * wr - v[1] * wi, vi = v[0] * wi + v[1] * wr;
        const double ur = u[0], ui = u[1];
        u[0] = ur + vr;
        u[1] = ui + vi;
        v[0] = ur - vr;
        v[1] = ui - vi;
        const double nr = wr * wlr - wi * wli;
        wi = wr * wli + wi * wlr;
        wr = nr;
      }
    }
  }
}

std::size_t embeddingSize(std::size_t n) {
  std::size_t N = 1;
  while (N < 2 * n) N <<= 1;
  return N;
}

/// Mean periodogram of the coordinate series of e along `dirs` (or the 3 coordinates when empty).
std::vector<double> meanPeriodogram(const std::vector<Eigen::Vector3d>& e, const std::vector<Eigen::Vector3d>& dirs) {
  std::vector<double> sum, x(e.size());
  const std::vector<Eigen::Vector3d> axes =
      dirs.empty() ? std::vector<Eigen::Vector3d>{Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()} : dirs;
  for (const Eigen::Vector3d& d : axes) {
    for (std::size_t i = 0; i < e.size(); ++i) x[i] = e[i].dot(d);
    const std::vector<double> p = periodogram(x);
    if (sum.empty()) sum.assign(p.size(), 0.0);
    for (std::size_t k = 0; k < p.size(); ++k) sum[k] += p[k] / static_cast<double>(axes.size());
  }
  return sum;
}

/// Daniell smoothing over 3 neighbouring bins (circular).
std::vector<double> smooth3(const std::vector<double>& p) {
  const std::size_t N = p.size();
  std::vector<double> out(N);
  for (std::size_t k = 0; k < N; ++k) out[k] = (p[(k + N - 1) % N] + p[k] + p[(k + 1) % N]) / 3.0;
  return out;
}

/// Variance and lag-1 autocorrelation of a spectrum (power per sample at k / N).
void spectrumSummary(const std::vector<double>& S, double& sd, double& lag1) {
  double v = 0, c = 0;
  for (std::size_t k = 0; k < S.size(); ++k) {
    v += S[k];
    c += S[k] * std::cos(2 * kPi * static_cast<double>(k) / static_cast<double>(S.size()));
  }
  sd = S.empty() ? 0.0 : std::sqrt(v / static_cast<double>(S.size()));
  lag1 = v > 0 ? c / v : 0.0;
}

}  // namespace

namespace {

/// Per frame, the relative rotation vector about the mean rotation (the chordal mean of Q_i),
/// centred and scaled to RMS norm 1: the joint angle(s) the locked artefact follows.
std::vector<Eigen::Vector3d> angleSeries(const std::vector<Eigen::Matrix3d>& Q) {
  const int n = static_cast<int>(Q.size());
  std::vector<Eigen::Vector3d> w(static_cast<std::size_t>(n), Eigen::Vector3d::Zero());
  if (n == 0) return w;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const auto& q : Q) sum += q;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  if ((U * svd.matrixV().transpose()).determinant() < 0) U.col(2) = -U.col(2);
  const Eigen::Matrix3d mean = U * svd.matrixV().transpose();
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    w[i] = logRotation(Eigen::Quaterniond(Q[i] * mean.transpose()));
    m += w[i] / n;
  }
  double ms = 0;
  for (auto& x : w) { x -= m; ms += x.squaredNorm() / n; }
  if (ms > 0) for (auto& x : w) x /= std::sqrt(ms);
  return w;
}

/// One virtual trial estimated and scored against the truth (p, a): the error (Eq. 3 for axes,
/// the distance for centres), the shift of the estimate's point (perpendicular to a for axes)
/// and, for axes, the angle.
bool scoreVirtual(const VirtualJoint& joint, const MarkerNoise& noise, std::uint64_t seed, bool withMarkers,
                  const PoseOptions& pose, Method method, const EstimateOptions& inner, bool isAxis,
                  const Eigen::Vector3d& p, const Eigen::Vector3d& a, double& err, Eigen::Vector3d& shift,
                  double* angleDeg = nullptr) {
  const VirtualRun v = runVirtual(joint, noise, seed, withMarkers, pose);
  if (!v.ok) return false;
  const Result e = runMethod(method, v.data, allFrames(v.data), inner);
  if (!e.ok()) return false;
  if (isAxis) {
    const Line truth{p, a.normalized()};
    Line l;
    l.point = v.R * e.axisRef.point + v.t;
    l.direction = (v.R * e.axisRef.direction).normalized();
    if (!axisDistanceEq3(l, truth, p, err)) return false;
    const Eigen::Vector3d nearest = l.point + l.direction * l.direction.dot(p - l.point);
    shift = nearest - p;
    shift -= truth.direction * truth.direction.dot(shift);
    if (angleDeg) *angleDeg = lineAngleDeg(l.direction, truth.direction);
  } else {
    shift = v.R * e.centreRef + v.t - p;
    err = shift.norm();
  }
  return true;
}

/// The angle-locked rigid cluster motion relative to the artefact the trial shows on that cluster
/// (its per-marker and collective SD), per segment: kLockedScale x lockedRatio(part) is lockedMm
/// (MarkerNoise) over that SD, at the typical level; kHighFactor times it at the high level.
/// From the bone-pin and fluoroscopy literature, the order and rough proportions of the segments:
/// the thigh's artefact is the largest and mostly a rigid motion following the knee and hip
/// angles (Cappozzo et al. 1996: thigh markers 10-30 mm against the pins, rising with flexion;
/// Benoit et al. 2006; Barre et al. 2017: the rigid modes carry the largest share), the shank's is
/// smaller and the pelvis's the smallest (Leardini et al. 2005, review); segments whose labels name
/// no part take the middle value. A subject whose skin visibly moves much is assumed to move with
/// the angle in the same proportion. These ratios are a stated prior, not measured here.
double lockedRatio(BodyPart part) {
  switch (part) {
    case BodyPart::Thigh: return 1.0;
    case BodyPart::Shank: return 0.6;
    case BodyPart::Pelvis: return 0.4;
    default: return 0.7;
  }
}
/// The overall scale: calibrated on the seven artefact families of
/// tests/native/artefact_calibration_test.cpp (none of them made by this file), where it gives
/// 85 % coverage overall with a median ratio reported/true p95 of 1.5 (docs/accuracy.md). The
/// random 3x3 coefficients move each cluster in every direction, so the 3D motion is sqrt(3)
/// times lockedMm.
constexpr double kLockedScale = 0.39;
constexpr double kHighFactor = 2.0;
/// The locked rotation (rad) is the locked translation (mm) over this lever: 1 deg per 4.4 mm, the
/// order of the bone-pin studies' rotational against translational artefact (Benoit et al. 2006),
/// calibrated with kLockedScale (a shorter lever widens the angle far beyond the true error on
/// every family without angle-locked rotation). The same for every cluster size.
constexpr double kLockedLeverMm = 250.0;
constexpr std::uint64_t kPriorStream = 0x7072696fULL;  ///< "prio"

/// The literature prior (header): trials carrying only the angle-locked motion, their error
/// quantiles in out.prior*, combined with the observed ones (out.eq3Mm ... become the combination).
void lockedPrior(AccuracySummary& out, const Trial& trial, const SegmentPoses& reference, const SegmentPoses& moving,
                 const VirtualJoint& joint, const MarkerNoise& noise, const std::vector<Eigen::Vector3d>& angles,
                 const EstimateOptions& o, bool withMarkers, const PoseOptions& pose, Method method,
                 const EstimateOptions& inner, const Result& r, const Eigen::Vector3d& pRef) {
  out.observedEq3Mm = out.eq3Mm;
  out.observedAngleDeg = out.angleDeg;
  out.observedCentreMm = out.centreMm;
  out.artefactPrior = artefactPriorName(o.artefactPrior);
  if (o.artefactPrior == ArtefactPrior::None) return;
  const double level = kLockedScale * (o.artefactPrior == ArtefactPrior::High ? kHighFactor : 1.0);
  MarkerNoise lock;  // no noise of its own: the prior's part alone
  lock.angleSeries = angles;
  for (int s = 0; s < 2; ++s) {
    const SegmentPoses& p = s ? moving : reference;
    const Eigen::Matrix3Xd& shape = s ? joint.shapeMov : joint.shapeRef;
    const double radius = std::sqrt((shape.colwise() - shape.rowwise().mean()).colwise().squaredNorm().mean());
    // What the trial shows on this cluster: its markers' own SD and its share of the collective
    // offsets and of the rotational artefact (at the cluster's radius), per coordinate.
    const double shown = std::sqrt(noise.independentSdMm[s] * noise.independentSdMm[s] +
                                   out.collectiveSdMm * out.collectiveSdMm +
                                   0.5 * std::pow(noise.rotationSdRad * radius, 2));
    lock.lockedMm[s] = level * lockedRatio(partOfMarkers(trial, p.markers)) * shown;
    lock.lockedRad[s] = lock.lockedMm[s] / kLockedLeverMm;
    out.priorMm[s] = lock.lockedMm[s];
    out.priorDeg[s] = deg(lock.lockedRad[s]);
  }
  const int K = std::max(10, out.trials / 2);
  std::vector<double> eq3, angle, centre;
  for (int k = 0; k < K; ++k) {
    double e = 0, a = 0;
    Eigen::Vector3d d;
    if (!scoreVirtual(joint, lock, mixSeed(o.accuracySeed, static_cast<std::uint64_t>(k), kPriorStream), withMarkers, pose,
                      method, inner, r.isAxis, pRef, r.axisRef.direction, e, d, &a))
      continue;
    (r.isAxis ? eq3 : centre).push_back(e);
    if (r.isAxis) angle.push_back(a);
  }
  out.priorEq3Mm = quantiles(eq3);
  out.priorAngleDeg = quantiles(angle);
  out.priorCentreMm = quantiles(centre);
  auto combine = [](const ErrorQuantiles& x, const ErrorQuantiles& y) {
    return ErrorQuantiles{std::hypot(x.median, y.median), std::hypot(x.p95, y.p95)};
  };
  out.eq3Mm = combine(out.observedEq3Mm, out.priorEq3Mm);
  out.angleDeg = combine(out.observedAngleDeg, out.priorAngleDeg);
  out.centreMm = combine(out.observedCentreMm, out.priorCentreMm);
  // The covariances the fusion weighs by (analysis/fusion.h) carry the prior too: each is scaled
  // by the ratio of the combined to the observed 95th percentile (the angles of an axis by the
  // angle's, its point by Eq. 3's), so that they are no narrower than the error stated beside them.
  auto ratio = [](const ErrorQuantiles& combined, const ErrorQuantiles& observed) {
    return observed.p95 > 0 && std::isfinite(combined.p95 / observed.p95) ? combined.p95 / observed.p95 : 1.0;
  };
  if (r.isAxis) {
    const double sa = ratio(out.angleDeg, out.observedAngleDeg), sp = ratio(out.eq3Mm, out.observedEq3Mm);
    const Eigen::Vector4d scale(sa, sa, sp, sp);
    out.axisCovariance = scale.asDiagonal() * out.axisCovariance * scale.asDiagonal();
  } else {
    const double sc = ratio(out.centreMm, out.observedCentreMm);
    out.centreCovariance *= sc * sc;
  }
}

}  // namespace

std::vector<double> periodogram(const std::vector<double>& xs) {
  const std::size_t n = xs.size();
  if (n == 0) return {};
  const std::size_t N = embeddingSize(n);
  double mean = 0;
  for (double v : xs) mean += v / static_cast<double>(n);
  std::vector<std::complex<double>> a(N, 0.0);
  for (std::size_t i = 0; i < n; ++i) a[i] = xs[i] - mean;
  fft(a, false);
  std::vector<double> p(N);
  for (std::size_t k = 0; k < N; ++k) p[k] = std::norm(a[k]) / static_cast<double>(n);
  return p;
}

std::vector<double> spectralSeries(const std::vector<double>& spectrum, int n, std::uint64_t seed) {
  const std::size_t N = spectrum.size();
  std::vector<double> y(static_cast<std::size_t>(std::max(0, n)), 0.0);
  if (N == 0 || n <= 0) return y;
  Rng rng(seed);
  // Z_k complex Gaussian with E|Z_k|^2 = N S_k; y = sqrt(2) Re(IDFT(Z)) / N has Var = mean(S).
  std::vector<std::complex<double>> z(N);
  for (std::size_t k = 0; k < N; ++k) {
    const double a = std::sqrt(std::max(0.0, spectrum[k]) * static_cast<double>(N) / 2.0);
    const double re = rng.normal(), im = rng.normal();
    z[k] = std::complex<double>(a * re, a * im);
  }
  fft(z, true);
  for (int i = 0; i < n && static_cast<std::size_t>(i) < N; ++i) y[i] = std::sqrt(2.0) * z[i].real() / static_cast<double>(N);
  return y;
}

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
  Ar1 rotation[2] = {Ar1(noise.rotationSdRad, noise.rotationPhi), Ar1(noise.rotationSdRad, noise.rotationPhi)};
  const Eigen::Vector3d a = noise.rotationAxisRef.normalized(), e1 = a.unitOrthogonal(), e2 = a.cross(e1);
  const Eigen::Vector3d& p = noise.rotationCentreRef;
  // Spectral collective and rotational series, when given, drawn up front from the same stream.
  std::vector<double> spectralOffset[6], spectralRotation[2];
  if (!noise.collectiveSpectrum.empty())
    for (auto& v : spectralOffset) v = spectralSeries(noise.collectiveSpectrum, F, rng.next());
  if (!noise.rotationSpectrum.empty())
    for (auto& v : spectralRotation) v = spectralSeries(noise.rotationSpectrum, F, rng.next());
  const bool rotates = noise.rotationSdRad > 0 || !noise.rotationSpectrum.empty();
  // Angle-locked motion: its coefficients from a stream of their own (the draws above stay the
  // same with or without it).
  const bool locked = static_cast<int>(noise.angleSeries.size()) >= F;
  Eigen::Matrix3d lockT[2], lockR[2];
  Eigen::Vector3d centroid[2] = {joint.shapeRef.rowwise().mean(), joint.shapeMov.rowwise().mean()};
  std::vector<Eigen::Matrix3d> slide(static_cast<std::size_t>(nr + nm), Eigen::Matrix3d::Zero());
  if (locked) {
    Rng lockRng(mixSeed(seed, 0x6c6f636bULL));  // "lock"
    auto gauss = [&](double scale) {
      Eigen::Matrix3d M;
      for (int i = 0; i < 9; ++i) M(i % 3, i / 3) = scale * lockRng.normal();
      return M;
    };
    for (int s = 0; s < 2; ++s) { lockT[s] = gauss(noise.lockedMm[s]); lockR[s] = gauss(noise.lockedRad[s]); }
    for (int m = 0; m < nr + nm && m < static_cast<int>(noise.slideMm.size()); ++m)
      if (noise.slideMm[m] > 0) slide[m] = gauss(noise.slideMm[m] / std::sqrt(3.0));
  }
  for (int f = 0; f < F; ++f) {
    // Rotational artefact: the moving segment turned about p by E (reference coordinates).
    Eigen::Matrix3d Q = joint.Q[f];
    Eigen::Vector3d q = joint.q[f];
    if (rotates) {
      const double r1 = noise.rotationSpectrum.empty() ? rotation[0].next(rng) : spectralRotation[0][f];
      const double r2 = noise.rotationSpectrum.empty() ? rotation[1].next(rng) : spectralRotation[1][f];
      const Eigen::Matrix3d E = expRotationAngleAxis(r1 * e1 + r2 * e2, kIdentityAngle);
      Q = E * Q;
      q = E * (q - p) + p;
    }
    const Eigen::Matrix3d S = joint.R[f] * Q;
    const Eigen::Vector3d d = joint.R[f] * q + joint.t[f];
    Eigen::Vector3d offset[2];
    for (int s = 0; s < 2; ++s)
      for (int c = 0; c < 3; ++c)
        offset[s][c] = noise.collectiveSpectrum.empty() ? collective[s * 3 + c].next(rng) : spectralOffset[s * 3 + c][f];
    Eigen::Matrix3d lockRot[2] = {Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()};
    Eigen::Vector3d lockMove[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    if (locked)
      for (int s = 0; s < 2; ++s) {
        lockRot[s] = expRotationAngleAxis(lockR[s] * noise.angleSeries[f], kIdentityAngle);
        lockMove[s] = lockT[s] * noise.angleSeries[f];
      }
    for (int m = 0; m < nr + nm; ++m) {
      const int s = m < nr ? 0 : 1;
      Eigen::Vector3d local = s == 0 ? Eigen::Vector3d(joint.shapeRef.col(m)) : Eigen::Vector3d(joint.shapeMov.col(m - nr));
      if (locked) local = lockRot[s] * (local - centroid[s]) + centroid[s] + lockMove[s] + slide[m] * noise.angleSeries[f];
      Eigen::Vector3d x = s == 0 ? Eigen::Vector3d(joint.R[f] * local + joint.t[f]) : Eigen::Vector3d(S * local + d);
      x += noise.collectiveGain[s] * offset[s];
      Eigen::Vector3d e;
      for (int c = 0; c < 3; ++c) e[c] = sdLocal[m][c] * independent[m * 3 + c].next(rng);
      x += (s == 0 ? joint.R[f] : S) * e;
      double* out = &trial.xyz[(static_cast<std::size_t>(f) * trial.markers + m) * 3];
      out[0] = x[0]; out[1] = x[1]; out[2] = x[2];
    }
  }
  return trial;
}

namespace {

/// What the stages of simulatedAccuracy share: the real estimate and its data, the virtual
/// joint that is the truth (moved by the bias correction), the noise being built, and how each
/// virtual trial is estimated (the same method, `inner`: the options without bootstrap,
/// accuracy or residuals).
struct Simulation {
  const JointData& data;
  const Result& r;
  Method method;
  const EstimateOptions& o;
  const PoseOptions& pose;
  EstimateOptions inner;
  bool withMarkers = false;
  VirtualJoint joint;
  MarkerNoise noise;
  Eigen::Vector3d pRef = Eigen::Vector3d::Zero();  ///< the truth point (reference coordinates)
  std::vector<Eigen::Matrix3d> realQ;              ///< the real relative rotations
  SwingTwist realSt;                               ///< axes: their swing and twist about the axis

  Simulation(const JointData& d, const Result& res, Method m, const EstimateOptions& opts, const PoseOptions& po)
      : data(d), r(res), method(m), o(opts), pose(po), inner(opts), withMarkers(needsMarkers(m)) {
    inner.bootstrap = 0;
    inner.accuracy = 0;
    inner.residuals = false;  // the virtual trials' residuals are formed here (jointResiduals), from the axis
  }
};

/// Truth and motion (see the header): the real reference poses and relative rotations; for
/// axes, the twist and the swing that follows it (the rest of the swing is artefact, below).
void buildTruth(Simulation& sim, const SegmentPoses& reference, const SegmentPoses& moving) {
  const JointData& data = sim.data;
  const Result& r = sim.r;
  const int n = data.size();
  sim.pRef = r.isAxis ? r.axisRef.point : r.centreRef;
  sim.joint.shapeRef = reference.shapeLocal;
  sim.joint.shapeMov = moving.shapeLocal;
  sim.realQ.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) sim.realQ[i] = data.Q(i);
  if (r.isAxis) sim.realSt = swingTwist(sim.realQ, r.axisRef.direction);
  for (int i = 0; i < n; ++i) {
    sim.joint.R.push_back(data.R[i]);
    sim.joint.t.push_back(data.t[i]);
    const Eigen::Matrix3d Q =
        r.isAxis ? Eigen::Matrix3d(expRotationAngleAxis(sim.realSt.fit[i], kIdentityAngle) * Eigen::AngleAxisd(sim.realSt.theta[i], r.axisRef.direction.normalized()))
                 : sim.realQ[i];
    sim.joint.Q.push_back(Q);
  }
}

/// The relative translation that keeps the truth point p fixed in both segments.
void placeTruth(Simulation& sim, const Eigen::Vector3d& p) {
  const JointData& data = sim.data;
  const int n = data.size();
  Eigen::Vector3d pMov = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) pMov += data.Q(i).transpose() * (p - data.q(i));
  pMov /= n;
  sim.joint.q.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) sim.joint.q[i] = p - sim.joint.Q[i] * pMov;
}

/// Independent noise per segment, from the cluster fit residuals, scaled so that the virtual
/// fit residuals match the real ones (the N / (N - 2) correction is exact only for isotropic
/// noise).
void independentNoiseOf(Simulation& sim, const Trial& trial, const SegmentPoses& reference, const SegmentPoses& moving) {
  MarkerNoise& noise = sim.noise;
  const int n = sim.data.size();
  independentNoise(trial, reference, sim.data.frames, noise.markerSdMm[0], noise.independentPhi[0]);
  independentNoise(trial, moving, sim.data.frames, noise.markerSdMm[1], noise.independentPhi[1]);
  const VirtualRun v = runVirtual(sim.joint, noise, mixSeed(sim.o.accuracySeed, 0x7363616cULL, kPilotStream), false, sim.pose);
  if (v.ok) {
    const double realMs[2] = {meanSquareFitResidual(reference, sim.data.frames), meanSquareFitResidual(moving, sim.data.frames)};
    std::vector<int> all(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) all[i] = i;
    const double virtualMs[2] = {meanSquareFitResidual(v.ref, all), meanSquareFitResidual(v.mov, all)};
    for (int s = 0; s < 2; ++s)
      if (virtualMs[s] > 0)
        for (auto& sd : noise.markerSdMm[s]) sd *= std::sqrt(realMs[s] / virtualMs[s]);
  }
  noise.independentSdMm[0] = rmsSd(noise.markerSdMm[0]);
  noise.independentSdMm[1] = rmsSd(noise.markerSdMm[1]);
}

/// Mean residual spectra (joint residual S; for axes, the rotation about the axis SR) of
/// kPilotTrials virtual trials with the noise so far, each at its own estimate by the same
/// method; sized like the real ones (realSize, realRotSize). False when no trial gave them.
bool virtualSpectra(const Simulation& sim, std::uint64_t stream, std::size_t realSize, std::size_t realRotSize,
                    std::vector<double>& S, std::vector<double>& SR) {
  S.assign(realSize, 0.0);
  SR.assign(realRotSize, 0.0);
  int used = 0;
  for (int k = 0; k < kPilotTrials; ++k) {
    const VirtualRun v =
        runVirtual(sim.joint, sim.noise, mixSeed(sim.o.accuracySeed, static_cast<std::uint64_t>(k), stream), sim.withMarkers, sim.pose);
    if (!v.ok) continue;
    const Result e = runMethod(sim.method, v.data, allFrames(v.data), sim.inner);
    if (!e.ok()) continue;
    const std::vector<double> ps = meanPeriodogram(jointResiduals(v.data, e), {});
    if (ps.size() != S.size()) continue;  // frames lost in this trial: not comparable
    std::vector<double> pr;
    if (sim.r.isAxis) {
      std::vector<Eigen::Matrix3d> Qv(static_cast<std::size_t>(v.data.size()));
      for (int i = 0; i < v.data.size(); ++i) Qv[i] = v.data.Q(i);
      const SwingTwist st = swingTwist(Qv, e.axisRef.direction);
      pr = meanPeriodogram(st.residual, {st.e1, st.e2});
      if (pr.size() != SR.size()) continue;
    }
    for (std::size_t j = 0; j < ps.size(); ++j) S[j] += ps[j];
    for (std::size_t j = 0; j < pr.size(); ++j) SR[j] += pr[j];
    ++used;
  }
  for (double& x : S) x /= std::max(1, used);
  for (double& x : SR) x /= std::max(1, used);
  S = smooth3(S);
  SR = smooth3(SR);
  return used > 0;
}

/// share x the excess of spectrum a over b, bin by bin (none where b is larger).
std::vector<double> excess(const std::vector<double>& a, const std::vector<double>& b, double share) {
  std::vector<double> e(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) e[k] = share * std::max(0.0, a[k] - b[k]);
  return e;
}

/// Each bin of S scaled by (real - pilot) / (calibration - pilot), at most kMaxCalibrationGain.
void rescale(std::vector<double>& S, const std::vector<double>& real, const std::vector<double>& pilot,
             const std::vector<double>& cal) {
  for (std::size_t k = 0; k < S.size(); ++k) {
    const double want = real[k] - pilot[k], got = cal[k] - pilot[k];
    if (S[k] > 0 && got > 0) S[k] *= std::min(kMaxCalibrationGain, std::max(0.0, want / got));
  }
}

/// Collective noise. The residuals of the real trial are taken at its own estimate, which has
/// absorbed the part of the artefact that looks like a shifted axis (most of it when the
/// artefact is slow); so every virtual trial's residuals are taken at ITS own estimate by the
/// same method too, and compared like with like:
///   1. pilots with the independent noise only: the spectra it alone leaves in the residuals;
///   2. first guess: the real spectra's excess over the pilots';
///   3. calibration trials with that guess: each bin is rescaled by (real - pilots) / (calibration
///      - pilots), so that the virtual residuals at their own estimates match the real ones.
/// The spectra go into the noise, their summaries (SD, lag-1 correlation) into it and out.
void collectiveNoiseOf(Simulation& sim, AccuracySummary& out) {
  const Result& r = sim.r;
  MarkerNoise& noise = sim.noise;
  const std::vector<double> realSpectrum = smooth3(meanPeriodogram(jointResiduals(sim.data, r), {}));
  const std::vector<double> realRotSpectrum =
      r.isAxis ? smooth3(meanPeriodogram(sim.realSt.residual, {sim.realSt.e1, sim.realSt.e2})) : std::vector<double>{};
  std::vector<double> pilotS, pilotSR;
  virtualSpectra(sim, kPilotStream, realSpectrum.size(), realRotSpectrum.size(), pilotS, pilotSR);
  // The joint residual sees the sum of the two clusters' offsets: half the excess to each.
  noise.collectiveSpectrum = excess(realSpectrum, pilotS, 0.5);
  if (r.isAxis) {
    noise.rotationSpectrum = excess(realRotSpectrum, pilotSR, 1.0);
    noise.rotationAxisRef = r.axisRef.direction;
    noise.rotationCentreRef = sim.pRef;
  }
  std::vector<double> calS, calSR;
  if (virtualSpectra(sim, kCalibrationStream, realSpectrum.size(), realRotSpectrum.size(), calS, calSR)) {
    rescale(noise.collectiveSpectrum, realSpectrum, pilotS, calS);
    if (r.isAxis) rescale(noise.rotationSpectrum, realRotSpectrum, pilotSR, calSR);
  }
  double collectiveSd = 0, collectivePhi = 0;
  spectrumSummary(noise.collectiveSpectrum, collectiveSd, collectivePhi);
  for (int s = 0; s < 2; ++s) {
    noise.collectiveSdMm[s] = collectiveSd;
    noise.collectivePhi[s] = collectivePhi;
  }
  if (r.isAxis) {
    spectrumSummary(noise.rotationSpectrum, noise.rotationSdRad, noise.rotationPhi);
    out.rotationSdDeg = deg(noise.rotationSdRad);
    out.rotationPhi = noise.rotationPhi;
  }
  out.independentSdMm[0] = noise.independentSdMm[0];
  out.independentSdMm[1] = noise.independentSdMm[1];
  out.independentPhi[0] = noise.independentPhi[0];
  out.independentPhi[1] = noise.independentPhi[1];
  out.collectiveSdMm = collectiveSd;
  out.collectivePhi = collectivePhi;
}

/// Markers named non-rigid that stay in: they slide by their measured motion, following the
/// angle (angles: angleSeries of the real relative rotations).
void slidingMarkersOf(Simulation& sim, AccuracySummary& out, const SegmentPoses& reference, const SegmentPoses& moving,
                      const std::vector<SlidingMarker>& sliding, const std::vector<Eigen::Vector3d>& angles) {
  MarkerNoise& noise = sim.noise;
  for (const SlidingMarker& sm : sliding) {
    for (int s = 0; s < 2; ++s) {
      const std::vector<int>& ms = s ? moving.markers : reference.markers;
      const auto it = std::find(ms.begin(), ms.end(), sm.marker);
      if (it == ms.end() || !(sm.motionMm > 0)) continue;
      const int nr = static_cast<int>(reference.markers.size());
      noise.slideMm.resize(reference.markers.size() + moving.markers.size(), 0.0);
      noise.slideMm[static_cast<std::size_t>((s ? nr : 0) + (it - ms.begin()))] = sm.motionMm;
      out.slidingMm = std::max(out.slidingMm, sm.motionMm);
    }
  }
  if (!noise.slideMm.empty()) noise.angleSeries = angles;
}

/// M virtual trials with the collective offsets split gRef : gMov between the clusters, scored
/// against the truth: their errors and the shifts of their estimates' points.
void splitTrials(const Simulation& sim, int M, double gRef, double gMov, std::vector<double>& err,
                 std::vector<Eigen::Vector3d>& shift) {
  MarkerNoise nz = sim.noise;
  nz.collectiveGain[0] = gRef;
  nz.collectiveGain[1] = gMov;
  for (int k = 0; k < M; ++k) {
    Eigen::Vector3d d;
    double e = 0;
    if (scoreVirtual(sim.joint, nz, mixSeed(sim.o.accuracySeed, static_cast<std::uint64_t>(k), kSplitStream), sim.withMarkers,
                     sim.pose, sim.method, sim.inner, sim.r.isAxis, sim.pRef, sim.r.axisRef.direction, e, d)) {
      err.push_back(e);
      shift.push_back(d);
    }
  }
}

/// The worse of the extreme splits of the collective offsets (all on the reference cluster, or
/// all on the moving one), kept in the noise; and the bias correction (header): when the
/// estimates of that split's trials are shifted from the truth beyond their spread, the truth
/// point is moved back by the mean shift.
void splitAndBias(Simulation& sim, AccuracySummary& out) {
  MarkerNoise& noise = sim.noise;
  const int M = std::max(4, std::min(16, out.trials / 4));
  std::vector<double> errA, errB;
  std::vector<Eigen::Vector3d> shiftA, shiftB;
  splitTrials(sim, M, std::sqrt(2.0), 0.0, errA, shiftA);
  const bool split = out.collectiveSdMm > 0;
  if (split) splitTrials(sim, M, 0.0, std::sqrt(2.0), errB, shiftB);
  auto meanSquare = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m += x * x / std::max<std::size_t>(1, v.size());
    return m;
  };
  const bool movingWorse = split && meanSquare(errB) > meanSquare(errA);
  if (split) {
    noise.collectiveGain[0] = movingWorse ? 0.0 : std::sqrt(2.0);
    noise.collectiveGain[1] = movingWorse ? std::sqrt(2.0) : 0.0;
    out.collectiveSplit = movingWorse ? "moving" : "reference";
  }
  const std::vector<Eigen::Vector3d>& sh = movingWorse ? shiftB : shiftA;
  if (sh.size() >= 3) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& d : sh) mean += d / static_cast<double>(sh.size());
    double var = 0;
    for (const auto& d : sh) var += (d - mean).squaredNorm() / static_cast<double>(sh.size() - 1);
    if (mean.norm() > 2.0 * std::sqrt(var / static_cast<double>(sh.size()))) {
      sim.pRef -= mean;
      placeTruth(sim, sim.pRef);
      out.biasCorrectionMm = mean.norm();
    }
  }
}

/// The K = out.trials virtual trials, each re-estimated with the same method and options and
/// scored against the truth: Eq. (3) distance and angle for axes, the distance for centres,
/// their quantiles, and the error covariances (centre: estimate - truth; axis: line parameters).
void scoreTrials(const Simulation& sim, AccuracySummary& out, const std::function<void(int, int)>& onTrial) {
  const Result& r = sim.r;
  const Eigen::Vector3d& pRef = sim.pRef;
  const Line truth{pRef, r.isAxis ? r.axisRef.direction.normalized() : Eigen::Vector3d::UnitZ()};
  std::vector<double> eq3, angle, centre;
  const AxisFrame truthFrame = AxisFrame::at(pRef, truth.direction);
  Eigen::Matrix3d centreM2 = Eigen::Matrix3d::Zero();
  Eigen::Matrix4d axisM2 = Eigen::Matrix4d::Zero();
  int scored = 0;
  for (int k = 0; k < out.trials; ++k) {
    if (onTrial) onTrial(k, out.trials);
    const VirtualRun v = runVirtual(sim.joint, sim.noise, mixSeed(sim.o.accuracySeed, static_cast<std::uint64_t>(k), kAccuracyStream),
                                    sim.withMarkers, sim.pose);
    if (!v.ok) { ++out.failed; continue; }
    const Result e = runMethod(sim.method, v.data, allFrames(v.data), sim.inner);
    if (!e.ok()) { ++out.failed; continue; }
    if (r.isAxis) {
      Line l;
      l.point = v.R * e.axisRef.point + v.t;
      l.direction = v.R * e.axisRef.direction;
      double d = 0;
      if (!axisDistanceEq3(l, truth, pRef, d)) { ++out.failed; continue; }  // Eq. (3)
      eq3.push_back(d);
      angle.push_back(lineAngleDeg(l.direction, truth.direction));
      const Eigen::Vector4d p = lineParameters(truthFrame, l);
      if (p.allFinite()) { axisM2 += p * p.transpose(); ++scored; }
    } else {
      const Eigen::Vector3d err = v.R * e.centreRef + v.t - pRef;
      centre.push_back(err.norm());
      centreM2 += err * err.transpose();
      ++scored;
    }
  }
  if (scored > 0) {
    if (r.isAxis) out.axisCovariance = axisM2 / scored;
    else out.centreCovariance = centreM2 / scored;
  }
  out.covarianceTrials = scored;
  out.axisOrigin = pRef;
  out.axisDirection = truth.direction;
  out.eq3Mm = quantiles(eq3);
  out.angleDeg = quantiles(angle);
  out.centreMm = quantiles(centre);
}

}  // namespace

AccuracySummary simulatedAccuracy(const Trial& trial, const SegmentPoses& reference, const SegmentPoses& moving,
                                  const JointData& data, Method method, const Result& r, const EstimateOptions& o,
                                  const PoseOptions& pose, const std::function<void(int, int)>& onTrial,
                                  const std::vector<SlidingMarker>& sliding) {
  AccuracySummary out;
  out.trials = std::max(0, o.accuracy);
  const int n = data.size();
  if (out.trials == 0 || !r.ok() || n < 2) return out;
  Simulation sim(data, r, method, o, pose);
  buildTruth(sim, reference, moving);
  placeTruth(sim, sim.pRef);
  independentNoiseOf(sim, trial, reference, moving);
  collectiveNoiseOf(sim, out);
  const std::vector<Eigen::Vector3d> angles = angleSeries(sim.realQ);
  slidingMarkersOf(sim, out, reference, moving, sliding, angles);
  splitAndBias(sim, out);
  scoreTrials(sim, out, onTrial);
  lockedPrior(out, trial, reference, moving, sim.joint, sim.noise, angles, o, sim.withMarkers, pose, method, sim.inner, r,
              sim.pRef);
  return out;
}

}  // namespace jointfit
