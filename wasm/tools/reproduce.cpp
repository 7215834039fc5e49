// jointfit_reproduce: the paper's virtual-hinge-joint experiment (Ehrig et al. 2007, §2.3).
//   jointfit_reproduce --trials N --seed S --out results.csv [--threads T] [--angle-law symmetric|one-sided]
//                      [--layout opposite|angled] [--global-rotation DEG] [--global-translation MM]
//                      [--fit-start best|algebraic|sara] [--schwartz-origin joint|midpoint|reference-centroid|moving-centroid]
//                      [--planes-mm MM] [--bias]
//   jointfit_reproduce --fusion knee|hip [--trials N] [--seed S] [--artefact-mm MM] [--frames F]
// Writes the CSV and, beside it, the same data as figures 3 and 4 (results.svg). --bias prints,
// instead, the mean shift of the SARA axis toward each cluster per scenario-A/B cell
// (simulation/axis_shift.h), the errors-in-variables bias behind the layout's effect. --fusion
// prints teaching mode's study instead (analysis/fusion_study.h): the functional, anatomical and
// fused errors per RoM on the virtual hinge (knee) or the virtual hip.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "parallel_grid.h"
#include "analysis/fusion_study.h"
#include "simulation/axis_shift.h"
#include "simulation/limits.h"

using namespace jointfit;

static int usage(const char* msg) {
  std::fprintf(stderr,
               "%s\nusage: jointfit_reproduce --trials N --seed S --out results.csv [--threads T]\n"
               "       [--angle-law symmetric|one-sided] [--layout opposite|angled]\n"
               "       [--global-translation MM] [--global-rotation DEG] [--min-pair-angle DEG]\n"
               "       [--fit-start best|algebraic|sara] [--schwartz-origin joint|midpoint|reference-centroid|moving-centroid]\n"
               "       [--planes-mm MM (Eq. 3 planes, default 10)] [--bias]\n"
               "   or: jointfit_reproduce --fusion knee|hip [--trials N] [--seed S] [--artefact-mm MM] [--frames F]\n"
               "defaults: --angle-law symmetric --layout opposite --global-translation 100 --global-rotation 0\n"
               "          --min-pair-angle 2 --fit-start best --schwartz-origin joint --planes-mm 10\n",
               msg);
  return 2;
}

