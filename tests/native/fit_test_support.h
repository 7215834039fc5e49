// Shared scaffolding of the fit tests (fitting_test.cpp, sphere_fits_test.cpp): a named fit,
// random rotations, movingInRef from lab markers, the frame selection, the finiteness check.
#pragma once
#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <vector>

#include "estimators/estimators.h"
#include "util/rng.h"

namespace jointfit_test {

using FitFn = std::function<jointfit::Result(const jointfit::JointData&, const std::vector<int>&,
                                             const jointfit::EstimateOptions&)>;
struct NamedFit {
  const char* name;
  jointfit::Method method;
  FitFn fit;
};

inline Eigen::Matrix3d randomRotation(jointfit::Rng& rng) {
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  return q.normalized().toRotationMatrix();
}

/// Fills movingInRef from the lab markers and the reference poses: R^T (x - t).
inline void refreshMovingInRef(jointfit::JointData& d, const std::vector<Eigen::Matrix3Xd>& markersLab) {
  d.movingInRef.resize(d.frames.size());
  for (std::size_t i = 0; i < d.frames.size(); ++i)
    d.movingInRef[i] = d.R[i].transpose() * (markersLab[i].colwise() - d.t[i]);
}

inline std::vector<int> everyFrame(const jointfit::JointData& d) {
  std::vector<int> sel(d.size());
  for (int i = 0; i < d.size(); ++i) sel[i] = i;
  return sel;
}

/// No NaN or infinity in any output field (degenerate input must give a status, not NaN).
inline bool allOutputsFinite(const jointfit::Result& r) {
  return r.axisRef.point.allFinite() && r.axisRef.direction.allFinite() && r.axisMov.point.allFinite() &&
         r.axisMov.direction.allFinite() && r.centreRef.allFinite() && r.centreMov.allFinite() &&
         std::isfinite(r.residualRmsMm) && r.singularValues.allFinite();
}

}  // namespace jointfit_test
