// Teaching mode's study of the fusion (docs/fusion.md §"Teaching mode"): the functional estimate,
// the anatomical prediction and the fused answer, each scored against the known truth, on
// simulated joints over a range of motions, so that a class sees why a small RoM needs the
// anatomy and a large one does not.
//
// Two virtual joints, each built with the expected error's trial builder (analysis/accuracy.h,
// virtualTrial) and analysed exactly as a recorded trial is (analyse, Method::Fused):
//   knee  the paper's virtual hinge (Ehrig et al. 2007 §2.1; simulation/virtual_joint.h): the
//         thigh (reference) cluster centred 100 mm from the axis on +y, the shank's 150 mm on -y,
//         the design z axis the flexion axis. The thigh carries two palpated epicondyles: the
//         transepicondylar line turned from the flexion axis by N(0, 3 deg) per tangent direction,
//         each landmark off by N(0, 5.8 mm) per coordinate (the prior's own spreads,
//         analysis/fusion.h), width U(85, 105) mm. The shank flexes through [0, RoM], two cycles.
//   hip   a pelvis (RASI, LASI, RPSI, LPSI: the reference cluster) in its ISB frame, width
//         U(220, 270) mm and depth U(140, 175) mm; the true centre is Harrington et al. 2007's
//         regression plus an individual deviation with the prior's spread (8.9/6.1/5.5 mm). The
//         thigh cluster (four markers 160-330 mm below the centre) flexes +-RoM/2 about the pelvis
//         Z axis, abducts +-RoM/4 and rotates +-RoM/6, each at its own frequency.
// Artefact: the thigh's skin moves its whole cluster (and, at the knee, the epicondyles with it)
// as a slow AR(1) translation, artefactMm of 3-D RMS (phi 0.98 per frame at 100 Hz), on top of
// 0.5 mm independent noise on every marker. The pelvis and shank have the independent noise only.
// Subject k (its landmark errors, deviation, cluster shapes and noise) is the same at every RoM:
// the curves differ by the motion alone.
// Scored in the reference segment's design frame (the analysis' reference shape mapped onto the
// noise-free design markers): axes by Eq. 3 (planes +-10 mm about the joint centre), centres by
// distance. The fused result's p95 "covers" a trial when its true error is within it.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "analysis/analysis.h"

namespace jointfit {

struct FusionStudyOptions {
  JointName joint = JointName::Knee;  ///< Knee (the virtual hinge) or Hip (the virtual hip)
  double romDeg = 20;                 ///< knee: flexion range [0, RoM]; hip: flexion +-RoM/2
  int trials = 10;                    ///< subjects
  int frames = 300;
  double artefactMm = 6;              ///< thigh skin artefact, 3-D RMS
  int accuracyTrials = 40;            ///< the functional part's simulated trials
  std::uint64_t seed = 1;
};

/// Limits the binding and the CLI check (a study of more is a batch job, not a lesson).
constexpr int kFusionStudyMaxTrials = 200;
constexpr int kFusionStudyMinFrames = 50, kFusionStudyMaxFrames = 5000;
constexpr double kFusionStudyMaxArtefactMm = 30, kFusionStudyMaxRomDeg = 120;
constexpr int kFusionStudyMinAccuracyTrials = 2, kFusionStudyMaxAccuracyTrials = 1000;

/// One simulated subject and its truth, in the reference segment's design frame.
struct FusionStudyTrial {
  Trial trial;
  std::vector<int> reference, moving;
  Eigen::Matrix3Xd referenceDesign;  ///< the reference cluster's markers, noise-free (design frame)
  Line axis;                         ///< knee: the true flexion axis (design z through the origin)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< hip: the true centre; knee: the joint centre
};
/// Subject k (0-based) of the study.
FusionStudyTrial fusionStudyTrial(const FusionStudyOptions& o, int k);

/// The three errors of one subject (mm: Eq. 3 or the centre distance), NaN where a part failed.
struct FusionStudyScore {
  double functionalMm = 0, anatomicalMm = 0, fusedMm = 0;
  double fusedP95Mm = 0;        ///< what the fused result reports as its 95th percentile
  double anatomicalWeight = 0;  ///< the prior's share of the fused answer
  bool agree = true;            ///< the agreement test passed
  std::string message;          ///< why the fused answer failed (empty: it did not)
};
FusionStudyScore scoreFusionStudyTrial(const FusionStudyTrial& t, const FusionStudyOptions& o);

struct FusionStudyQuartiles {
  double p25 = 0, median = 0, p75 = 0;
};
struct FusionStudySummary {
  double romDeg = 0;
  int trials = 0, failures = 0;  ///< failures: subjects whose fused answer failed (left out below)
  FusionStudyQuartiles functionalMm, anatomicalMm, fusedMm;
  double coverage = 0;            ///< share of subjects whose fused p95 covers the true error
  double anatomicalWeight = 0;    ///< its median
  int disagreements = 0;          ///< subjects warned that the two parts disagree
  std::vector<FusionStudyScore> scores;  ///< per subject, in order
};
/// The study at o.romDeg: subjects 0 .. o.trials - 1. onTrial(k, K), when given, is called
/// before each subject.
FusionStudySummary fusionStudy(const FusionStudyOptions& o, const std::function<void(int, int)>& onTrial = {});

/// The RoMs the page and `jointfit_reproduce --fusion` sweep by default.
const std::vector<double>& fusionStudyRoms(JointName joint);

}  // namespace jointfit