int main(int argc, char** argv) {
  ReproductionOptions o;
  std::string out = "results.csv";
  int threads = 0;
  bool bias = false;
  std::string fusion;
  bool trialsGiven = false;
  FusionStudyOptions study;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (a == "--trials" && (v = value())) { o.trials = std::atoi(v); trialsGiven = true; }
    else if (a == "--seed" && (v = value())) o.seed = std::strtoull(v, nullptr, 10);
    else if (a == "--out" && (v = value())) out = v;
    else if (a == "--threads" && (v = value())) threads = std::atoi(v);
    else if (a == "--angle-law" && (v = value())) {
      if (!angleLawFromName(v, o.angleLaw)) return usage("--angle-law must be symmetric or one-sided");
    } else if (a == "--layout" && (v = value())) {
      if (!layoutFromName(v, o.layout)) return usage("--layout must be opposite or angled");
    } else if (a == "--global-translation" && (v = value())) o.globalTranslationMm = std::atof(v);
    else if (a == "--global-rotation" && (v = value())) o.globalRotationDeg = std::atof(v);
    else if (a == "--planes-mm" && (v = value())) {
      char* end = nullptr;
      o.planeOffsetMm = std::strtod(v, &end);
      if (end == v || *end || !(o.planeOffsetMm > 0 && o.planeOffsetMm <= kPlaneOffsetMmMax)) return usage(("--planes-mm must be a number in (0, " + std::to_string(static_cast<int>(kPlaneOffsetMmMax)) + "]").c_str());
    } else if (a == "--bias") bias = true;
    else if (a == "--fusion" && (v = value())) {
      fusion = v;
      if (fusion != "knee" && fusion != "hip") return usage("--fusion must be knee or hip");
    } else if (a == "--artefact-mm" && (v = value())) study.artefactMm = std::atof(v);
    else if (a == "--frames" && (v = value())) study.frames = std::atoi(v);
    else if (a == "--min-pair-angle" && (v = value())) o.estimate.minPairAngleDeg = std::atof(v);
    else if (a == "--fit-start" && (v = value())) {
      if (!fitStartFromName(v, o.estimate.fitStart)) return usage("--fit-start must be best, algebraic or sara");
    } else if (a == "--schwartz-origin" && (v = value())) {
      if (!schwartzOriginFromName(v, o.estimate.schwartzOrigin))
        return usage("--schwartz-origin must be joint, midpoint, reference-centroid or moving-centroid");
    }
    else return usage(("unknown or incomplete option " + a).c_str());
  }
  if (o.trials < kReproductionTrialsMin || o.trials > kReproductionTrialsMax) return usage(("--trials must be between " + std::to_string(kReproductionTrialsMin) + " and " + std::to_string(kReproductionTrialsMax)).c_str());
  if (o.globalTranslationMm < 0 || o.globalRotationDeg < 0) return usage("global motion must be non-negative");
  if (!fusion.empty()) {
    study.joint = fusion == "hip" ? JointName::Hip : JointName::Knee;
    study.seed = o.seed;
    if (trialsGiven) study.trials = o.trials;
    if (study.trials > kFusionStudyMaxTrials) return usage("--trials must be at most 200 with --fusion");
    if (!(study.artefactMm >= 0 && study.artefactMm <= kFusionStudyMaxArtefactMm)) return usage("--artefact-mm must be 0 to 30");
    if (study.frames < kFusionStudyMinFrames || study.frames > kFusionStudyMaxFrames) return usage("--frames must be 50 to 5000");
    // One line per RoM: each part's error quartiles over the subjects, the fused p95's coverage.
    std::printf("joint,rom_deg,trials,failures,functional_median_mm,functional_p25_mm,functional_p75_mm,anatomical_median_mm,"
                "anatomical_p25_mm,anatomical_p75_mm,fused_median_mm,fused_p25_mm,fused_p75_mm,fused_p95_coverage,"
                "anatomical_weight,disagreements\n");
    for (double rom : fusionStudyRoms(study.joint)) {
      study.romDeg = rom;
      const FusionStudySummary s = fusionStudy(study);
      std::printf("%s,%g,%d,%d,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.3f,%.3f,%d\n", fusion.c_str(), rom, s.trials, s.failures,
                  s.functionalMm.median, s.functionalMm.p25, s.functionalMm.p75, s.anatomicalMm.median, s.anatomicalMm.p25,
                  s.anatomicalMm.p75, s.fusedMm.median, s.fusedMm.p25, s.fusedMm.p75, s.coverage, s.anatomicalWeight,
                  s.disagreements);
      std::fflush(stdout);
    }
    return 0;
  }
  if (bias) {
    // One line per cell: SARA's mean shift (mm, SD over trials) toward each cluster at the joint.
    std::printf("scenario,noise,rom_deg,layout,angle_law,method,trials,failures,toward_moving_mean_mm,toward_moving_sd_mm,"
                "toward_reference_mean_mm,toward_reference_sd_mm,rms_in_plane_mm\n");
    for (int c = 0; c < static_cast<int>(reproductionGrid().size()); ++c) {
      const GridCell& g = reproductionGrid()[static_cast<std::size_t>(c)];
      const AxisShiftSummary s = axisShift(o, c, Method::Sara, o.trials);
      std::printf("%s,%s,%g,%s,%s,sara,%d,%d,%.4g,%.4g,%.4g,%.4g,%.4g\n", scenarioName(g.scenario), noiseName(g.noise), g.romDeg,
                  layoutName(o.layout), angleLawName(o.angleLaw), s.trials, s.failures, s.meanTowardMovingMm, s.sdTowardMovingMm,
                  s.meanTowardReferenceMm, s.sdTowardReferenceMm, s.rmsInPlaneMm);
    }
    return 0;
  }
  const auto t0 = std::chrono::steady_clock::now();
  int lastPct = -1;
  const auto rows = reproduceParallel(o, threads, [&](int done, int total) {
    const int pct = 100 * done / total;
    if (pct != lastPct) { std::fprintf(stderr, "\rreproducing: %3d%%", pct); lastPct = pct; }
  });
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "\rreproduced %zu cells x %zu methods, %d trials each, in %.1f s\n", reproductionGrid().size(),
               axisMethods().size(), o.trials, secs);
  std::ofstream csv(out);
  if (!csv) { std::fprintf(stderr, "cannot write %s\n", out.c_str()); return 1; }
  csv << reproductionCsv(rows);
  std::string svg = out;
  const auto dot = svg.rfind('.');
  svg = (dot == std::string::npos ? svg : svg.substr(0, dot)) + ".svg";
  std::ofstream(svg) << reproductionSvg(rows, o);
  std::fprintf(stderr, "wrote %s and %s\n", out.c_str(), svg.c_str());
  return 0;
}
