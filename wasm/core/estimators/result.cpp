#include "estimators/result.h"

namespace jointfit {
namespace {
struct MethodInfo { Method method; const char* name; bool axis; };
constexpr MethodInfo kMethods[kMethodCount] = {
    {Method::Sara, "sara", true},
    {Method::Att, "att", true},
    {Method::Mha, "mha", true},
    {Method::MhaUnweighted, "mha-unweighted", true},
    {Method::SchwartzMean, "schwartz-mean", true},
    {Method::SchwartzMedian, "schwartz-median", true},
    {Method::SchwartzMode, "schwartz-mode", true},
    {Method::GeometricAxis, "geometric", true},
    {Method::CylinderAxis, "cylinder", true},
    {Method::AlgebraicAxis, "algebraic", true},
    {Method::Score, "score", false},
    {Method::SphereAlgebraic, "sphere-algebraic", false},
    {Method::SphereBiasCompensated, "sphere-bias-compensated", false},
    {Method::SphereGeometric, "sphere-geometric", false},
};
}  // namespace

const char* methodName(Method m) { return kMethods[static_cast<int>(m)].name; }
bool isAxisMethod(Method m) { return kMethods[static_cast<int>(m)].axis; }

bool methodFromName(const std::string& name, Method& m) {
  for (const auto& info : kMethods)
    if (name == info.name) { m = info.method; return true; }
  return false;
}

const std::vector<Method>& axisMethods() {
  static const std::vector<Method> v = {Method::Sara, Method::Att, Method::Mha, Method::MhaUnweighted,
                                        Method::SchwartzMean, Method::SchwartzMedian, Method::SchwartzMode,
                                        Method::GeometricAxis, Method::CylinderAxis, Method::AlgebraicAxis};
  return v;
}
const std::vector<Method>& centreMethods() {
  static const std::vector<Method> v = {Method::Score, Method::SphereAlgebraic, Method::SphereBiasCompensated,
                                        Method::SphereGeometric};
  return v;
}

const char* jointKindName(JointKind k) {
  return k == JointKind::Hinge ? "hinge" : k == JointKind::Ball ? "ball" : "unclear";
}

}  // namespace jointfit
