// Writes the core's registries as JSON for JavaScript (scripts/build.sh runs it after every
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
//       (web/cli/options.mjs) and teaching mode read them and keep no list of their own;
//   jointfit_native_registry_json schema       > web/src/generated/schema.json
//       every option the bound calls take (the analysis request and its estimate options, the
//       virtual joint's simulate, the grid's reproduce, scoreInDesign, the segment suggestion):
//       its type, default (from the core's structs), range (from the core's limit constants) and
//       unit, and every enum with one constant name per value (web/src/lib/schema.js reads it);
//   jointfit_native_registry_json options      > web/src/generated/options.d.ts
//       the enums as TypeScript unions, which web/src/wasm/jointfit.d.mts imports.
// tests/js/methods.test.js and tests/js/errors.test.js hold them equal to the wasm module's bound
// methods(), errorCodes() and limits(); tests/js/schema.test.js holds the schema to the module's
// answers and the hand-written files under web/ to spelling no option value of their own.
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>
#include <utility>

#include <vector>

#include "analysis/analysis.h"
#include "analysis/anatomy.h"
#include "analysis/fusion.h"
#include "analysis/fusion_study.h"
#include "estimators/block_bootstrap.h"
#include "estimators/estimators.h"
#include "pose/pose.h"
#include "simulation/limits.h"
#include "simulation/reproduction.h"
#include "simulation/virtual_joint.h"
#include "estimators/method_registry.h"
#include "util/error_codes.h"
#include "util/format.h"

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

/// Every enum the core takes as a string: its names in the core's order, the default first.
std::vector<std::pair<const char*, std::vector<std::string>>> enumLists() {
  using namespace jointfit;
  const auto list = [](auto values, auto name) {
    std::vector<std::string> v;
    for (auto x : values) v.push_back(name(x));
    return v;
  };
  return {
      {"fitStart", list(std::initializer_list<FitStart>{FitStart::Best, FitStart::Algebraic, FitStart::Sara}, fitStartName)},
      {"schwartzOrigin", list(std::initializer_list<SchwartzOrigin>{SchwartzOrigin::Joint, SchwartzOrigin::Midpoint,
                                                                    SchwartzOrigin::ReferenceCentroid, SchwartzOrigin::MovingCentroid},
                              schwartzOriginName)},
      {"layout", list(std::initializer_list<Layout>{Layout::Opposite, Layout::Angled}, layoutName)},
      {"angleLaw", list(std::initializer_list<AngleLaw>{AngleLaw::Symmetric, AngleLaw::OneSided}, angleLawName)},
      {"scenario", list(std::initializer_list<Scenario>{Scenario::A, Scenario::B}, scenarioName)},
      {"noise", list(std::initializer_list<Noise>{Noise::Independent, Noise::Collective, Noise::Combined}, noiseName)},
      {"bootstrapMode", list(std::initializer_list<BootstrapMode>{BootstrapMode::Block, BootstrapMode::Frames}, bootstrapModeName)},
      {"side", list(std::initializer_list<Side>{Side::Left, Side::Right}, sideName)},
      {"joint", list(std::initializer_list<JointName>{JointName::Knee, JointName::Hip, JointName::Ankle, JointName::Shoulder,
                                                       JointName::Elbow, JointName::Wrist},
                     jointName)},
      {"artefactPrior", list(std::initializer_list<ArtefactPrior>{ArtefactPrior::Typical, ArtefactPrior::None, ArtefactPrior::High},
                             artefactPriorName)},
      {"prior", list(std::initializer_list<int>{0, 1}, [](int k) { return kPriorNames[k]; })},
  };
}

std::string quotedList(const std::vector<std::string>& v) {
  std::string s = "[";
  for (const std::string& x : v) s += (s.size() > 1 ? ", " : "") + quoted(x.c_str());
  return s + "]";
}

void enums() {
  const auto e = enumLists();
  std::printf("{\n");
  for (std::size_t k = 0; k < e.size(); ++k)
    std::printf("  %s: %s%s\n", quoted(e[k].first).c_str(), quotedList(e[k].second).c_str(), k + 1 < e.size() ? "," : "");
  std::printf("}\n");
}

/// A value's constant name for JavaScript: "reference-centroid" -> "ReferenceCentroid".
std::string constantName(const std::string& v) {
  std::string c;
  bool up = true;
  for (char ch : v) {
    if (ch == '-') { up = true; continue; }
    c += up ? static_cast<char>(std::toupper(static_cast<unsigned char>(ch))) : ch;
    up = false;
  }
  return c;
}

/// A type name for TypeScript: "fitStart" -> "FitStart".
std::string typeName(const char* e) {
  std::string t = e;
  t[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(t[0])));
  return t;
}

/// A JSON number: every digit of x (util/format.h).
std::string number(double x) { return jointfit::formatNumber("%.17g", x); }

