#include "estimators/result.h"

namespace jointfit {
// The method table and its lookups: method_registry.cpp.

const char* jointKindName(JointKind k) {
  return k == JointKind::Hinge ? "hinge" : k == JointKind::Ball ? "ball" : "unclear";
}

}  // namespace jointfit
