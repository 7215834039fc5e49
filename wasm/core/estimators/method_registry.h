// The one list of methods: every estimator with its id, kind, family, what it reads, how the
// page and the plots name and colour it, and the function that runs it. runMethod, needsMarkers,
// methodName/methodFromName, axisMethods()/centreMethods(), the reproduction SVG and (through
// wasm/tools/native_methods_json.cpp -> web/src/generated/methods.json) every JavaScript list
// read this table. Adding a method: its .cpp, its enum value (result.h) and declaration
// (estimators.h), one line in method_registry.cpp, its test, and the README.
#pragma once
#include <vector>

#include "estimators/estimators.h"

namespace jointfit {

/// The paper's classification (Ehrig et al. 2007 §4): transformation techniques use the
/// segments' poses; fitting techniques fit the moving markers' paths (circles, cylinders, spheres).
/// Fusion: a functional method combined with an anatomical prediction (analysis/fusion.h).
enum class MethodFamily { Transformation, Fit, Fusion };
const char* methodFamilyName(MethodFamily f);  ///< "transformation", "fit", "fusion"

using MethodFunction = Result (*)(const JointData& data, const std::vector<int>& sel, const EstimateOptions& o);

struct MethodInfo {
  Method method;
  const char* id;          ///< stable name: CLI --method, JSON "method", "sara", "mha-unweighted", ...
  bool axis;               ///< an axis (true) or a centre of rotation
  MethodFamily family;
  bool needsMarkers;       ///< reads JointData::movingInRef (the fits)
  const char* name;        ///< display name, as the survey calls it: "mean helical axis (unweighted)"
  const char* shortName;   ///< legends and tight tables: "MHA (unweighted)"
  const char* colour;      ///< "#rrggbb", the same in every view, legend, table and plot
  MethodFunction run;
};

/// Every method, in enum order (axis methods first, in the paper's order, then the centres).
const std::vector<MethodInfo>& methodRegistry();
const MethodInfo& methodInfo(Method m);

}  // namespace jointfit
