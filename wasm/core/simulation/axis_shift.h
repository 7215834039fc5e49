// The errors-in-variables bias of the virtual joint's axis estimates: where, on average, the
// estimated axis crosses the plane through the joint centre normal to the exact axis, measured
// toward the moving cluster and toward the reference cluster.
//
// Why it exists: SARA and ATT (and the fits) regress on noisy poses. With noise on the moving
// cluster only (scenario A) the estimated axis is not merely scattered about the exact one but
// displaced, on average, toward the noisy cluster; in scenario B the reference cluster's noise
// pulls it toward the reference cluster as well. With the clusters on opposite sides of the axis
// (Layout::Opposite) those two pulls point in opposite directions and partly cancel; at 90 deg
// (Layout::Angled) they are orthogonal and do not. README §"The paper's experiment" reports the
// measured values; `jointfit_reproduce --bias` prints them.
#pragma once
#include <vector>

#include "simulation/reproduction.h"

namespace jointfit {

struct AxisShiftSummary {
  double meanTowardMovingMm = 0;     ///< mean signed shift along the unit vector toward the moving cluster
  double sdTowardMovingMm = 0;       ///< its SD over trials
  double meanTowardReferenceMm = 0;  ///< the same toward the reference cluster (+y in the design frame)
  double sdTowardReferenceMm = 0;
  double rmsInPlaneMm = 0;           ///< RMS of the in-plane offset's length (the Eq. 3 distance at planes +-0)
  int trials = 0;
  int failures = 0;                  ///< trials whose estimate failed or does not cross the plane
};

/// The unit vector (design frame) from the axis toward the moving cluster's centre at the angle
/// law's mean angle (0 for the symmetric law, RoM/2 for the one-sided one).
Eigen::Vector3d towardMovingCluster(Layout layout, AngleLaw law, double romDeg);

/// The shift of method `m`'s axis over trials [0, trials) of grid cell `cell` (the grid's own
/// trials and seeds: the same trials cellDistances scores).
AxisShiftSummary axisShift(const ReproductionOptions& o, int cell, Method m, int trials);

}  // namespace jointfit
