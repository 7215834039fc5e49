#include "estimators/method_registry.h"

#include <iterator>

#include "estimators/geometry.h"

namespace jointfit {
namespace {

using F = MethodFamily;
// One line per method, in enum order (checked below). The colours are the page's palette.
constexpr MethodInfo kRegistry[] = {
    {Method::Sara, "sara", true, F::Transformation, false, "SARA", "SARA", "#d62728", sara},
    {Method::Att, "att", true, F::Transformation, false, "ATT", "ATT", "#ff7f0e", att},
    {Method::Mha, "mha", true, F::Transformation, false, "mean helical axis", "MHA", "#2ca02c",
     [](const JointData& d, const std::vector<int>& s, const EstimateOptions& o) { return meanHelicalAxis(d, s, true, o); }},
    {Method::MhaUnweighted, "mha-unweighted", true, F::Transformation, false, "mean helical axis (unweighted)",
     "MHA (unweighted)", "#98df8a",
     [](const JointData& d, const std::vector<int>& s, const EstimateOptions& o) { return meanHelicalAxis(d, s, false, o); }},
    {Method::SchwartzMean, "schwartz-mean", true, F::Transformation, false, "Schwartz (mean)", "Schwartz mean", "#9467bd",
     [](const JointData& d, const std::vector<int>& s, const EstimateOptions& o) { return schwartz(d, s, Averaging::Mean, o); }},
    {Method::SchwartzMedian, "schwartz-median", true, F::Transformation, false, "Schwartz (median)", "Schwartz median",
     "#c5b0d5",
     [](const JointData& d, const std::vector<int>& s, const EstimateOptions& o) { return schwartz(d, s, Averaging::Median, o); }},
    {Method::SchwartzMode, "schwartz-mode", true, F::Transformation, false, "Schwartz (mode)", "Schwartz mode", "#8c564b",
     [](const JointData& d, const std::vector<int>& s, const EstimateOptions& o) { return schwartz(d, s, Averaging::Mode, o); }},
    {Method::GeometricAxis, "geometric", true, F::Fit, true, "geometric axis fit", "geometric fit", "#17becf", geometricAxisFit},
    {Method::CylinderAxis, "cylinder", true, F::Fit, true, "cylinder axis fit", "cylinder fit", "#e377c2", cylinderAxisFit},
    {Method::AlgebraicAxis, "algebraic", true, F::Fit, true, "algebraic axis fit", "algebraic fit", "#7f7f7f", algebraicAxisFit},
    {Method::Score, "score", false, F::Transformation, false, "SCoRE", "SCoRE", "#393b79", score},
    {Method::SphereAlgebraic, "sphere-algebraic", false, F::Fit, true, "sphere fit (algebraic)", "sphere (algebraic)",
     "#1f77b4", sphereFitAlgebraic},
    {Method::SphereBiasCompensated, "sphere-bias-compensated", false, F::Fit, true, "sphere fit (bias-compensated)",
     "sphere (bias-compensated)", "#bcbd22", sphereFitBiasCompensated},
    {Method::SphereGeometric, "sphere-geometric", false, F::Fit, true, "sphere fit (geometric)", "sphere (geometric)",
     "#637939", sphereFitGeometric},
    // An axis or a centre by the joint (knee: SARA's axis, hip: SCoRE's centre); it reads the trial's
    // landmarks, so analyse() runs it (analysis/fusion.h), not runMethod.
    {Method::Fused, "fused", false, F::Fusion, false, "functional fused with anatomical prediction", "fused", "#000000",
     [](const JointData&, const std::vector<int>&, const EstimateOptions&) {
       Result r;
       r.method = Method::Fused;
       r.isAxis = false;
       r.status = Status::InvalidInput;
       r.message = "the fused estimate needs the trial's landmarks: run it through the analysis";
       return r;
     }},
};
constexpr int kRegistrySize = static_cast<int>(sizeof kRegistry / sizeof kRegistry[0]);
static_assert(kRegistrySize == kMethodCount, "one registry line per Method");

constexpr bool inEnumOrder() {
  for (int k = 0; k < kRegistrySize; ++k)
    if (static_cast<int>(kRegistry[k].method) != k) return false;
  return true;
}
static_assert(inEnumOrder(), "registry lines in Method enum order");

std::vector<Method> methodsOfKind(bool axis) {
  std::vector<Method> v;
  for (const MethodInfo& m : kRegistry)
    if (m.axis == axis && m.family != MethodFamily::Fusion) v.push_back(m.method);
  return v;
}

}  // namespace

const std::vector<MethodInfo>& methodRegistry() {
  static const std::vector<MethodInfo> v(std::begin(kRegistry), std::end(kRegistry));
  return v;
}
const MethodInfo& methodInfo(Method m) { return kRegistry[static_cast<int>(m)]; }

const char* methodFamilyName(MethodFamily f) {
  return f == MethodFamily::Fit ? "fit" : f == MethodFamily::Fusion ? "fusion" : "transformation";
}

const char* methodName(Method m) { return methodInfo(m).id; }
bool isAxisMethod(Method m) { return methodInfo(m).axis; }
bool needsMarkers(Method m) { return methodInfo(m).needsMarkers; }

bool methodFromName(const std::string& name, Method& m) {
  for (const MethodInfo& info : kRegistry)
    if (name == info.id) { m = info.method; return true; }
  return false;
}

const std::vector<Method>& axisMethods() {
  static const std::vector<Method> v = methodsOfKind(true);
  return v;
}
const std::vector<Method>& centreMethods() {
  static const std::vector<Method> v = methodsOfKind(false);
  return v;
}

Result runMethod(Method method, const JointData& data, const std::vector<int>& sel, const EstimateOptions& o) {
  if (static_cast<int>(method) < 0 || static_cast<int>(method) >= kMethodCount) {
    Result unknown;  // not failed(): that reads the registry line this method does not have
    unknown.method = method;
    unknown.status = Status::InvalidInput;
    unknown.message = "unknown method";
    return unknown;
  }
  if (needsMarkers(method) && data.movingInRef.size() != data.frames.size())
    return failed(method, Status::InvalidInput, "this fit needs the moving markers (JointData built without them)");
  return methodInfo(method).run(data, sel, o);
}

}  // namespace jointfit
