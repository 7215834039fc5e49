// The virtual hinge joint of Ehrig et al. 2007, §2.1 and §2.3 (docs/methods.md §5).
//
// Two segments of four markers each share a hinge axis: the design frame's z axis through the
// joint centre at its origin (the intersection of the two segments' long axes). The reference
// segment's cluster is centred 100 mm from the axis on +y; the moving segment's 150 mm away,
// on -y (layout Opposite, like a knee) or on +x (layout Angled, 90 deg to the reference). Each
// frame the moving segment is turned about the axis by an angle drawn uniformly from
// [-RoM, RoM] (AngleLaw::Symmetric) or [0, RoM] (AngleLaw::OneSided).
// Scenario A: the reference segment stands still without noise; noise is applied to the
// moving markers. Scenario B: noise on both sets, and the whole joint (axis and both clusters)
// is displaced every frame by a random translation, uniform in a cube of half-width
// globalTranslationMm, and optionally a random rotation of up to globalRotationDeg.
// Noise (SD noiseSdMm per coordinate): Independent — per marker per frame; Collective — one
// offset per marker set per frame, shared by its markers (skin sliding over bone); Combined —
// both. Everything is drawn from one seeded stream, so a seed reproduces a trial exactly on
// every platform.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "estimators/result.h"
#include "trial/trial.h"

namespace jointfit {

enum class Scenario { A, B };
enum class Noise { Independent, Collective, Combined };
enum class AngleLaw { Symmetric, OneSided };
enum class Layout { Opposite, Angled };

const char* scenarioName(Scenario s);  ///< "A", "B"
const char* noiseName(Noise n);        ///< "independent", "collective", "combined"
const char* angleLawName(AngleLaw a);  ///< "symmetric", "one-sided"
const char* layoutName(Layout l);      ///< "opposite", "angled"
/// Strict inverses of the names above: false (and `out` unchanged) for any other string, so that
/// the binding and the reproduction program reject a misspelt option instead of defaulting.
bool scenarioFromName(const std::string& name, Scenario& out);
bool noiseFromName(const std::string& name, Noise& out);
bool angleLawFromName(const std::string& name, AngleLaw& out);
bool layoutFromName(const std::string& name, Layout& out);

/// The clusters' geometry (mm, design frame), as README §"The paper's experiment" states it.
/// Reference: centred about kReferenceDistanceMm from the axis on +y. Moving: centred
/// kMovingDistanceMm from the axis, on -y (Opposite) or +x (Angled). Each cluster's markers
/// lie within kClusterHalfSpreadMm of its centre along every design axis.
constexpr double kReferenceDistanceMm = 100.0;
constexpr double kMovingDistanceMm = 150.0;
constexpr double kClusterHalfSpreadMm = 30.0;
/// Unit vector from the axis toward the moving cluster's centre at angle 0 (design frame).
Eigen::Vector3d movingDirectionAtZero(Layout l);

struct SimulationOptions {
  Scenario scenario = Scenario::A;
  Noise noise = Noise::Independent;
  double romDeg = 90.0;
  int frames = 200;
  double noiseSdMm = 1.0;
  AngleLaw angleLaw = AngleLaw::Symmetric;
  Layout layout = Layout::Opposite;
  double globalTranslationMm = 100.0;  ///< scenario B only
  double globalRotationDeg = 0.0;      ///< scenario B only
  /// A ball joint instead of the hinge: the moving segment also turns about the design x axis
  /// (through the centre) by a second angle drawn like the first, so the exact answer is the
  /// centre at the origin (for SCoRE and the sphere fits).
  bool ball = false;
  std::uint64_t seed = 1;
};

struct SimulatedTrial {
  Trial trial;                          ///< markers 0-3 reference ("R1".."R4"), 4-7 moving ("M1".."M4")
  std::vector<int> reference, moving;   ///< marker indices
  Eigen::Matrix3Xd referenceDesign;     ///< reference markers in the design frame (3 x 4)
  Line axisDesign;                      ///< the exact axis: z through the origin
  std::vector<double> angleDeg;         ///< the moving segment's angle per frame
};

SimulatedTrial simulateHinge(const SimulationOptions& options);

/// An estimated axis whose direction has |cos| below this with the exact axis (the normal of
/// Eq. 3's planes) is (nearly) perpendicular to it: its crossings of those planes are not usable.
/// The one cut-off of Eq. 3 (axisDistanceEq3) and of the axis-shift study's crossing of the plane
/// z = 0 (simulation/axis_shift.cpp).
constexpr double kNearPerpendicularCos = 1e-3;

/// Paper Eq. 3: distance between an estimated axis and the exact one (both in the design frame),
/// from their intersections with two planes normal to the exact axis at +-planeOffsetMm from
/// the joint centre. Returns false (a failure, d = infinity) when the estimate is (nearly)
/// perpendicular to the exact axis (kNearPerpendicularCos) and so misses a plane.
bool axisDistanceEq3(const Line& estimate, const Line& exact, const Eigen::Vector3d& jointCentre, double& d,
                     double planeOffsetMm = 10.0);

}  // namespace jointfit
