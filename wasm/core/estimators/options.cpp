// Names of the estimator options that the JS API and the CLI pass as strings.
#include "estimators/estimators.h"

namespace jointfit {

const char* fitStartName(FitStart f) {
  return f == FitStart::Best ? "best" : f == FitStart::Algebraic ? "algebraic" : "sara";
}

bool fitStartFromName(const std::string& name, FitStart& f) {
  for (FitStart c : {FitStart::Best, FitStart::Algebraic, FitStart::Sara})
    if (name == fitStartName(c)) { f = c; return true; }
  return false;
}

const char* artefactPriorName(ArtefactPrior a) {
  return a == ArtefactPrior::None ? "none" : a == ArtefactPrior::Typical ? "typical" : "high";
}

bool artefactPriorFromName(const std::string& name, ArtefactPrior& a) {
  for (ArtefactPrior c : {ArtefactPrior::None, ArtefactPrior::Typical, ArtefactPrior::High})
    if (name == artefactPriorName(c)) { a = c; return true; }
  return false;
}

const char* schwartzOriginName(SchwartzOrigin s) {
  return s == SchwartzOrigin::Joint ? "joint" : s == SchwartzOrigin::Midpoint ? "midpoint"
         : s == SchwartzOrigin::ReferenceCentroid ? "reference-centroid" : "moving-centroid";
}

bool schwartzOriginFromName(const std::string& name, SchwartzOrigin& s) {
  for (SchwartzOrigin c : {SchwartzOrigin::Joint, SchwartzOrigin::Midpoint, SchwartzOrigin::ReferenceCentroid,
                           SchwartzOrigin::MovingCentroid})
    if (name == schwartzOriginName(c)) { s = c; return true; }
  return false;
}

}  // namespace jointfit
