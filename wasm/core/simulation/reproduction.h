// The paper's experiment (Ehrig et al. 2007, §2.3, Figs. 3-4): every axis method on the
// virtual hinge joint over the grid scenario {A, B} x noise {independent, collective,
// combined} x RoM {5, 10, 20, 30, 45, 90} deg, n_t trials of 200 frames per cell, scored by the
// RMS of Eq. 3 over trials (Eq. 4).
//
// Every trial runs the full pipeline a user's data would: simulated markers -> segment poses
// (pose module) -> estimators; the estimate, in the reference segment's local frame, is mapped
// into the design frame through the least-squares fit of the reference shape onto the design
// marker positions, and compared with the exact axis there. Each trial has its own seed,
// mixSeed(seed, cell, trial), so results do not depend on how trials are split among threads
// or web workers.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "estimators/estimators.h"
#include "simulation/virtual_joint.h"

namespace jointfit {

struct ReproductionOptions {
  int trials = 1000;
  std::uint64_t seed = 1;
  int frames = 200;
  double noiseSdMm = 1.0;
  AngleLaw angleLaw = AngleLaw::Symmetric;
  Layout layout = Layout::Opposite;
  double globalTranslationMm = 100.0;
  double globalRotationDeg = 0.0;
  double planeOffsetMm = 10.0;  ///< Eq. 3's planes at +-this from the joint centre (the paper's 1 cm)
  EstimateOptions estimate;
};

/// One virtual-joint trial's axes scored as the grid scores them: the reference segment's local
/// frame mapped onto the design frame by the least-squares fit (rigid, no scale) of its shape
/// onto the design markers, then each axis, given in that local frame, scored by Eq. 3 against
/// the exact axis (design z through the origin) with planes at +-planeOffsetMm.
struct DesignScore {
  Eigen::Matrix3d R;                 ///< design <- reference local
  Eigen::Vector3d t;
  std::vector<Line> axes;            ///< the axes in the design frame
  std::vector<double> distancesMm;   ///< Eq. 3; +infinity for an axis perpendicular to the exact one
};
DesignScore scoreInDesign(const Eigen::Matrix3Xd& shapeLocal, const Eigen::Matrix3Xd& referenceDesign,
                          const std::vector<Line>& axesLocal, double planeOffsetMm = 10.0);

struct GridCell {
  Scenario scenario;
  Noise noise;
  double romDeg;
};
/// The 36 cells in output order: scenario, then noise, then RoM.
const std::vector<GridCell>& reproductionGrid();
const std::vector<double>& reproductionRoms();

/// The simulation options of trial `trial` of grid cell `cell` (c = reproductionGrid()[cell]).
SimulationOptions gridTrialOptions(const ReproductionOptions& o, const GridCell& c, int cell, int trial);

/// Eq. 3 distances (mm) of every axis method for trials [begin, end) of one cell, laid out
/// [trial][method] in axisMethods() order; +infinity marks a failure (an estimator status other
/// than Ok, or an estimate perpendicular to the exact axis).
std::vector<double> cellDistances(const ReproductionOptions& o, int cell, int begin, int end);

/// The grid's axes themselves, for the bias study: for trials [begin, end) of one cell, each
/// method's axis in the design frame, laid out [trial][method] in axisMethods() order; a failed
/// estimate has a NaN point and direction.
std::vector<Line> cellAxes(const ReproductionOptions& o, int cell, int begin, int end);

struct CellSummary {
  GridCell cell;
  Method method;
  double rmsCm;     ///< Eq. 4 over the trials that did not fail (NaN if all failed)
  double rmsAllCm;  ///< Eq. 4 over all trials, a failure counting as an infinite distance (so inf if any failed)
  double medianCm;  ///< median over all trials, failures as infinite distances
  int trials;
  int failures;
};
/// Aggregates the distances of all trials of a cell (size trials x methods) into one row per method.
std::vector<CellSummary> summariseCell(const GridCell& cell, const std::vector<double>& distances, int trials);

/// CSV with the header scenario,noise,rom_deg,method,rms_cm,n_trials,failures,rms_all_cm,median_cm.
std::string reproductionCsv(const std::vector<CellSummary>& rows);
/// Figures 3 and 4 as one SVG: rows scenario A / B, columns by noise, log RMS vs RoM.
std::string reproductionSvg(const std::vector<CellSummary>& rows, const ReproductionOptions& o);

}  // namespace jointfit
