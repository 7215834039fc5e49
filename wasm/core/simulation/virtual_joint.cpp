#include "simulation/virtual_joint.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "estimators/geometry.h"
#include "util/rng.h"

namespace jointfit {

namespace {

template <class E>
struct EnumName {
  E value;
  const char* name;
};
constexpr EnumName<Scenario> kScenarios[] = {{Scenario::A, "A"}, {Scenario::B, "B"}};
constexpr EnumName<Noise> kNoises[] = {
    {Noise::Independent, "independent"}, {Noise::Collective, "collective"}, {Noise::Combined, "combined"}};
constexpr EnumName<AngleLaw> kAngleLaws[] = {{AngleLaw::Symmetric, "symmetric"}, {AngleLaw::OneSided, "one-sided"}};
constexpr EnumName<Layout> kLayouts[] = {{Layout::Opposite, "opposite"}, {Layout::Angled, "angled"}};

template <class E, std::size_t N>
const char* nameOf(const EnumName<E> (&table)[N], E value) {
  for (const auto& e : table)
    if (e.value == value) return e.name;
  return "?";
}
template <class E, std::size_t N>
bool valueOf(const EnumName<E> (&table)[N], const std::string& name, E& out) {
  for (const auto& e : table)
    if (name == e.name) { out = e.value; return true; }
  return false;
}

}  // namespace

const char* scenarioName(Scenario s) { return nameOf(kScenarios, s); }
const char* noiseName(Noise n) { return nameOf(kNoises, n); }
const char* angleLawName(AngleLaw a) { return nameOf(kAngleLaws, a); }
const char* layoutName(Layout l) { return nameOf(kLayouts, l); }
bool scenarioFromName(const std::string& name, Scenario& out) { return valueOf(kScenarios, name, out); }
bool noiseFromName(const std::string& name, Noise& out) { return valueOf(kNoises, name, out); }
bool angleLawFromName(const std::string& name, AngleLaw& out) { return valueOf(kAngleLaws, name, out); }
bool layoutFromName(const std::string& name, Layout& out) { return valueOf(kLayouts, name, out); }

Eigen::Vector3d movingDirectionAtZero(Layout l) {
  return l == Layout::Opposite ? Eigen::Vector3d(0, -1, 0) : Eigen::Vector3d(1, 0, 0);
}

namespace {

// Cluster layouts (mm, design frame). Offsets are deliberately irregular so that no cluster
// has a symmetry that would make its pose ambiguous; each spans about 60 mm in all directions.
const double kReferenceMarkers[4][3] = {{30, 105, 25}, {-25, 95, 30}, {5, 120, -30}, {-5, 80, -25}};
const double kMovingOffsets[4][3] = {{25, -5, 30}, {-30, 5, 20}, {-5, -20, -25}, {10, 20, -30}};

// Three draws in a fixed order (function arguments are evaluated in an unspecified order,
// and g++ and clang differ, which would break cross-platform reproducibility).
Eigen::Vector3d normal3(Rng& rng) {
  const double x = rng.normal(), y = rng.normal(), z = rng.normal();
  return {x, y, z};
}
Eigen::Vector3d uniform3(Rng& rng, double h) {
  const double x = rng.uniform(-h, h), y = rng.uniform(-h, h), z = rng.uniform(-h, h);
  return {x, y, z};
}

// A rotation drawn uniformly in angle up to maxDeg about a uniformly random axis.
Eigen::Matrix3d randomRotation(Rng& rng, double maxDeg) {
  Eigen::Vector3d axis = normal3(rng);
  if (axis.norm() < 1e-12) axis = Eigen::Vector3d::UnitZ();
  return Eigen::AngleAxisd(rad(rng.uniform(0.0, maxDeg)), axis.normalized()).toRotationMatrix();
}

}  // namespace

SimulatedTrial simulateHinge(const SimulationOptions& o) {
  SimulatedTrial out;
  Rng rng(o.seed);
  Eigen::Matrix3Xd ref(3, 4), mov(3, 4);
  for (int k = 0; k < 4; ++k) {
    ref.col(k) = Eigen::Vector3d(kReferenceMarkers[k][0], kReferenceMarkers[k][1], kReferenceMarkers[k][2]);
    const Eigen::Vector3d off(kMovingOffsets[k][0], kMovingOffsets[k][1], kMovingOffsets[k][2]);
    mov.col(k) = o.layout == Layout::Opposite ? Eigen::Vector3d(off + Eigen::Vector3d(0, -kMovingDistanceMm, 0))
                                              : Eigen::Vector3d(Eigen::Vector3d(off[1], off[0], off[2]) +
                                                                Eigen::Vector3d(kMovingDistanceMm, 0, 0));
  }
  out.referenceDesign = ref;
  out.axisDesign.point = Eigen::Vector3d::Zero();
  out.axisDesign.direction = Eigen::Vector3d::UnitZ();
  out.reference = {0, 1, 2, 3};
  out.moving = {4, 5, 6, 7};

  Trial& t = out.trial;
  t.frames = o.frames;
  t.markers = 8;
  t.labels = {"R1", "R2", "R3", "R4", "M1", "M2", "M3", "M4"};
  t.rateHz = 100.0;
  t.firstFrame = 1;
  t.xyz.assign(static_cast<std::size_t>(o.frames) * 8 * 3, 0.0);
  out.angleDeg.resize(static_cast<std::size_t>(std::max(0, o.frames)));

  const bool noiseInd = o.noise != Noise::Collective;
  const bool noiseCol = o.noise != Noise::Independent;
  auto gaussian3 = [&]() -> Eigen::Vector3d { return normal3(rng) * o.noiseSdMm; };
  for (int f = 0; f < o.frames; ++f) {
    const double lo = o.angleLaw == AngleLaw::Symmetric ? -o.romDeg : 0.0;
    const double phi = rng.uniform(lo, o.romDeg);
    out.angleDeg[static_cast<std::size_t>(f)] = phi;
    Eigen::Matrix3d Rz = Eigen::AngleAxisd(rad(phi), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    if (o.ball) Rz = Eigen::AngleAxisd(rad(rng.uniform(lo, o.romDeg)), Eigen::Vector3d::UnitX()).toRotationMatrix() * Rz;
    Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    if (o.scenario == Scenario::B) {
      g = uniform3(rng, o.globalTranslationMm);
      if (o.globalRotationDeg > 0) G = randomRotation(rng, o.globalRotationDeg);
    }
    const bool refNoisy = o.scenario == Scenario::B;
    const Eigen::Vector3d colRef = (noiseCol && refNoisy) ? gaussian3() : Eigen::Vector3d::Zero();
    const Eigen::Vector3d colMov = noiseCol ? gaussian3() : Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector3d xr = G * ref.col(k) + g + colRef;
      if (noiseInd && refNoisy) xr += gaussian3();
      Eigen::Vector3d xm = G * (Rz * mov.col(k)) + g + colMov;
      if (noiseInd) xm += gaussian3();
      for (int c = 0; c < 3; ++c) {
        t.xyz[(static_cast<std::size_t>(f) * 8 + k) * 3 + c] = xr[c];
        t.xyz[(static_cast<std::size_t>(f) * 8 + 4 + k) * 3 + c] = xm[c];
      }
    }
  }
  return out;
}

bool axisDistanceEq3(const Line& estimate, const Line& exact, const Eigen::Vector3d& jointCentre, double& d,
                     double planeOffsetMm) {
  const Eigen::Vector3d ax = exact.direction.normalized();
  const Eigen::Vector3d a = estimate.direction.normalized();
  const double c = a.dot(ax);
  if (std::abs(c) < kNearPerpendicularCos || !estimate.point.allFinite() || !a.allFinite()) {
    d = std::numeric_limits<double>::infinity();
    return false;
  }
  const Eigen::Vector3d centre = nearestOnLine(exact.point, ax, jointCentre);
  double sum = 0.0;
  for (double h : {-planeOffsetMm, planeOffsetMm}) {
    const Eigen::Vector3d planePoint = centre + h * ax;
    const double s = (planePoint - estimate.point).dot(ax) / c;  // intersection parameter
    const Eigen::Vector3d x = estimate.point + s * a;
    const Eigen::Vector3d inPlane = x - planePoint;  // lies in the plane, from the exact axis
    sum += inPlane.squaredNorm();
  }
  d = std::sqrt(0.5 * sum);  // Eq. (3)
  return true;
}

}  // namespace jointfit
