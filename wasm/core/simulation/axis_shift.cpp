#include "simulation/axis_shift.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "estimators/geometry.h"
#include "simulation/virtual_joint.h"
#include "util/statistics.h"

namespace jointfit {

Eigen::Vector3d towardMovingCluster(Layout layout, AngleLaw law, double romDeg) {
  const double meanDeg = law == AngleLaw::Symmetric ? 0.0 : 0.5 * romDeg;
  return Eigen::AngleAxisd(rad(meanDeg), Eigen::Vector3d::UnitZ()) * movingDirectionAtZero(layout);
}

AxisShiftSummary axisShift(const ReproductionOptions& o, int cell, Method m, int trials) {
  const GridCell& c = reproductionGrid().at(static_cast<std::size_t>(cell));
  const std::vector<Method>& methods = axisMethods();
  const std::size_t k = static_cast<std::size_t>(std::find(methods.begin(), methods.end(), m) - methods.begin());
  AxisShiftSummary s;
  s.trials = trials;
  if (k >= methods.size()) { s.failures = trials; return s; }
  const Eigen::Vector3d uMoving = towardMovingCluster(o.layout, o.angleLaw, c.romDeg);
  const Eigen::Vector3d uReference = Eigen::Vector3d::UnitY();
  const std::vector<Line> axes = cellAxes(o, cell, 0, trials);
  std::vector<double> toM, toR;
  double ss = 0;
  for (int t = 0; t < trials; ++t) {
    const Line& l = axes[static_cast<std::size_t>(t) * methods.size() + k];
    const Eigen::Vector3d a = l.direction.normalized();
    if (!l.point.allFinite() || !a.allFinite() || std::abs(a.z()) < kNearPerpendicularCos) { ++s.failures; continue; }
    const Eigen::Vector3d x = l.point - (l.point.z() / a.z()) * a;  // crossing of the plane z = 0
    toM.push_back(x.dot(uMoving));
    toR.push_back(x.dot(uReference));
    ss += x.squaredNorm();
  }
  meanAndSampleSd(toM, s.meanTowardMovingMm, s.sdTowardMovingMm);
  meanAndSampleSd(toR, s.meanTowardReferenceMm, s.sdTowardReferenceMm);
  s.rmsInPlaneMm = toM.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(toM.size()));
  return s;
}

}  // namespace jointfit
