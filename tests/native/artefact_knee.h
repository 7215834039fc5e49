// A simulated knee (or hip) with collective, temporally correlated skin artefact, for the tests
// of the block bootstrap and of the simulated accuracy. Its artefact models are deliberately not
// the one analysis/accuracy.cpp simulates (an AR(1) per cluster), except Artefact::Ar1, which the
// block-bootstrap test uses for a known correlation.
//
// Joint frame: the hinge axis is z through the origin (ball: the centre is the origin). The thigh
// (reference) cluster lies 150-250 mm proximal (+y), the shank (moving) cluster 150-250 mm distal.
// The thigh moves smoothly in the lab (rotation up to ~15 deg, translation up to ~150 mm); the
// knee flexes as a sinusoid of range romDeg about a mid angle (ball: plus abduction of half the range
// at another frequency). Collective artefact: one offset per cluster and frame, shared by its
// markers, SD artefactMm per coordinate on the thigh and 0.6 artefactMm on the shank; plus white
// independent noise of SD noiseMm per marker coordinate.
#pragma once
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "trial/trial.h"
#include "util/rng.h"

namespace jointfit_test {

enum class Artefact {
  Ar1,     ///< x_i = phi x_{i-1} + e_i (stationary), phi = ar1Phi; the independent noise is an AR(1) of the same phi too
  Smooth,  ///< half Gaussian-smoothed white noise (kernel SD 5-30 frames), half a random sinusoid (period 40-250 frames)
};

struct KneeOptions {
  int frames = 300;
  double romDeg = 30;
  double artefactMm = 3;
  double noiseMm = 0.4;
  Artefact artefact = Artefact::Smooth;
  double ar1Phi = 0.9;
  bool ball = false;
  std::uint64_t motionSeed = 1;    ///< the configuration: motion, cluster shapes, artefact shape parameters
  std::uint64_t artefactSeed = 1;  ///< the draw of the artefact and noise
};

struct Knee {
  jointfit::Trial trial;
  std::vector<int> reference{0, 1, 2, 3}, moving{4, 5, 6, 7};
  Eigen::Matrix3Xd referenceDesign = Eigen::Matrix3Xd(3, 4);  ///< thigh markers in the joint frame
};

namespace detail {
/// Unit-variance correlated series of length n (one coordinate of a cluster's artefact).
inline std::vector<double> artefactSeries(int n, const KneeOptions& o, jointfit::Rng& shape, jointfit::Rng& draw) {
  std::vector<double> x(static_cast<std::size_t>(n), 0.0);
  if (o.artefact == Artefact::Ar1) {
    double v = draw.normal();
    for (int i = 0; i < n; ++i) {
      if (i > 0) v = o.ar1Phi * v + std::sqrt(1 - o.ar1Phi * o.ar1Phi) * draw.normal();
      x[i] = v;
    }
    return x;
  }
  const double kernelSd = shape.uniform(5, 30), period = shape.uniform(40, 250);
  const int half = static_cast<int>(std::ceil(3 * kernelSd));
  std::vector<double> w(static_cast<std::size_t>(n + 2 * half));
  for (double& v : w) v = draw.normal();
  double norm = 0;
  for (int k = -half; k <= half; ++k) norm += std::exp(-k * k / (kernelSd * kernelSd));  // squared kernel weights
  norm = std::sqrt(norm);
  const double phase = draw.uniform(0, 2 * M_PI);
  for (int i = 0; i < n; ++i) {
    double s = 0;
    for (int k = -half; k <= half; ++k) s += std::exp(-0.5 * k * k / (kernelSd * kernelSd)) * w[i + half + k];
    x[i] = std::sqrt(0.5) * s / norm + std::sin(2 * M_PI * i / period + phase);  // each half has variance 1/2
  }
  return x;
}
}  // namespace detail

inline Knee makeKnee(const KneeOptions& o) {
  using Eigen::Vector3d;
  jointfit::Rng shape(o.motionSeed), draw(jointfit::mixSeed(o.artefactSeed, 0x6172746566ULL));
  Knee s;
  Eigen::Matrix3Xd mov(3, 4);
  for (int k = 0; k < 4; ++k) {
    s.referenceDesign.col(k) = Vector3d(shape.uniform(-50, 50), shape.uniform(150, 250), shape.uniform(-50, 50));
    mov.col(k) = Vector3d(shape.uniform(-50, 50), -shape.uniform(150, 250), shape.uniform(-50, 50));
  }
  // Motion parameters of the configuration.
  const double cycles = shape.uniform(1.5, 3.0), phase0 = shape.uniform(0, 2 * M_PI), mid = shape.uniform(10, 40);
  const double cycles2 = shape.uniform(1.0, 2.5), phase2 = shape.uniform(0, 2 * M_PI);
  const Vector3d thighAxis = Vector3d(shape.normal(), shape.normal(), shape.normal()).normalized();
  const double thighCycles = shape.uniform(0.5, 1.5), thighAmp = shape.uniform(5, 15);
  const Vector3d c0(shape.uniform(-200, 200), shape.uniform(-200, 200), 500);
  const int n = o.frames;
  std::vector<double> art[2][3];
  jointfit::Rng shapeCopy = shape;  // the artefact's shape parameters belong to the configuration
  for (int c = 0; c < 2; ++c)
    for (int k = 0; k < 3; ++k) art[c][k] = detail::artefactSeries(n, o, shapeCopy, draw);
  s.trial.frames = n;
  s.trial.markers = 8;
  s.trial.labels = {"T1", "T2", "T3", "T4", "S1", "S2", "S3", "S4"};
  s.trial.rateHz = 100;
  s.trial.xyz.resize(static_cast<std::size_t>(n) * 24);
  std::vector<double> indep;
  for (int i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) / n;
    const Eigen::Matrix3d G =
        Eigen::AngleAxisd(thighAmp * M_PI / 180 * std::sin(2 * M_PI * thighCycles * u), thighAxis).toRotationMatrix();
    const Vector3d g = c0 + Vector3d(150 * std::sin(2 * M_PI * 0.7 * u), 60 * std::cos(2 * M_PI * 1.1 * u), 30 * std::sin(2 * M_PI * 1.9 * u));
    const double flex = (mid + 0.5 * o.romDeg * std::sin(2 * M_PI * cycles * u + phase0)) * M_PI / 180;
    Eigen::Matrix3d K = Eigen::AngleAxisd(flex, Vector3d::UnitZ()).toRotationMatrix();
    if (o.ball) K = K * Eigen::AngleAxisd(0.25 * o.romDeg * M_PI / 180 * std::sin(2 * M_PI * cycles2 * u + phase2), Vector3d::UnitX()).toRotationMatrix();
    const double amp[2] = {o.artefactMm, 0.6 * o.artefactMm};
    if (o.artefact == Artefact::Ar1) {  // AR(1) independent noise: the cluster rotations get correlated noise as well
      if (indep.empty()) for (int k = 0; k < 24; ++k) indep.push_back(draw.normal());
      else for (double& v : indep) v = o.ar1Phi * v + std::sqrt(1 - o.ar1Phi * o.ar1Phi) * draw.normal();
    }
    for (int m = 0; m < 8; ++m) {
      const int seg = m < 4 ? 0 : 1;
      Vector3d x = seg == 0 ? Vector3d(G * s.referenceDesign.col(m) + g) : Vector3d(G * (K * mov.col(m - 4)) + g);
      for (int k = 0; k < 3; ++k)
        x[k] += amp[seg] * art[seg][k][i] + o.noiseMm * (o.artefact == Artefact::Ar1 ? indep[m * 3 + k] : draw.normal());
      for (int k = 0; k < 3; ++k) s.trial.xyz[(static_cast<std::size_t>(i) * 8 + m) * 3 + k] = x[k];
    }
  }
  return s;
}

}  // namespace jointfit_test
