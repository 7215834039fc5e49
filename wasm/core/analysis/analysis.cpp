#include "analysis/analysis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include "analysis/accuracy.h"
#include "analysis/plausibility.h"
#include "estimators/joint_reading.h"
#include "util/format.h"

namespace jointfit {

namespace {

const char* verdictName(int r) { return r == 0 ? "good" : r == 1 ? "fair" : "poor"; }

}  // namespace

std::string readingContradiction(const Result& r, const AnatomyApplied& anatomy) {
  const JointReading& jr = r.jointReading;
  if (!r.ok() || !jr.valid) return {};
  const std::string who = anatomy.jointSource == "user" ? "the joint was named" : anatomy.jointSource == "labels" ? "the labels name"
                          : "the file name names";
  if (anatomy.joint == JointName::Hip && jr.kind == JointKind::Hinge)
    return who + " a hip, but the motion reads as a hinge (" + jr.words + "): " +
           (r.isAxis ? "an axis is not a hip's answer" : "the centre is poorly defined along the axis; move the hip in more than one plane");
  if (anatomy.joint == JointName::Knee && jr.kind == JointKind::Ball)
    return who + " a knee, but the motion reads as a ball joint: the segments may not be thigh and shank, or the knee was not "
                 "moved mainly in flexion";
  return {};
}

Quality resultQuality(const Result& r, const Analysis& a, const EstimateOptions& o) {
  Quality q;
  if (!r.ok()) {
    q.verdict = "poor";
    q.reasons.push_back("no result: " + r.message);
    q.advice = "check the segments and the frame range, or repeat the trial";
    return q;
  }
  int v = 0;  // 0 good, 1 fair, 2 poor
  auto cap = [&](int level, const std::string& why) { v = std::max(v, level); q.reasons.push_back(why); };
  // The expected error against the thresholds.
  const AccuracySummary& acc = r.accuracy;
  const bool computed = acc.trials > 0 && acc.failed < acc.trials;
  double errMm = 0, errDeg = 0;
  if (computed) {
    errMm = r.isAxis ? acc.eq3Mm.p95 : acc.centreMm.p95;
    errDeg = r.isAxis ? acc.angleDeg.p95 : 0.0;
    const int byError = (errMm <= kGoodErrorMm && errDeg <= kGoodErrorDeg) ? 0
                        : (errMm <= kFairErrorMm && errDeg <= kFairErrorDeg) ? 1 : 2;
    std::string e = "expected error " + formatNumber("%.0f", errMm) + " mm" + (r.isAxis ? ", " + formatNumber("%.1f", errDeg) + " deg" : "") +
                    " (p95; good up to " + formatNumber("%.0f", kGoodErrorMm) + " mm" +
                    (r.isAxis ? " and " + formatNumber("%.0f", kGoodErrorDeg) + " deg" : "") + ", fair up to " + formatNumber("%.0f", kFairErrorMm) +
                    " mm" + (r.isAxis ? " and " + formatNumber("%.0f", kFairErrorDeg) + " deg" : "") + ")";
    if (acc.artefactPrior != "none") {
      const double prior = r.isAxis ? acc.priorEq3Mm.p95 : acc.priorCentreMm.p95;
      e += "; from artefact the data cannot show (literature prior, " + acc.artefactPrior + "): " + formatNumber("%.1f", prior) + " mm";
    }
    cap(byError, e);
    if (acc.failed * 5 > acc.trials)
      cap(1, std::to_string(acc.failed) + " of " + std::to_string(acc.trials) + " simulated trials failed: the expected error is uncertain");
  } else {
    cap(1, "the expected error was not computed (accuracy = 0): the verdict rests on the checks below only, and is at best fair");
  }
  // Blocking findings.
  const double noise = std::max(a.reference.noiseMm, a.moving.noiseMm);
  const double residualLimit = std::max(kPoorResidualMm, kPoorResidualNoiseFactor * noise);
  const bool badResidual = std::isfinite(r.residualRmsMm) && r.residualRmsMm > residualLimit;
  if (badResidual)
    cap(2, "residual " + formatNumber("%.0f", r.residualRmsMm) + " mm RMS, far above what the markers' noise (" + formatNumber("%.1f", noise) +
               " mm) explains: the two segments do not keep a common " + (r.isAxis ? "axis" : "point"));
  if (r.romDeg < kPoorRomDeg)
    cap(2, "RoM " + formatNumber("%.1f", r.romDeg) + " deg: too little motion to locate the joint");
  for (const NonRigidMarker& n : a.nonRigidMarkers)
    cap(1, std::string("a marker of the ") + (n.moving ? "moving" : "reference") + " segment is not rigid with it (" +
               formatNumber("%.1f", n.motion.motionMm) + " mm RMS); its motion is in the expected error; drop it (--drop-non-rigid) if it slides");
  for (bool moving : a.collinearSegments)
    cap(1, std::string("the ") + (moving ? "moving" : "reference") + " segment is nearly collinear for its noise");
  const std::string contradiction = readingContradiction(r, a.anatomy);
  const bool contradicts = !contradiction.empty();
  if (contradicts) {
    const bool hip = a.anatomy.joint == JointName::Hip;
    cap(hip != r.isAxis ? 2 : 1, contradiction);
  }
  // The plausibility findings (analysis/plausibility.h): a residual far beyond the segments' own
  // marker motion or a centre or axis far from the anatomy is a wrong segment until shown not.
  for (const std::string& finding : r.plausibility) cap(2, finding);
  for (int s = 0; s < 2; ++s) {
    const SegmentPoses& p = s ? a.moving : a.reference;
    if (p.markers.size() == 3)
      q.reasons.push_back(std::string("the ") + (s ? "moving" : "reference") +
                          " segment has three markers: a sliding marker cannot be checked reliably");
  }
  q.verdict = verdictName(v);
  // What to do, in one line.
  if (v == 0) q.advice = "the estimate can be used";
  else if (badResidual || !r.plausibility.empty())
    q.advice = "the moving segment may not be one bone; check the segments or repeat the trial";
  else if (contradicts) q.advice = "check that the segments and the named joint agree, or repeat the trial with the joint's full motion";
  else if (r.romDeg < o.warnRomDeg) q.advice = "repeat the trial with a larger range of motion";
  else if (!a.nonRigidMarkers.empty()) q.advice = "re-estimate without the non-rigid markers, or repeat the trial";
  else if (!computed) q.advice = "compute the expected error to judge the estimate";
  else q.advice = "use with caution; a larger range of motion or a steadier cluster would help";
  return q;
}

namespace {

// Per-marker rigidity against the joint angle, and the segments' near-collinearity: a's
// rigidity assessments, its non-rigid markers, collinear segments and their warnings.
void checkSegments(const Trial& trial, const AnalysisRequest& q, int first, int last, Analysis& a) {
  std::vector<double> angle(static_cast<std::size_t>(trial.frames), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t k = 0; k < a.motion.angleDeg.size() && k < a.data.frames.size(); ++k)
    angle[static_cast<std::size_t>(a.data.frames[k])] = a.motion.angleDeg[k];
  MarkerRigidityOptions ro = q.rigidity;
  ro.pose = q.pose;
  a.referenceRigidity = assessMarkerRigidity(trial, q.reference, first, last, &angle, ro);
  a.movingRigidity = assessMarkerRigidity(trial, q.moving, first, last, &angle, ro);
  // A segment's skin deforms as a whole (a pelvis, a thigh): a marker whose distances to the
  // others vary no more than theirs do among themselves moves with the segment, even where the
  // per-marker test's noise (from a three-marker core) is too small for that deformation.
  for (ClusterRigidity* cr : {&a.referenceRigidity, &a.movingRigidity})
    keepMarkersThatDeformWithTheSegment(trial, first, last, *cr);
  for (int s = 0; s < 2; ++s) {
    const ClusterRigidity& cr = s ? a.movingRigidity : a.referenceRigidity;
    for (const MarkerMotion& m : cr.markers)
      if (!m.rigid) {
        a.nonRigidMarkers.push_back({s == 1, m});
        a.segmentWarnings.push_back(nonRigidWarning(trial, m));
      }
  }
  for (int s = 0; s < 2; ++s) {
    const SegmentPoses& p = s ? a.moving : a.reference;
    if (!(p.lineRotationSdDeg > q.pose.warnLineRotationSdDeg) || p.lineRotationRatio < q.pose.minLineRotationRatio) continue;
    // A segment with a non-rigid marker: its noise is that marker's motion, and the warning
    // above already says what to do.
    if (!(s ? a.movingRigidity : a.referenceRigidity).nonRigid.empty()) continue;
    a.collinearSegments.push_back(s == 1);
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "the %s segment is nearly collinear for its noise (markers %.1f mm RMS off their common line, "
                  "%.2f mm noise): its rotation about that line is uncertain by +-%.1f deg per frame, which tilts "
                  "the estimate; add a marker away from that line",
                  s ? "moving" : "reference", p.offLineMm, p.noiseMm, p.lineRotationSdDeg);
    a.segmentWarnings.push_back(buf);
  }
}

// q.dropNonRigid: the analysis again without a's non-rigid markers, in each segment that keeps
// at least 3 markers without them. True, with the analysis to give in `b` (or a's failure),
// when it was run; else false, and a's warnings say which segments could not drop theirs.
bool withoutNonRigid(const Trial& trial, const AnalysisRequest& q, Analysis& a, Analysis& b) {
  AnalysisRequest again = q;
  again.dropNonRigid = false;
  std::vector<NonRigidMarker> dropped;
  std::vector<std::string> kept;
  for (int s = 0; s < 2; ++s) {
    std::vector<int>& seg = s ? again.moving : again.reference;
    std::vector<int> reduced;
    for (int m : seg) {
      const bool bad = std::any_of(a.nonRigidMarkers.begin(), a.nonRigidMarkers.end(),
                                   [&](const NonRigidMarker& n) { return n.moving == (s == 1) && n.motion.marker == m; });
      if (!bad) reduced.push_back(m);
    }
    if (reduced.size() == seg.size()) continue;
    if (reduced.size() >= 3) {
      for (const NonRigidMarker& n : a.nonRigidMarkers) if (n.moving == (s == 1)) dropped.push_back(n);
      seg = reduced;
    } else {
      kept.push_back(std::string("not dropped: the ") + (s ? "moving" : "reference") + " segment would keep only " +
                     std::to_string(reduced.size()) + " of its " + std::to_string(seg.size()) +
                     " markers (a segment needs 3); add markers that are rigid with it");
    }
  }
  if (dropped.empty()) {
    a.segmentWarnings.insert(a.segmentWarnings.end(), kept.begin(), kept.end());
    return false;
  }
  b = analyse(trial, again);
  if (b.status != Status::Ok) {
    a.status = b.status;
    a.message = "after dropping the non-rigid markers: " + b.message;
    b = std::move(a);
    return true;
  }
  b.droppedMarkers = dropped;
  b.segmentWarnings.insert(b.segmentWarnings.end(), kept.begin(), kept.end());
  for (MethodOutput& o : b.outputs) o.result.warnings.insert(o.result.warnings.end(), kept.begin(), kept.end());
  return true;
}

// Where a method's output is reported: its progress steps (step, step + 1 for the expected
// error, of total), and the frame of the lab result (index i into the joint data, and the
// midpoint of the two segments' origins there, for the lab axis).
struct OutputContext {
  const Trial& trial;
  const AnalysisRequest& q;
  const Analysis& a;
  const JointMotion& described;
  int step, total;
  int i;
  Eigen::Vector3d midpoint;
};

// The result's lab axis or centre at the context's frame.
void labResultAt(const OutputContext& c, MethodOutput& out) {
  if (!out.result.ok()) return;
  if (out.result.isAxis) out.labAxis = labAxisAt(out.result, c.a.data, c.i, c.midpoint);
  else out.labCentre = labCentreAt(out.result, c.a.data, c.i);
}

// Method::Fused: the functional part (SARA for a knee, SCoRE for a hip) with its expected
// error, the anatomical prediction, and the two fused (analysis/fusion.h).
MethodOutput fusedOutput(const OutputContext& c) {
  const Trial& trial = c.trial;
  const AnalysisRequest& q = c.q;
  const Analysis& a = c.a;
  MethodOutput out;
  Side side = Side::Unknown;
  JointName joint = JointName::Unknown;
  jointAndSide(trial, q.reference, q.moving, q.anatomy, side, joint);
  Result& r = out.result;
  r.method = Method::Fused;
  if (!q.prior.use) {
    r.status = Status::InvalidInput;
    r.message = "the anatomical prior is off (--prior none)";
  } else if (joint == JointName::Unknown) {
    r.status = Status::InvalidInput;
    r.message = "the joint (hip or knee) is not known: give --joint, or label the segments";
  } else {
    const Method fm = joint == JointName::Hip ? Method::Score : Method::Sara;
    Result fn;
    bool have = false;
    for (const MethodOutput& o : a.outputs)
      if (o.result.method == fm && o.result.ok() && o.result.accuracy.covarianceTrials >= 2) { fn = o.result; have = true; break; }
    if (!have) {
      fn = estimate(fm, a.data, c.described, q.estimate);
      fn.warnings.insert(fn.warnings.begin(), a.segmentWarnings.begin(), a.segmentWarnings.end());
      if (fn.ok()) {
        EstimateOptions eo = q.estimate;
        if (eo.accuracy <= 0) eo.accuracy = kFusionAccuracyTrials;
        if (q.progress)
          q.progress(c.step, c.total, std::string("fused: expected error of ") + methodName(fm) + " (" +
                                          std::to_string(eo.accuracy) + " simulated trials)");
        fn.accuracy = simulatedAccuracy(trial, a.reference, a.moving, a.data, fm, fn, eo, q.pose);
      }
    }
    // The static trial's landmarks when one is given (a session), else this trial's own; a
    // static trial without them falls back to this trial's, and says so.
    if (joint == JointName::Hip) {
      CentrePrior hp = hipPrior(trial, a.reference, a.data, side, q.prior.staticTrial);
      if (!hp.ok && q.prior.staticTrial) {
        const std::string why = hp.message;
        hp = hipPrior(trial, a.reference, a.data, side, nullptr);
        if (hp.ok) fn.warnings.push_back("the static trial gave no hip prior (" + why + "): this trial's pelvis markers did");
      }
      r = fusedResult(fn, &hp, nullptr, a.data);
    } else {
      AxisPrior kp = kneePrior(trial, a.reference, a.data, side, q.prior.staticTrial);
      if (!kp.ok && q.prior.staticTrial) {
        const std::string why = kp.message;
        kp = kneePrior(trial, a.reference, a.data, side, nullptr);
        if (kp.ok) fn.warnings.push_back("the static trial gave no knee prior (" + why + "): this trial's epicondyles did");
      }
      r = fusedResult(fn, nullptr, &kp, a.data);
    }
  }
  labResultAt(c, out);
  return out;
}

// Method m's estimate, after the segments' warnings, with its expected error when asked for.
MethodOutput methodOutput(const OutputContext& c, Method m) {
  const AnalysisRequest& q = c.q;
  const Analysis& a = c.a;
  MethodOutput out;
  out.result = estimate(m, a.data, c.described, q.estimate);
  out.result.warnings.insert(out.result.warnings.begin(), a.segmentWarnings.begin(), a.segmentWarnings.end());
  if (q.estimate.accuracy > 0 && out.result.ok()) {
    if (q.progress)
      q.progress(c.step + 1, c.total, std::string(methodName(m)) + ": expected error (" +
                                          std::to_string(q.estimate.accuracy) + " simulated trials)");
    // On a long trial the simulated trials take minutes: their count is reported as they run
    // (the first, then about every 5 % of them), within the same progress step.
    std::function<void(int, int)> onTrial;
    if (q.progress && a.data.size() > kLongTrialFrames)
      onTrial = [&](int done, int total) {
        if (done == 0 || done % std::max(1, total / 20) != 0) return;
        q.progress(c.step + 1, c.total, std::string(methodName(m)) + ": expected error (" + std::to_string(done) + " of " +
                                            std::to_string(total) + " simulated trials)");
      };
    std::vector<SlidingMarker> sliding;
    for (const NonRigidMarker& nr : a.nonRigidMarkers) sliding.push_back({nr.motion.marker, nr.motion.motionMm});
    out.result.accuracy = simulatedAccuracy(c.trial, a.reference, a.moving, a.data, m, out.result, q.estimate, q.pose, onTrial, sliding);
  }
  labResultAt(c, out);
  return out;
}

}  // namespace

