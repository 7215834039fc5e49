#include "estimators/block_bootstrap.h"

#include <algorithm>
#include <cmath>

#include "estimators/geometry.h"
#include "util/rng.h"

namespace jointfit {

namespace {
double flatTop(double s) {  // Politis (2003) trapezoidal flat-top lag window
  s = std::abs(s);
  return s <= 0.5 ? 1.0 : s <= 1.0 ? 2.0 * (1.0 - s) : 0.0;
}
}  // namespace

SerialDependence serialDependence(const std::vector<double>& xs) {
  SerialDependence out;
  const int n = static_cast<int>(xs.size());
  if (n < 4) return out;
  double mean = 0;
  for (double v : xs) mean += v;
  mean /= n;
  std::vector<double> x(xs.size());
  for (int i = 0; i < n; ++i) x[i] = xs[i] - mean;
  const int Kn = std::max(5, static_cast<int>(std::ceil(std::sqrt(std::log10(static_cast<double>(n))))));
  const int mMax = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n)))) + Kn;
  const int maxLag = std::min(n - 1, mMax + Kn);
  std::vector<double> R(static_cast<std::size_t>(maxLag) + 1, 0.0);
  for (int k = 0; k <= maxLag; ++k) {
    double s = 0;
    for (int i = 0; i + k < n; ++i) s += x[i] * x[i + k];
    R[k] = s / n;
  }
  out.variance = R[0];
  if (!(R[0] > 0)) return out;
  // m^: the first lag m with |rho(m .. m + K_n - 1)| all below the critical value.
  const double crit = 2.0 * std::sqrt(std::log10(static_cast<double>(n)) / n);
  int mHat = mMax;
  for (int m = 1; m + Kn - 1 <= maxLag && m <= mMax; ++m) {
    bool insignificant = true;
    for (int k = m; k < m + Kn; ++k)
      if (std::abs(R[k] / R[0]) >= crit) { insignificant = false; break; }
    if (insignificant) { mHat = m; break; }
  }
  const int M = std::max(1, std::min(2 * mHat, std::min(mMax, maxLag)));
  out.bandwidth = M;
  double g = R[0], G = 0;
  for (int k = 1; k <= M; ++k) {
    const double w = flatTop(static_cast<double>(k) / M);
    g += 2.0 * w * R[k];
    G += 2.0 * w * k * R[k];
  }
  out.longRunVariance = std::max(0.0, g);
  const double bMax = std::ceil(std::min(3.0 * std::sqrt(static_cast<double>(n)), n / 3.0));
  auto block = [&](double D) {
    if (!(D > 0)) return bMax;  // no power at frequency 0 left: the dependence dominates
    const double b = std::cbrt(2.0 * G * G / D) * std::cbrt(static_cast<double>(n));
    return std::max(1.0, std::min(bMax, b));
  };
  out.circularBlock = block(4.0 / 3.0 * g * g);  // D_CB (Patton, Politis & White 2009)
  out.stationaryBlock = block(2.0 * g * g);      // D_SB
  return out;
}

double ar1FromLongRunRatio(double ratio, double maxPhi) {
  if (!(ratio > 1.0)) return 0.0;
  return std::min(maxPhi, (ratio - 1.0) / (ratio + 1.0));
}

const char* bootstrapModeName(BootstrapMode m) { return m == BootstrapMode::Frames ? "frames" : "block"; }

bool bootstrapModeFromName(const std::string& name, BootstrapMode& m) {
  if (name == "block") m = BootstrapMode::Block;
  else if (name == "frames") m = BootstrapMode::Frames;
  else return false;
  return true;
}

std::vector<Eigen::Vector3d> jointResiduals(const JointData& data, const Result& r) {
  const int n = data.size();
  std::vector<Eigen::Vector3d> e;
  if (n == 0) return e;
  const Eigen::Vector3d pRef = r.isAxis ? r.axisRef.point : r.centreRef;
  Eigen::Vector3d pMov = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) pMov += data.Q(i).transpose() * (pRef - data.q(i));
  pMov /= n;
  e.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) e[i] = pRef - (data.Q(i) * pMov + data.q(i));
  return e;
}

int automaticBlockLength(const JointData& data, const Result& r) {
  const std::vector<Eigen::Vector3d> e = jointResiduals(data, r);
  double b = 1.0;
  std::vector<double> x(e.size());
  for (int c = 0; c < 3; ++c) {
    for (std::size_t i = 0; i < e.size(); ++i) x[i] = e[i][c];
    b = std::max(b, serialDependence(x).circularBlock);
  }
  return std::max(1, static_cast<int>(std::lround(b)));
}

void circularBlockResample(int n, int block, Rng& rng, std::vector<int>& sel) {
  sel.resize(static_cast<std::size_t>(n));
  block = std::max(1, std::min(block, n));
  int i = 0;
  while (i < n) {
    const int start = static_cast<int>(rng.below(static_cast<std::uint32_t>(n)));
    for (int k = 0; k < block && i < n; ++k, ++i) sel[static_cast<std::size_t>(i)] = (start + k) % n;
  }
}

}  // namespace jointfit
