// Serial dependence of a residual series: the automatic block length of Politis & White (2004)
// and the long-run variance it is built on. Used by the block bootstrap (estimate.cpp) and by
// the simulated accuracy (analysis/accuracy.cpp), which matches an AR(1) to the same figure.
//
// Politis, D. N. & White, H. (2004). Automatic block-length selection for the dependent
// bootstrap. Econometric Reviews 23(1), 53-70; with the correction of Patton, A., Politis, D. N.
// & White, H. (2009), Econometric Reviews 28(4), 372-375 (the circular-block constant D_CB).
//
// For a series x_1..x_n with sample autocovariances R(k) and autocorrelations rho(k):
//   K_n = max(5, ceil(sqrt(log10 n))), m_max = ceil(sqrt n) + K_n, critical value
//   c sqrt(log10(n) / n) with c = 2; m^ = the first lag from which K_n consecutive |rho| are
//   below it (m_max if none); M = min(2 m^, m_max);
//   flat-top window lambda(s) = 1 for |s| <= 1/2, 2 (1 - |s|) for 1/2 < |s| <= 1, else 0 (Politis 2003);
//   g^ = sum_{|k|<=M} lambda(k/M) R(k)           (2 pi times the spectral density at 0: the long-run variance)
//   G^ = sum_{|k|<=M} lambda(k/M) |k| R(k)
//   b_CB = (2 G^2 / D_CB)^(1/3) n^(1/3), D_CB = (4/3) g^2   (circular / moving blocks)
//   b_SB = (2 G^2 / D_SB)^(1/3) n^(1/3), D_SB = 2 g^2       (stationary bootstrap, mean block length)
// both clamped to [1, ceil(min(3 sqrt n, n / 3))].
// Limitations: the rule is asymptotic (n of a few hundred or more); a series with no variance
// has block length 1 and long-run ratio 1.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "estimators/joint_data.h"
#include "estimators/result.h"
#include "util/rng.h"

namespace jointfit {

struct SerialDependence {
  double variance = 0;         ///< R(0) (divisor n)
  double longRunVariance = 0;  ///< g^ (>= 0); equals the variance for white noise
  double circularBlock = 1;    ///< b_CB (frames, not rounded)
  double stationaryBlock = 1;  ///< b_SB (frames, not rounded)
  int bandwidth = 0;           ///< M
  /// g^ / R(0): the variance of a mean of n such samples is this many times that of n
  /// independent ones (an AR(1) has (1 + phi) / (1 - phi)).
  double longRunRatio() const { return variance > 0 ? longRunVariance / variance : 1.0; }
};

/// The serial dependence of one series (its mean is removed first).
SerialDependence serialDependence(const std::vector<double>& x);

/// The AR(1) coefficient with the same long-run ratio, phi = (r - 1) / (r + 1), clamped to
/// [0, maxPhi] (a ratio below 1, i.e. negative dependence, gives 0).
double ar1FromLongRunRatio(double ratio, double maxPhi = 0.995);

/// "block" / "frames", and back (false for any other name).
const char* bootstrapModeName(BootstrapMode m);
bool bootstrapModeFromName(const std::string& name, BootstrapMode& m);

/// The per-frame residual of an estimate as a point fixed in both segments, in reference
/// coordinates: e_i = p_ref - (Q_i p_mov + q_i), where p_ref is the axis point (or centre) and
/// p_mov = mean_i Q_i^T (p_ref - q_i) the same point carried by the moving segment. For a hinge,
/// a point on the axis is fixed in both segments, so e_i is what noise and artefact add.
std::vector<Eigen::Vector3d> jointResiduals(const JointData& data, const Result& r);

/// The block length of the circular block bootstrap for this estimate: the largest
/// Politis-White b_CB of the three coordinate series of jointResiduals, rounded, >= 1.
int automaticBlockLength(const JointData& data, const Result& r);

/// One circular block bootstrap resample (Politis & Romano 1992) of n frame indices: blocks of
/// `block` consecutive indices from uniformly drawn starts, wrapping past the last frame, until
/// n indices are drawn. block = 1 is the frame-wise (i.i.d.) bootstrap.
void circularBlockResample(int n, int block, Rng& rng, std::vector<int>& sel);

}  // namespace jointfit