Analysis analyse(const Trial& trial, const AnalysisRequest& q) {
  Analysis a;
  auto fail = [&](Status s, std::string msg) {
    a.status = s;
    a.message = std::move(msg);
    return std::move(a);
  };
  if (trial.frames <= 0 || trial.markers <= 0) return fail(Status::InvalidInput, "the trial has no frames or no markers");
  if (q.anatomy.landmarks.size() > 2)
    return fail(Status::InvalidInput, "give one or two landmarks, got " + std::to_string(q.anatomy.landmarks.size()));
  for (int m : q.anatomy.landmarks)
    if (m < 0 || m >= trial.markers) return fail(Status::InvalidInput, "landmark index " + std::to_string(m) + " is not a marker");
  const int first = q.first < 0 ? 0 : q.first;
  const int last = q.last < 0 ? trial.frames - 1 : q.last;
  for (int r : q.reference)
    if (std::find(q.moving.begin(), q.moving.end(), r) != q.moving.end() && r >= 0 && r < trial.markers)
      return fail(Status::InvalidInput, "marker " + trial.labels[r] + " is in both segments");
  a.reference = estimatePoses(trial, q.reference, first, last, q.pose);
  if (a.reference.status != Status::Ok) return fail(a.reference.status, "reference segment: " + a.reference.message);
  a.moving = estimatePoses(trial, q.moving, first, last, q.pose);
  if (a.moving.status != Status::Ok) return fail(a.moving.status, "moving segment: " + a.moving.message);
  const bool withMarkers = std::any_of(q.methods.begin(), q.methods.end(), needsMarkers);
  a.data = makeJointData(trial, a.reference, a.moving, withMarkers);
  if (a.data.size() == 0)
    return fail(Status::TooFewFrames, "no frame has a pose of both segments (check gaps and the frame range)");
  std::vector<Eigen::Quaterniond> relative;  // each frame's Q_i, for the hinge-or-ball reading
  a.motion = motionRange(a.data, &relative);
  if (q.atFrame < 0) {
    a.atIndex = 0;
  } else {
    const auto it = std::lower_bound(a.data.frames.begin(), a.data.frames.end(), q.atFrame);
    if (it == a.data.frames.end() || *it != q.atFrame)
      return fail(Status::InvalidInput, "frame index " + std::to_string(q.atFrame) +
                                            " has no pose of both segments, so no lab result can be given there");
    a.atIndex = static_cast<int>(it - a.data.frames.begin());
  }
  checkSegments(trial, q, first, last, a);
  if (q.dropNonRigid && !a.nonRigidMarkers.empty()) {
    Analysis b;
    if (withoutNonRigid(trial, q, a, b)) return b;
  }
  a.atFrame = a.data.frames[a.atIndex];
  const int i = a.atIndex;
  const Eigen::Vector3d midpoint = 0.5 * (a.data.t[i] + a.data.d[i]);
  const int steps = q.estimate.accuracy > 0 ? 2 : 1, totalSteps = steps * static_cast<int>(q.methods.size());
  // The range of motion and the hinge-or-ball reading depend on the joint data only: once for all methods.
  JointMotion described;
  described.range = a.motion;
  // A joint named a hip gets no anatomical-hinge allowance (joint_reading.h).
  const JointName named = namedJoint(trial, q.reference, q.moving, q.anatomy);
  if (!q.methods.empty())
    described.reading = readJoint(a.data, allFrames(a.data), relative, 400, named == JointName::Hip ? 0.0 : kHingeAllowance);
  for (std::size_t k = 0; k < q.methods.size(); ++k) {
    const Method m = q.methods[k];
    const OutputContext c{trial, q, a, described, steps * static_cast<int>(k), totalSteps, i, midpoint};
    if (q.progress) q.progress(c.step, totalSteps, methodName(m));
    MethodOutput out = m == Method::Fused ? fusedOutput(c) : methodOutput(c, m);
    a.outputs.push_back(std::move(out));
  }
  a.anatomy = applyAnatomy(trial, q.reference, q.moving, q.anatomy, a);
  addPlausibilityFindings(trial, q, a);
  for (MethodOutput& o : a.outputs) {
    const std::string c = readingContradiction(o.result, a.anatomy);
    if (!c.empty()) o.result.warnings.push_back(c);
    o.result.quality = resultQuality(o.result, a, q.estimate);
  }
  return a;
}

}  // namespace jointfit
