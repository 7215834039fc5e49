// Writes the core's two registries as JSON for JavaScript (scripts/build.sh runs it after every
// native build; the generated files are committed so that vite and the tests work from a checkout):
//   jointfit_native_registry_json methods      > web/src/generated/methods.json
//       the method registry (estimators/method_registry.h): results.js, teaching mode and the CLI
//       import it and keep no list of their own;
//   jointfit_native_registry_json error-codes  > web/src/generated/error-codes.json
//       the error codes (util/error_codes.h): web/src/lib/errors.js;
//   jointfit_native_registry_json limits       > web/src/generated/limits.json
//       the core's thresholds that the page applies too (analysis/analysis.h): the long trial.
//   jointfit_native_registry_json enums        > web/src/generated/enums.json
//       the names of every option value the core takes as a string (fit starts, Schwartz origins,
//       the virtual joint's layouts and angle laws, bootstrap modes, sides, joints, priors), each
//       list in the core's order with its default first: the CLI's option table
//       (web/cli/options.mjs) and teaching mode read them and keep no list of their own.
// tests/js/methods.test.js and tests/js/errors.test.js hold them equal to the wasm module's bound
// methods(), errorCodes() and limits().
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>
#include <utility>

#include <vector>

#include "analysis/analysis.h"
#include "analysis/anatomy.h"
#include "analysis/fusion.h"
#include "estimators/block_bootstrap.h"
#include "estimators/estimators.h"
#include "simulation/virtual_joint.h"
#include "estimators/method_registry.h"
#include "util/error_codes.h"

namespace {

std::string quoted(const char* s) {
  std::string q = "\"";
  for (const char* c = s; *c; ++c) {
    if (*c == '"' || *c == '\\') q += '\\';
    q += *c;
  }
  return q + "\"";
}

void methods() {
  using namespace jointfit;
  const auto& registry = methodRegistry();
  std::printf("[\n");
  for (std::size_t k = 0; k < registry.size(); ++k) {
    const MethodInfo& m = registry[k];
    std::printf("  {\"id\": %s, \"kind\": %s, \"family\": %s, \"needsMarkers\": %s, \"name\": %s, \"short\": %s, \"colour\": %s}%s\n",
                quoted(m.id).c_str(), m.family == MethodFamily::Fusion ? "\"fused\"" : m.axis ? "\"axis\"" : "\"centre\"", quoted(methodFamilyName(m.family)).c_str(),
                m.needsMarkers ? "true" : "false", quoted(m.name).c_str(), quoted(m.shortName).c_str(),
                quoted(m.colour).c_str(), k + 1 < registry.size() ? "," : "");
  }
  std::printf("]\n");
}

void errorCodes() {
  using namespace jointfit;
  const std::size_t n = sizeof kErrorCodes / sizeof kErrorCodes[0];
  std::printf("[\n");
  for (std::size_t k = 0; k < n; ++k) {
    const ErrorCodeInfo& e = kErrorCodes[k];
    std::printf("  {\"code\": %s, \"source\": %s, \"meaning\": %s}%s\n", quoted(e.code).c_str(),
                quoted(errorSourceName(e.source)).c_str(), quoted(e.meaning).c_str(), k + 1 < n ? "," : "");
  }
  std::printf("]\n");
}

template <class E, class Name>
std::string names(std::initializer_list<E> values, Name name) {
  std::string s = "[";
  for (E v : values) s += (s.size() > 1 ? ", " : "") + quoted(name(v));
  return s + "]";
}

void enums() {
  using namespace jointfit;
  std::vector<std::pair<const char*, std::string>> e = {
      {"fitStart", names({FitStart::Best, FitStart::Algebraic, FitStart::Sara}, fitStartName)},
      {"schwartzOrigin", names({SchwartzOrigin::Joint, SchwartzOrigin::Midpoint, SchwartzOrigin::ReferenceCentroid,
                                SchwartzOrigin::MovingCentroid},
                               schwartzOriginName)},
      {"layout", names({Layout::Opposite, Layout::Angled}, layoutName)},
      {"angleLaw", names({AngleLaw::Symmetric, AngleLaw::OneSided}, angleLawName)},
      {"scenario", names({Scenario::A, Scenario::B}, scenarioName)},
      {"noise", names({Noise::Independent, Noise::Collective, Noise::Combined}, noiseName)},
      {"bootstrapMode", names({BootstrapMode::Block, BootstrapMode::Frames}, bootstrapModeName)},
      {"side", names({Side::Left, Side::Right}, sideName)},
      {"joint", names({JointName::Knee, JointName::Hip, JointName::Ankle, JointName::Shoulder, JointName::Elbow,
                       JointName::Wrist},
                      jointName)},
      {"artefactPrior", names({ArtefactPrior::Typical, ArtefactPrior::None, ArtefactPrior::High}, artefactPriorName)},
      {"prior", names({0, 1}, [](int k) { return kPriorNames[k]; })},
  };
  std::printf("{\n");
  for (std::size_t k = 0; k < e.size(); ++k)
    std::printf("  %s: %s%s\n", quoted(e[k].first).c_str(), e[k].second.c_str(), k + 1 < e.size() ? "," : "");
  std::printf("}\n");
}

void limits() { std::printf("{\"longTrialFrames\": %d}\n", jointfit::kLongTrialFrames); }

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && !std::strcmp(argv[1], "methods")) methods();
  else if (argc == 2 && !std::strcmp(argv[1], "error-codes")) errorCodes();
  else if (argc == 2 && !std::strcmp(argv[1], "limits")) limits();
  else if (argc == 2 && !std::strcmp(argv[1], "enums")) enums();
  else {
    std::fprintf(stderr, "usage: jointfit_native_registry_json methods|error-codes|limits|enums\n");
    return 2;
  }
  return 0;
}