/// One option of a call, as JSON: {"type", "default", "min", "max", "exclusiveMin", "unit", "enum"}.
/// type: integer, number, boolean, enum (one of enums[enum].values), string, indices (marker
/// indices), methods (method ids), file ({ bytes, fileName }). A missing default: none given (the
/// core decides, or the option is required); null: unknown unless given.
struct Spec {
  std::string s;
  Spec& type(const char* t) { return add("type", quoted(t)); }
  Spec& dflt(double x) { return add("default", number(x)); }
  Spec& dflt(bool b) { return add("default", b ? "true" : "false"); }
  Spec& dflt(const char* x) { return add("default", x ? quoted(x) : "null"); }
  Spec& min(double x) { return add("min", number(x)); }
  Spec& max(double x) { return add("max", number(x)); }
  Spec& exclusiveMin(double x) { return add("exclusiveMin", number(x)); }
  Spec& unit(const char* u) { return add("unit", quoted(u)); }
  Spec& of(const char* e) { return add("enum", quoted(e)); }
  Spec& add(const char* k, const std::string& v) {
    s += (s.empty() ? "" : ", ") + quoted(k) + ": " + v;
    return *this;
  }
};

Spec integer(double d) { return std::move(Spec().type("integer").dflt(d)); }
Spec real(double d) { return std::move(Spec().type("number").dflt(d)); }
Spec boolean(bool d) { return std::move(Spec().type("boolean").dflt(d)); }
Spec choice(const char* e, const char* d) { return std::move(Spec().type("enum").of(e).dflt(d)); }
Spec of(const char* type) { return std::move(Spec().type(type)); }
Spec seed(std::uint64_t d) { return std::move(Spec().type("integer").dflt(static_cast<double>(d)).min(0)); }

void printCall(const char* name, const std::vector<std::pair<const char*, Spec>>& fields, bool last) {
  std::printf("    %s: {\n", quoted(name).c_str());
  for (std::size_t k = 0; k < fields.size(); ++k)
    std::printf("      %s: {%s}%s\n", quoted(fields[k].first).c_str(), fields[k].second.s.c_str(), k + 1 < fields.size() ? "," : "");
  std::printf("    }%s\n", last ? "" : ",");
}

void schema() {
  using namespace jointfit;
  const EstimateOptions e;
  const AnalysisRequest q;
  const PoseOptions pose;
  const SimulationOptions sim;
  const ReproductionOptions rep;
  std::printf("{\n  \"enums\": {\n");
  const auto lists = enumLists();
  for (std::size_t k = 0; k < lists.size(); ++k) {
    const auto& v = lists[k].second;
    std::string constants;
    for (const std::string& x : v) constants += (constants.empty() ? "" : ", ") + quoted(constantName(x).c_str()) + ": " + quoted(x.c_str());
    std::printf("    %s: {\"values\": %s, \"constants\": {%s}}%s\n", quoted(lists[k].first).c_str(), quotedList(v).c_str(),
                constants.c_str(), k + 1 < lists.size() ? "," : "");
  }
  std::printf("  },\n  \"calls\": {\n");
  // EstimateOptions: analyse's request.options, and every option of the grid's reproduce.
  const std::vector<std::pair<const char*, Spec>> estimate = {
      {"minPairAngleDeg", real(e.minPairAngleDeg).unit("deg")},
      {"maxPairs", integer(e.maxPairs).unit("pairs")},
      {"pairSeed", seed(e.pairSeed)},
      {"maxIterations", integer(e.maxIterations)},
      {"stackedSvd", boolean(e.stackedSvd)},
      {"warnRomDeg", real(e.warnRomDeg).unit("deg")},
      {"bootstrap", integer(e.bootstrap).unit("resamples")},
      {"bootstrapSeed", seed(e.bootstrapSeed)},
      {"bootstrapMode", choice("bootstrapMode", bootstrapModeName(e.bootstrapMode))},
      {"bootstrapBlockLength", integer(e.bootstrapBlockLength).unit("frames")},
      {"accuracy", integer(e.accuracy).unit("trials")},
      {"accuracySeed", seed(e.accuracySeed)},
      {"artefactPrior", choice("artefactPrior", artefactPriorName(e.artefactPrior))},
      {"fitStart", choice("fitStart", fitStartName(e.fitStart))},
      {"schwartzOrigin", choice("schwartzOrigin", schwartzOriginName(e.schwartzOrigin))},
      {"keepNonRigid", boolean(pose.keepNonRigid)},
  };
  printCall("estimate", estimate, false);
  printCall("analyse", {
      {"reference", of("indices")},
      {"moving", of("indices")},
      {"methods", of("methods")},
      {"first", integer(q.first).min(-1).unit("frame")},
      {"last", integer(q.last).min(-1).unit("frame")},
      {"atFrame", integer(q.atFrame).min(-1).unit("frame")},
      {"dropNonRigid", boolean(q.dropNonRigid)},
      {"perFrame", boolean(false)},
      {"side", choice("side", nullptr)},
      {"joint", choice("joint", nullptr)},
      {"landmarks", of("indices")},
      {"fileName", of("string")},
      {"prior", choice("prior", q.prior.use ? kPriorNames[0] : kPriorNames[1])},
      {"priorTrial", of("file")},
  }, false);
  printCall("segments", {{"fileName", of("string")}, {"side", choice("side", nullptr)}, {"joint", choice("joint", nullptr)}}, false);
  printCall("simulate", {
      {"scenario", choice("scenario", scenarioName(sim.scenario))},
      {"noise", choice("noise", noiseName(sim.noise))},
      {"romDeg", real(sim.romDeg).min(kSimulatedRomDegMin).max(kSimulatedRomDegMax).unit("deg")},
      {"frames", integer(sim.frames).min(kSimulatedFramesMin).max(kSimulatedFramesMax).unit("frames")},
      {"noiseSdMm", real(sim.noiseSdMm).min(kSimulatedNoiseSdMmMin).max(kSimulatedNoiseSdMmMax).unit("mm")},
      {"angleLaw", choice("angleLaw", angleLawName(sim.angleLaw))},
      {"layout", choice("layout", layoutName(sim.layout))},
      {"globalTranslationMm", real(sim.globalTranslationMm).min(kGlobalMotionMin).unit("mm")},
      {"globalRotationDeg", real(sim.globalRotationDeg).min(kGlobalMotionMin).unit("deg")},
      {"ball", boolean(sim.ball)},
      {"seed", seed(sim.seed)},
  }, false);
  std::vector<std::pair<const char*, Spec>> reproduce = {
      {"trials", integer(rep.trials).min(kReproductionTrialsMin).max(kReproductionTrialsMax).unit("trials")},
      {"seed", seed(rep.seed)},
      {"frames", integer(rep.frames).min(kSimulatedFramesMin).max(kSimulatedFramesMax).unit("frames")},
      {"noiseSdMm", real(rep.noiseSdMm).min(kSimulatedNoiseSdMmMin).max(kSimulatedNoiseSdMmMax).unit("mm")},
      {"angleLaw", choice("angleLaw", angleLawName(rep.angleLaw))},
      {"layout", choice("layout", layoutName(rep.layout))},
      {"globalTranslationMm", real(rep.globalTranslationMm).min(kGlobalMotionMin).unit("mm")},
      {"globalRotationDeg", real(rep.globalRotationDeg).min(kGlobalMotionMin).unit("deg")},
      {"planeOffsetMm", real(rep.planeOffsetMm).exclusiveMin(0).max(kPlaneOffsetMmMax).unit("mm")},
  };
  reproduce.insert(reproduce.end(), estimate.begin(), estimate.end());
  printCall("reproduce", reproduce, false);
  const FusionStudyOptions fs;
  printCall("fusionStudy", {
      {"joint", choice("joint", jointName(fs.joint))},
      {"romDeg", real(fs.romDeg).exclusiveMin(0).max(kFusionStudyMaxRomDeg).unit("deg")},
      {"trials", integer(fs.trials).min(1).max(kFusionStudyMaxTrials).unit("subjects")},
      {"frames", integer(fs.frames).min(kFusionStudyMinFrames).max(kFusionStudyMaxFrames).unit("frames")},
      {"artefactMm", real(fs.artefactMm).min(0).max(kFusionStudyMaxArtefactMm).unit("mm")},
      {"accuracyTrials", integer(fs.accuracyTrials).min(kFusionStudyMinAccuracyTrials).max(kFusionStudyMaxAccuracyTrials).unit("trials")},
      {"seed", seed(fs.seed)},
  }, false);
  printCall("scoreInDesign", {{"planeOffsetMm", real(rep.planeOffsetMm).exclusiveMin(0).max(kPlaneOffsetMmMax).unit("mm")}}, true);
  std::printf("  }\n}\n");
}

void optionsDts() {
  std::printf("// Written by wasm/tools/native_registry_json.cpp (scripts/build.sh): the option values the core\n"
              "// takes as strings, as TypeScript unions. web/src/wasm/jointfit.d.mts imports them.\n");
  for (const auto& [name, values] : enumLists()) {
    std::string u;
    for (const std::string& v : values) u += (u.empty() ? "" : " | ") + ("'" + v + "'");
    std::printf("export type %s = %s;\n", typeName(name).c_str(), u.c_str());
  }
}

void limits() { std::printf("{\"longTrialFrames\": %d}\n", jointfit::kLongTrialFrames); }

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && !std::strcmp(argv[1], "methods")) methods();
  else if (argc == 2 && !std::strcmp(argv[1], "error-codes")) errorCodes();
  else if (argc == 2 && !std::strcmp(argv[1], "limits")) limits();
  else if (argc == 2 && !std::strcmp(argv[1], "enums")) enums();
  else if (argc == 2 && !std::strcmp(argv[1], "schema")) schema();
  else if (argc == 2 && !std::strcmp(argv[1], "options")) optionsDts();
  else {
    std::fprintf(stderr, "usage: jointfit_native_registry_json methods|error-codes|limits|enums|schema|options\n");
    return 2;
  }
  return 0;
}
