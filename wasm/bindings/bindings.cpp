// The only file that knows about Emscripten: stateless calls from JavaScript into the core.
//
// Every call returns { ok: true, value } or { ok: false, error: { code, message } }; no C++
// exception reaches JavaScript. Marker data crosses as one Float64Array (frames x markers x 3,
// NaN = missing), copied in once; results are plain objects and typed arrays, copied out.
// web/src/wasm/jointfit.d.mts types every call.
#include <emscripten/bind.h>
#include <emscripten/val.h>

#include <malloc.h>

#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/analysis.h"
#include "analysis/fusion_study.h"
#include "analysis/prior.h"
#include "analysis/virtual_markers.h"
#include "estimators/block_bootstrap.h"
#include "estimators/method_registry.h"
#include "pose/rigid_fit.h"
#include "analysis/segments.h"
#include "readers/recording.h"
#include "simulation/axis_shift.h"
#include "simulation/limits.h"
#include "simulation/reproduction.h"
#include "simulation/virtual_joint.h"
#include "util/error_codes.h"

using emscripten::val;
using namespace jointfit;

namespace {

val okValue(val v) {
  val r = val::object();
  r.set("ok", true);
  r.set("value", v);
  return r;
}

val error(const std::string& code, const std::string& message) {
  val e = val::object();
  e.set("code", code);
  e.set("message", message);
  val r = val::object();
  r.set("ok", false);
  r.set("error", e);
  return r;
}

template <typename F>
val guarded(F&& f) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    return error("invalid-input", e.what());
  } catch (const std::bad_alloc&) {
    return error("out-of-memory", "the data does not fit in memory");
  } catch (const std::exception& e) {  // a bug, caught: the module is still usable ("internal" is for traps)
    return error("unexpected-error", std::string("unexpected error in the core: ") + e.what());
  } catch (...) {
    return error("unexpected-error", "unexpected error in the core");
  }
}

val f64(const double* p, std::size_t n) {
  val a = val::global("Float64Array").new_(n);
  if (n) a.call<void>("set", val(emscripten::typed_memory_view(n, p)));
  return a;
}
val vec3(const Eigen::Vector3d& v) { return f64(v.data(), 3); }
val i32(const std::vector<int>& v) {
  val a = val::global("Int32Array").new_(v.size());
  if (!v.empty()) a.call<void>("set", val(emscripten::typed_memory_view(v.size(), v.data())));
  return a;
}
val strings(const std::vector<std::string>& v) {
  val a = val::array();
  for (const auto& s : v) a.call<void>("push", s);
  return a;
}
val line(const Line& l) {
  val o = val::object();
  o.set("point", vec3(l.point));
  o.set("direction", vec3(l.direction));
  return o;
}

bool has(const val& o, const char* k) { return !o.isUndefined() && !o.isNull() && o.hasOwnProperty(k) && !o[k].isUndefined() && !o[k].isNull(); }
double num(const val& o, const char* k, double dflt) { return has(o, k) ? o[k].as<double>() : dflt; }
bool flag(const val& o, const char* k, bool dflt) { return has(o, k) ? o[k].as<bool>() : dflt; }

// Builds a Trial from the flat data; returns an error message when the shapes disagree.
std::string makeTrial(const val& xyz, int frames, int markers, const val& labels, Trial& t) {
  if (frames < 0 || markers < 0) return "frames and markers must be non-negative";
  t.frames = frames;
  t.markers = markers;
  t.xyz = emscripten::convertJSArrayToNumberVector<double>(xyz);
  if (t.xyz.size() != static_cast<std::size_t>(frames) * markers * 3)
    return "marker data has " + std::to_string(t.xyz.size()) + " values, expected frames x markers x 3 = " +
           std::to_string(static_cast<std::size_t>(frames) * markers * 3);
  if (!labels.isUndefined() && !labels.isNull()) t.labels = emscripten::vecFromJSArray<std::string>(labels);
  if (t.labels.size() != static_cast<std::size_t>(markers)) {
    t.labels.resize(markers);
    for (int m = 0; m < markers; ++m)
      if (t.labels[m].empty()) t.labels[m] = "M" + std::to_string(m + 1);
  }
  return "";
}

// view: xyz as a Float64Array on the module's memory over t.xyz (no copy; for a trial the module
// keeps, valid until it is released or the memory grows: web/src/lib/jointfit.js rebuilds it).
val trialObject(const Trial& t, bool view = false) {
  val o = val::object();
  o.set("frames", t.frames);
  o.set("markers", t.markers);
  o.set("labels", strings(t.labels));
  o.set("rateHz", t.rateHz);
  o.set("firstFrame", t.firstFrame);
  o.set("xyz", view ? val(emscripten::typed_memory_view(t.xyz.size(), t.xyz.data())) : f64(t.xyz.data(), t.xyz.size()));
  return o;
}

EstimateOptions estimateOptions(const val& o) {
  EstimateOptions e;
  if (o.isUndefined() || o.isNull()) return e;
  e.minPairAngleDeg = num(o, "minPairAngleDeg", e.minPairAngleDeg);
  e.maxPairs = static_cast<int>(num(o, "maxPairs", e.maxPairs));
  e.pairSeed = static_cast<std::uint64_t>(num(o, "pairSeed", static_cast<double>(e.pairSeed)));
  e.maxIterations = static_cast<int>(num(o, "maxIterations", e.maxIterations));
  e.stackedSvd = flag(o, "stackedSvd", e.stackedSvd);
  e.warnRomDeg = num(o, "warnRomDeg", e.warnRomDeg);
  e.bootstrap = static_cast<int>(num(o, "bootstrap", e.bootstrap));
  e.bootstrapSeed = static_cast<std::uint64_t>(num(o, "bootstrapSeed", static_cast<double>(e.bootstrapSeed)));
  if (has(o, "bootstrapMode") && !bootstrapModeFromName(o["bootstrapMode"].as<std::string>(), e.bootstrapMode))
    throw std::invalid_argument("bootstrapMode must be block or frames");
  e.bootstrapBlockLength = static_cast<int>(num(o, "bootstrapBlockLength", e.bootstrapBlockLength));
  e.accuracy = static_cast<int>(num(o, "accuracy", e.accuracy));
  e.accuracySeed = static_cast<std::uint64_t>(num(o, "accuracySeed", static_cast<double>(e.accuracySeed)));
  if (has(o, "artefactPrior") && !artefactPriorFromName(o["artefactPrior"].as<std::string>(), e.artefactPrior))
    throw std::invalid_argument("artefactPrior must be none, typical or high");
  if (has(o, "fitStart") && !fitStartFromName(o["fitStart"].as<std::string>(), e.fitStart))
    throw std::invalid_argument("fitStart must be best, algebraic or sara");
  if (has(o, "schwartzOrigin") && !schwartzOriginFromName(o["schwartzOrigin"].as<std::string>(), e.schwartzOrigin))
    throw std::invalid_argument("schwartzOrigin must be joint, midpoint, reference-centroid or moving-centroid");
  return e;
}

val posesObject(const SegmentPoses& p, bool perFrame) {
  val o = val::object();
  o.set("markers", i32(p.markers));
  o.set("shape", f64(p.shapeLocal.data(), static_cast<std::size_t>(p.shapeLocal.size())));
  o.set("framesWithPose", p.framesWithPose);
  o.set("framesTooFewMarkers", p.framesTooFewMarkers);
  o.set("framesCollinear", p.framesCollinear);
  o.set("framesNonRigid", p.framesNonRigid);
  o.set("framesExcluded", p.framesExcluded);
  o.set("rigidityThresholdMm", p.rigidityThresholdMm);
  o.set("noiseMm", p.noiseMm);
  o.set("offLineMm", p.offLineMm);
  o.set("lineRotationSdDeg", p.lineRotationSdDeg);
  std::vector<int> nonRigid;
  for (std::size_t f = 0; f < p.nonRigid.size(); ++f)
    if (p.nonRigid[f]) nonRigid.push_back(static_cast<int>(f));
  o.set("nonRigidFrames", i32(nonRigid));
  if (!perFrame) return o;
  // Per trial frame: 12 numbers, R row-major then t (NaN when the frame has no pose), the RMS
  // fit residual, and the frame's issue code (0 none, 1 too few markers, 2 collinear, 3 non-rigid, 4 excluded).
  const std::size_t F = p.R.size();
  std::vector<double> T(F * 12), res(F);
  std::vector<int> issue(F);
  for (std::size_t f = 0; f < F; ++f) {
    const bool okPose = p.issue[f] == FrameIssue::None;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) T[f * 12 + r * 3 + c] = okPose ? p.R[f](r, c) : NAN;
    for (int c = 0; c < 3; ++c) T[f * 12 + 9 + c] = okPose ? p.t[f][c] : NAN;
    res[f] = p.rmsResidualMm[f];
    issue[f] = static_cast<int>(p.issue[f]);
  }
  o.set("transforms", f64(T.data(), T.size()));
  o.set("rmsResidualMm", f64(res.data(), res.size()));
  o.set("issue", i32(issue));
  return o;
}

val resultObject(const MethodOutput& out, int atFrame) {
  const Result& r = out.result;
  val o = val::object();
  o.set("method", std::string(methodName(r.method)));
  o.set("kind", std::string(r.isAxis ? "axis" : "centre"));
  o.set("status", std::string(statusCode(r.status)));
  o.set("message", r.message);
  o.set("framesUsed", r.framesUsed);
  o.set("romDeg", r.romDeg);
  o.set("secondaryRomDeg", r.secondaryRomDeg);
  o.set("warnings", strings(r.warnings));
  o.set("plausibility", strings(r.plausibility));
  if (!r.quality.verdict.empty()) {
    val qv = val::object();
    qv.set("verdict", r.quality.verdict);
    qv.set("reasons", strings(r.quality.reasons));
    qv.set("advice", r.quality.advice);
    o.set("quality", qv);
  }
  if (r.jointReading.valid) {
    val j = val::object();
    j.set("kind", std::string(jointKindName(r.jointReading.kind)));
    j.set("ratio", r.jointReading.ratio);
    j.set("expectedHingeRatio", r.jointReading.expectedHingeRatio);
    j.set("hingeUpperRatio", r.jointReading.hingeUpperRatio);
    j.set("noiseDeg", r.jointReading.noiseDeg);
    j.set("words", r.jointReading.words);
    o.set("jointReading", j);
  }
  if (r.ok()) {
    if (r.isAxis) {
      val axis = val::object();
      val lab = line(out.labAxis);
      lab.set("frame", atFrame);
      axis.set("lab", lab);
      axis.set("reference", line(r.axisRef));
      axis.set("moving", line(r.axisMov));
      o.set("axis", axis);
    } else {
      val c = val::object();
      c.set("lab", vec3(out.labCentre));
      c.set("frame", atFrame);
      c.set("reference", vec3(r.centreRef));
      c.set("moving", vec3(r.centreMov));
      o.set("centre", c);
    }
    o.set("singularValues", f64(r.singularValues.data(), static_cast<std::size_t>(r.singularValues.size())));
    o.set("residualRmsMm", r.residualRmsMm);
    o.set("axisMismatchDeg", r.axisMismatchDeg);
    o.set("pairsUsed", r.pairsUsed);
    o.set("iterations", r.iterations);
    if (!r.fitStarts.empty()) {
      val starts = val::array();
      for (const FitStartRecord& f : r.fitStarts) {
        val x = val::object();
        x.set("from", f.from);
        x.set("cost", f.cost);
        x.set("iterations", f.iterations);
        x.set("converged", f.converged);
        x.set("kept", f.kept);
        starts.call<void>("push", x);
      }
      o.set("fitStarts", starts);
    }
    if (r.bootstrap.resamples > 0) {
      val b = val::object();
      b.set("resamples", r.bootstrap.resamples);
      b.set("failed", r.bootstrap.failed);
      b.set("coneHalfAngleDeg", r.bootstrap.coneHalfAngleDeg);
      b.set("pointSpreadMm", r.bootstrap.pointSpreadMm);
      b.set("mode", std::string(bootstrapModeName(r.bootstrap.mode)));
      b.set("blockLength", r.bootstrap.blockLength);
      o.set("bootstrap", b);
    }
    if (r.accuracy.trials > 0) {
      const AccuracySummary& s = r.accuracy;
      auto q = [](const ErrorQuantiles& e) { val v = val::object(); v.set("median", e.median); v.set("p95", e.p95); return v; };
      val a = val::object();
      a.set("trials", s.trials);
      a.set("failed", s.failed);
      if (r.isAxis) { a.set("eq3Mm", q(s.eq3Mm)); a.set("angleDeg", q(s.angleDeg)); }
      else a.set("centreMm", q(s.centreMm));
      // Its two parts: what the trial's measured noise gives, and the literature prior.
      a.set("artefactPrior", s.artefactPrior);
      if (r.isAxis) {
        a.set("observedEq3Mm", q(s.observedEq3Mm)); a.set("observedAngleDeg", q(s.observedAngleDeg));
        a.set("priorEq3Mm", q(s.priorEq3Mm)); a.set("priorAngleDeg", q(s.priorAngleDeg));
      } else {
        a.set("observedCentreMm", q(s.observedCentreMm)); a.set("priorCentreMm", q(s.priorCentreMm));
      }
      a.set("priorMm", f64(s.priorMm, 2));
      a.set("priorDeg", f64(s.priorDeg, 2));
      a.set("slidingMm", s.slidingMm);
      a.set("collectiveSplit", s.collectiveSplit);
      a.set("biasCorrectionMm", s.biasCorrectionMm);
      val n = val::object();
      n.set("independentSdMm", f64(s.independentSdMm, 2));
      n.set("independentPhi", f64(s.independentPhi, 2));
      n.set("collectiveSdMm", s.collectiveSdMm);
      n.set("collectivePhi", s.collectivePhi);
      if (r.isAxis) { n.set("rotationSdDeg", s.rotationSdDeg); n.set("rotationPhi", s.rotationPhi); }
      a.set("noise", n);
      o.set("accuracy", a);
    }
    if (r.fusion.applied) {
      // Method::Fused: its two parts, their weights and the agreement test (analysis/fusion.h).
      const FusionReport& u = r.fusion;
      auto q = [](const ErrorQuantiles& e) { val v = val::object(); v.set("median", e.median); v.set("p95", e.p95); return v; };
      val fu = val::object();
      fu.set("functionalMethod", std::string(methodName(u.functional)));
      fu.set("prior", u.prior);
      fu.set("priorSource", u.priorSource);
      if (r.isAxis) {
        fu.set("functional", line(u.functionalAxis));
        fu.set("anatomical", line(u.anatomicalAxis));
        fu.set("functionalAngleDeg", q(u.functionalAngleDeg));
        fu.set("anatomicalAngleDeg", q(u.anatomicalAngleDeg));
        fu.set("differenceDeg", u.differenceDeg);
      } else {
        fu.set("functional", vec3(u.functionalCentre));
        fu.set("anatomical", vec3(u.anatomicalCentre));
      }
      fu.set("functionalWeight", u.functionalWeight);
      fu.set("anatomicalWeight", u.anatomicalWeight);
      fu.set("functionalScale", u.functionalScale);
      fu.set("functionalErrorMm", q(u.functionalErrorMm));
      fu.set("anatomicalErrorMm", q(u.anatomicalErrorMm));
      fu.set("chiSquare", u.chiSquare);
      fu.set("chiSquare99", u.chiSquare99);
      fu.set("agree", u.agree);
      fu.set("differenceMm", u.differenceMm);
      o.set("fusion", fu);
    }
  }
  return o;
}

std::vector<int> indices(const val& v) { return emscripten::vecFromJSArray<int>(v); }

val markerMotions(const std::vector<NonRigidMarker>& v, const Trial& t) {
  val a = val::array();
  for (const NonRigidMarker& n : v) {
    const MarkerMotion& m = n.motion;
    val o = val::object();
    o.set("marker", m.marker);
    o.set("label", t.labels[static_cast<std::size_t>(m.marker)]);
    o.set("segment", std::string(n.moving ? "moving" : "reference"));
    o.set("rmsMm", m.rmsMm);
    o.set("expectedRmsMm", m.expectedRmsMm);
    o.set("motionMm", m.motionMm);
    o.set("angleR2", m.angleR2);
    o.set("frames", m.frames);
    o.set("distancesOnly", m.triangle);
    std::vector<std::string> rel;
    for (int r : m.relativeTo) rel.push_back(t.labels[static_cast<std::size_t>(r)]);
    o.set("relativeTo", strings(rel));
    a.call<void>("push", o);
  }
  return a;
}

// The bytes of a file on the JavaScript side, copied into the reader's window piece by piece:
// a Uint8Array (or array of byte values), or a source { size, read(offset, length) } that
// returns each piece as a Uint8Array, or null when it cannot (the library wraps a caller's source
// so that it never throws into the module). The command line reads files so, a few MB at a time.
// The page sends a chosen file's bytes whole: a worker reading the File itself through
// FileReaderSync, by 4 MB or 32 MB slices or in one read, took the 208 MB C3D from choice to
// decoded trial in 0.8-1.2 s, against 0.65 s for the page's FileReader and this copy.
class JsBytes : public ByteSource {
 public:
  explicit JsBytes(const val& bytes)
      : pull_(bytes["read"].typeOf().as<std::string>() == "function"),
        bytes_(pull_ || bytes.instanceof(val::global("Uint8Array")) ? bytes : val::global("Uint8Array").new_(bytes)),
        size_(pull_ ? static_cast<std::size_t>(bytes_["size"].as<double>()) : bytes_["length"].as<std::size_t>()) {}
  std::size_t size() const override { return size_; }
  void copy(std::size_t offset, std::size_t length, std::uint8_t* dst) const override {
    const val piece = pull_ ? bytes_.call<val>("read", static_cast<double>(offset), static_cast<double>(length))
                            : bytes_.call<val>("subarray", offset, offset + length);
    if (pull_ && (piece.isNull() || piece.isUndefined() || piece["length"].as<double>() != static_cast<double>(length))) {
      failedAt_ = static_cast<double>(offset);
      throw std::runtime_error("the source gave no bytes");  // ends the read; readPulled names it
    }
    val(emscripten::typed_memory_view(length, dst)).call<void>("set", piece);
  }
  /// The offset of a piece the source could not give, or -1.
  double failedAt() const { return failedAt_; }

 private:
  bool pull_;
  val bytes_;
  std::size_t size_;
  mutable double failedAt_ = -1;
};

// ---- bound calls ---------------------------------------------------------------------------

// The method registry (estimators/method_registry.h), field for field as
// web/src/generated/methods.json (wasm/tools/native_methods_json.cpp).
val methods() {
  val a = val::array();
  for (const MethodInfo& m : methodRegistry()) {
    val o = val::object();
    o.set("id", std::string(m.id));
    o.set("kind", std::string(m.family == MethodFamily::Fusion ? "fused" : m.axis ? "axis" : "centre"));
    o.set("family", std::string(methodFamilyName(m.family)));
    o.set("needsMarkers", m.needsMarkers);
    o.set("name", std::string(m.name));
    o.set("short", std::string(m.shortName));
    o.set("colour", std::string(m.colour));
    a.call<void>("push", o);
  }
  return a;
}

// The error codes (util/error_codes.h), field for field as web/src/generated/error-codes.json.
val errorCodes() {
  val a = val::array();
  for (const ErrorCodeInfo& c : kErrorCodes) {
    val o = val::object();
    o.set("code", std::string(c.code));
    o.set("source", std::string(errorSourceName(c.source)));
    o.set("meaning", std::string(c.meaning));
    a.call<void>("push", o);
  }
  return a;
}

// What readFile returns for a decoded recording (also openTrial, with the handle added).
val recordingValue(const Recording& rec, bool viewXyz = false) {
    val o = val::object();
    o.set("format", rec.format);
    o.set("trial", trialObject(rec.trial, viewXyz));
    o.set("gaps", i32(rec.missingPerMarker));  // missing samples per marker, counted by the reader
    o.set("sourceUnits", rec.sourceUnits);
    o.set("subjects", strings(rec.subjects));
    o.set("notes", strings(rec.notes));
    val events = val::array();
    for (const auto& e : rec.events) {
      val ev = val::object();
      ev.set("label", e.label);
      ev.set("context", e.context);
      ev.set("timeS", e.timeS);
      ev.set("frame", e.frame);
      events.call<void>("push", ev);
    }
    o.set("events", events);
    o.set("modelOutputs", strings(rec.modelOutputs.labels));
    o.set("modelOutputKinds", strings(rec.modelOutputKinds));
    o.set("analogChannels", rec.analogChannels);
    o.set("analogRateHz", rec.analogRateHz);
    return o;
}

// The reader pulls the file through 4 MB windows instead of a whole copy in the heap, and
// leaves out the per-sample residuals the page does not use.
ReadOutcome readPulled(const val& bytes, const std::string& fileName) {
  const JsBytes source(bytes);
  ReadOptions options;
  options.sampleExtras = false;
  ReadOutcome r = readAny(source, fileName, {}, options);
  if (source.failedAt() >= 0) {
    r = ReadOutcome{};
    r.ok = false;
    r.error.code = "io";
    r.error.message = "could not read " + (fileName.empty() ? std::string("the file") : fileName) + " at byte " +
                      std::to_string(static_cast<long long>(source.failedAt())) +
                      " (was it moved, changed or removed while it loaded?)";
  }
  return r;
}

val readFile(val bytes, std::string fileName) {
  return guarded([&] {
    const ReadOutcome r = readPulled(bytes, fileName);
    if (!r.ok) return error(r.error.code, r.error.message);
    return okValue(recordingValue(r.recording));
  });
}

// analysis/anatomy.h: what was applied, on every result (null where unknown or not applicable).
void anatomyFields(val& o, const AnatomyApplied& an, const Result& r) {
  const auto orNull = [](const std::string& s) { return s.empty() ? val::null() : val(s); };
  o.set("side", orNull(sideName(an.side)));
  o.set("sideSource", orNull(an.sideSource));
  o.set("joint", orNull(jointName(an.joint)));
  o.set("jointSource", orNull(an.jointSource));
  const bool axis = r.ok() && r.isAxis;
  o.set("directionConvention", axis ? orNull(an.directionConvention) : val::null());
  o.set("subjectRightFrom", axis ? orNull(an.subjectRightFrom) : val::null());
  o.set("directionNote", axis ? orNull(an.note) : val::null());
  o.set("centreLandmarks", axis ? i32(an.centreLandmarks) : i32(std::vector<int>()));
}

val analyseOn(const Trial& t, val request, val onProgress);

val analyseTrial(val xyz, int frames, int markers, val labels, val request) {
  return guarded([&] {
    Trial t;
    const std::string bad = makeTrial(xyz, frames, markers, labels, t);
    if (!bad.empty()) return error("invalid-input", bad);
    return analyseOn(t, request, val::undefined());
  });
}

// analyse() on a trial already in the module; onProgress (a function, or undefined) is called
// as onProgress(done, total, stage) before each method's step (AnalysisRequest::progress).
val analyseOn(const Trial& t, val request, val onProgress) {
    AnalysisRequest q;
    if (onProgress.typeOf().as<std::string>() == "function")
      q.progress = [&onProgress](int done, int total, const std::string& stage) { onProgress(done, total, stage); };
    q.reference = indices(request["reference"]);
    q.moving = indices(request["moving"]);
    q.first = static_cast<int>(num(request, "first", -1));
    q.last = static_cast<int>(num(request, "last", -1));
    q.atFrame = static_cast<int>(num(request, "atFrame", -1));
    q.estimate = estimateOptions(request["options"]);
    q.pose.keepNonRigid = has(request, "options") && flag(request["options"], "keepNonRigid", false);
    q.dropNonRigid = flag(request, "dropNonRigid", false);
    if (has(request, "side") && !sideFromName(request["side"].as<std::string>(), q.anatomy.side))
      return error("invalid-input", "side must be left or right");
    if (has(request, "joint") && !jointFromName(request["joint"].as<std::string>(), q.anatomy.joint))
      return error("invalid-input", "joint must be knee, hip, ankle, shoulder, elbow or wrist");
    if (has(request, "landmarks")) q.anatomy.landmarks = indices(request["landmarks"]);
    if (has(request, "fileName")) q.anatomy.fileName = request["fileName"].as<std::string>();
    // "prior": "none" turns the anatomical prior off (Method::Fused then fails with the reason).
    if (has(request, "prior")) {
      const std::string p = request["prior"].as<std::string>();
      if (p != kPriorNames[0] && p != kPriorNames[1]) return error("invalid-input", "prior must be anatomical or none");
      q.prior.use = p == kPriorNames[0];
    }
    // "priorTrial": { bytes, fileName } of a static trial whose landmarks give the prior
    // (analysis/fusion.h; the session's static trial), read here and kept for the analysis.
    Trial priorTrial;
    if (has(request, "priorTrial")) {
      const val pt = request["priorTrial"];
      const ReadOutcome r = readPulled(pt["bytes"], has(pt, "fileName") ? pt["fileName"].as<std::string>() : std::string());
      if (!r.ok) return error(r.error.code, "the static trial for the prior: " + r.error.message);
      priorTrial = r.recording.trial;
      q.prior.staticTrial = &priorTrial;
    }
    for (const std::string& name : emscripten::vecFromJSArray<std::string>(request["methods"])) {
      Method m;
      if (!methodFromName(name, m)) return error("invalid-input", "unknown method \"" + name + "\"");
      q.methods.push_back(m);
    }
    const Analysis a = analyse(t, q);
    if (a.status != Status::Ok) return error(statusCode(a.status), a.message);
    val o = val::object();
    val poses = val::object();
    const bool perFrame = flag(request, "perFrame", false);
    poses.set("reference", posesObject(a.reference, perFrame));
    poses.set("moving", posesObject(a.moving, perFrame));
    o.set("poses", poses);
    o.set("framesUsed", static_cast<int>(a.data.frames.size()));
    if (perFrame) o.set("frames", i32(a.data.frames));
    val motion = val::object();
    motion.set("romDeg", a.motion.primaryDeg);
    motion.set("secondaryRomDeg", a.motion.secondaryDeg);
    if (perFrame) motion.set("angleDeg", f64(a.motion.angleDeg.data(), a.motion.angleDeg.size()));
    o.set("motion", motion);
    o.set("atFrame", a.atFrame);
    o.set("jointReference", vec3(a.data.jointRef));
    o.set("jointMoving", vec3(a.data.jointMov));
    val results = val::array();
    for (const auto& out : a.outputs) {
      val r = resultObject(out, a.atFrame);
      anatomyFields(r, a.anatomy, out.result);
      results.call<void>("push", r);
    }
    o.set("results", results);
    o.set("nonRigidMarkers", markerMotions(a.nonRigidMarkers, t));
    o.set("droppedMarkers", markerMotions(a.droppedMarkers, t));
    o.set("segmentWarnings", strings(a.segmentWarnings));
    return okValue(o);
}

// The virtual joint's open choices, parsed strictly (an unknown name is invalid input).
void simulationChoices(const val& o, AngleLaw& angleLaw, Layout& layout) {
  if (has(o, "angleLaw") && !angleLawFromName(o["angleLaw"].as<std::string>(), angleLaw))
    throw std::invalid_argument("angleLaw must be symmetric or one-sided");
  if (has(o, "layout") && !layoutFromName(o["layout"].as<std::string>(), layout))
    throw std::invalid_argument("layout must be opposite or angled");
}

SimulationOptions simulationOptions(const val& o) {
  SimulationOptions s;
  if (o.isUndefined() || o.isNull()) return s;
  if (has(o, "scenario") && !scenarioFromName(o["scenario"].as<std::string>(), s.scenario))
    throw std::invalid_argument("scenario must be A or B");
  if (has(o, "noise") && !noiseFromName(o["noise"].as<std::string>(), s.noise))
    throw std::invalid_argument("noise must be independent, collective or combined");
  s.romDeg = num(o, "romDeg", s.romDeg);
  s.frames = static_cast<int>(num(o, "frames", s.frames));
  s.noiseSdMm = num(o, "noiseSdMm", s.noiseSdMm);
  simulationChoices(o, s.angleLaw, s.layout);
  s.globalTranslationMm = num(o, "globalTranslationMm", s.globalTranslationMm);
  s.globalRotationDeg = num(o, "globalRotationDeg", s.globalRotationDeg);
  s.ball = flag(o, "ball", false);
  s.seed = static_cast<std::uint64_t>(num(o, "seed", static_cast<double>(s.seed)));
  return s;
}

std::string simulatedFramesRange() {
  return "frames must be between " + std::to_string(kSimulatedFramesMin) + " and " + std::to_string(kSimulatedFramesMax);
}

std::string checkSimulation(const SimulationOptions& s) {
  // The ranges of simulation/limits.h (web/src/generated/schema.json carries them to JavaScript).
  if (!(s.frames >= kSimulatedFramesMin && s.frames <= kSimulatedFramesMax)) return simulatedFramesRange();
  if (!(s.romDeg >= kSimulatedRomDegMin && s.romDeg <= kSimulatedRomDegMax))
    return "romDeg must be between " + std::to_string(static_cast<int>(kSimulatedRomDegMin)) + " and " + std::to_string(static_cast<int>(kSimulatedRomDegMax));
  if (!(s.noiseSdMm >= kSimulatedNoiseSdMmMin && s.noiseSdMm <= kSimulatedNoiseSdMmMax))
    return "noiseSdMm must be between " + std::to_string(static_cast<int>(kSimulatedNoiseSdMmMin)) + " and " + std::to_string(static_cast<int>(kSimulatedNoiseSdMmMax));
  if (!(s.globalTranslationMm >= kGlobalMotionMin) || !(s.globalRotationDeg >= kGlobalMotionMin)) return "global motion must be non-negative";
  return "";
}

val simulate(val options) {
  return guarded([&] {
    const SimulationOptions s = simulationOptions(options);
    const std::string bad = checkSimulation(s);
    if (!bad.empty()) return error("invalid-input", bad);
    const SimulatedTrial sim = simulateHinge(s);
    val o = val::object();
    o.set("trial", trialObject(sim.trial));
    o.set("reference", i32(sim.reference));
    o.set("moving", i32(sim.moving));
    o.set("referenceDesign", f64(sim.referenceDesign.data(), 12));
    o.set("axisDesign", line(sim.axisDesign));
    o.set("angleDeg", f64(sim.angleDeg.data(), sim.angleDeg.size()));
    o.set("towardMoving", vec3(towardMovingCluster(s.layout, s.angleLaw, s.romDeg)));  // the bias study's direction
    return okValue(o);
  });
}

// Teaching mode's study of the fusion at one RoM (analysis/fusion_study.h): each part's error
// quartiles over the simulated subjects, the fused p95's coverage, and every subject's errors.
val fusionStudyAt(val options) {
  return guarded([&] {
    FusionStudyOptions o;
    if (!options.isUndefined() && !options.isNull()) {
      if (has(options, "joint") && !jointFromName(options["joint"].as<std::string>(), o.joint))
        return error("invalid-input", "joint must be knee or hip");
      o.romDeg = num(options, "romDeg", o.romDeg);
      o.trials = static_cast<int>(num(options, "trials", o.trials));
      o.frames = static_cast<int>(num(options, "frames", o.frames));
      o.artefactMm = num(options, "artefactMm", o.artefactMm);
      o.accuracyTrials = static_cast<int>(num(options, "accuracyTrials", o.accuracyTrials));
      o.seed = static_cast<std::uint64_t>(num(options, "seed", static_cast<double>(o.seed)));
    }
    if (o.joint != JointName::Knee && o.joint != JointName::Hip) return error("invalid-input", "joint must be knee or hip");
    if (!(o.romDeg > 0 && o.romDeg <= kFusionStudyMaxRomDeg)) return error("invalid-input", "romDeg must be above 0 and at most 120");
    if (!(o.trials >= 1 && o.trials <= kFusionStudyMaxTrials)) return error("invalid-input", "trials must be 1 to 200");
    if (!(o.frames >= kFusionStudyMinFrames && o.frames <= kFusionStudyMaxFrames)) return error("invalid-input", "frames must be 50 to 5000");
    if (!(o.artefactMm >= 0 && o.artefactMm <= kFusionStudyMaxArtefactMm)) return error("invalid-input", "artefactMm must be 0 to 30");
    if (!(o.accuracyTrials >= kFusionStudyMinAccuracyTrials && o.accuracyTrials <= kFusionStudyMaxAccuracyTrials))
      return error("invalid-input", "accuracyTrials must be 2 to 1000");
    const FusionStudySummary s = fusionStudy(o);
    auto quartiles = [](const FusionStudyQuartiles& q) {
      val v = val::object();
      v.set("p25", q.p25);
      v.set("median", q.median);
      v.set("p75", q.p75);
      return v;
    };
    val scores = val::array();
    for (const FusionStudyScore& e : s.scores) {
      val v = val::object();
      v.set("functionalMm", e.functionalMm);
      v.set("anatomicalMm", e.anatomicalMm);
      v.set("fusedMm", e.fusedMm);
      v.set("fusedP95Mm", e.fusedP95Mm);
      v.set("anatomicalWeight", e.anatomicalWeight);
      v.set("agree", e.agree);
      v.set("message", e.message);
      scores.call<void>("push", v);
    }
    val out = val::object();
    out.set("joint", std::string(jointName(o.joint)));
    out.set("romDeg", s.romDeg);
    out.set("trials", s.trials);
    out.set("failures", s.failures);
    out.set("functionalMm", quartiles(s.functionalMm));
    out.set("anatomicalMm", quartiles(s.anatomicalMm));
    out.set("fusedMm", quartiles(s.fusedMm));
    out.set("coverage", s.coverage);
    out.set("anatomicalWeight", s.anatomicalWeight);
    out.set("disagreements", s.disagreements);
    out.set("scores", scores);
    return okValue(out);
  });
}

// The RoMs teaching mode sweeps for a joint ("knee" or "hip").
val fusionStudyRomList(std::string joint) {
  return guarded([&] {
    JointName j = JointName::Unknown;
    if (!jointFromName(joint, j) || (j != JointName::Knee && j != JointName::Hip)) return error("invalid-input", "joint must be knee or hip");
    const std::vector<double>& r = fusionStudyRoms(j);
    return okValue(f64(r.data(), r.size()));
  });
}

ReproductionOptions reproductionOptions(const val& o) {
  ReproductionOptions r;
  if (o.isUndefined() || o.isNull()) return r;
  r.trials = static_cast<int>(num(o, "trials", r.trials));
  r.seed = static_cast<std::uint64_t>(num(o, "seed", static_cast<double>(r.seed)));
  r.frames = static_cast<int>(num(o, "frames", r.frames));
  r.noiseSdMm = num(o, "noiseSdMm", r.noiseSdMm);
  simulationChoices(o, r.angleLaw, r.layout);
  r.globalTranslationMm = num(o, "globalTranslationMm", r.globalTranslationMm);
  r.globalRotationDeg = num(o, "globalRotationDeg", r.globalRotationDeg);
  r.planeOffsetMm = num(o, "planeOffsetMm", r.planeOffsetMm);
  r.estimate = estimateOptions(o);
  return r;
}

// One virtual-joint trial scored as the grid scores it (simulation/reproduction.h,
// scoreInDesign). Teaching mode's live trial uses it.
val scoreInDesignBound(val shapeLocal, val referenceDesign, val axes, double planeOffsetMm) {
  return guarded([&] {
    const std::vector<double> a = emscripten::convertJSArrayToNumberVector<double>(shapeLocal);
    const std::vector<double> b = emscripten::convertJSArrayToNumberVector<double>(referenceDesign);
    if (a.size() != b.size() || a.size() < 9 || a.size() % 3 != 0)
      return error("invalid-input", "the shape and the design markers need the same number (>= 3) of points");
    if (!(planeOffsetMm > 0 && planeOffsetMm <= kPlaneOffsetMmMax))
      return error("invalid-input", "planeOffsetMm must be in (0, " + std::to_string(static_cast<int>(kPlaneOffsetMmMax)) + "]");
    const Eigen::Map<const Eigen::Matrix3Xd> local(a.data(), 3, static_cast<Eigen::Index>(a.size() / 3));
    const Eigen::Map<const Eigen::Matrix3Xd> design(b.data(), 3, static_cast<Eigen::Index>(b.size() / 3));
    const int n = axes["length"].as<int>();
    std::vector<Line> lines;
    for (int i = 0; i < n; i++) {
      const std::vector<double> p = emscripten::convertJSArrayToNumberVector<double>(axes[i]["point"]);
      const std::vector<double> d = emscripten::convertJSArrayToNumberVector<double>(axes[i]["direction"]);
      if (p.size() != 3 || d.size() != 3) return error("invalid-input", "an axis needs a 3-vector point and direction");
      Line l;
      l.point = Eigen::Vector3d(p[0], p[1], p[2]);
      l.direction = Eigen::Vector3d(d[0], d[1], d[2]);
      lines.push_back(l);
    }
    const DesignScore score = jointfit::scoreInDesign(local, design, lines, planeOffsetMm);
    val mapped = val::array();
    for (const Line& l : score.axes) mapped.call<void>("push", line(l));
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Rr = score.R;
    val o = val::object();
    o.set("R", f64(Rr.data(), 9));
    o.set("t", vec3(score.t));
    o.set("axes", mapped);
    o.set("distances", f64(score.distancesMm.data(), score.distancesMm.size()));
    return okValue(o);
  });
}

val reproductionGridCells() {
  val a = val::array();
  for (const auto& c : reproductionGrid()) {
    val o = val::object();
    o.set("scenario", std::string(scenarioName(c.scenario)));
    o.set("noise", std::string(noiseName(c.noise)));
    o.set("romDeg", c.romDeg);
    a.call<void>("push", o);
  }
  val ms = val::array();
  for (Method m : axisMethods()) ms.call<void>("push", std::string(methodName(m)));
  val out = val::object();
  out.set("cells", a);
  out.set("methods", ms);
  return okValue(out);
}

val reproduceCell(val options, int cell, int begin, int end) {
  return guarded([&] {
    const ReproductionOptions r = reproductionOptions(options);
    if (cell < 0 || cell >= static_cast<int>(reproductionGrid().size())) return error("invalid-input", "no such grid cell");
    if (begin < 0 || end < begin || end > kGridTrialsMax) return error("invalid-input", "bad trial range");
    if (!(r.frames >= kSimulatedFramesMin && r.frames <= kSimulatedFramesMax)) return error("invalid-input", simulatedFramesRange());
    const std::vector<double> d = cellDistances(r, cell, begin, end);
    return okValue(f64(d.data(), d.size()));
  });
}

val summarise(int cell, val distances, int trials) {
  return guarded([&] {
    if (cell < 0 || cell >= static_cast<int>(reproductionGrid().size())) return error("invalid-input", "no such grid cell");
    const std::vector<double> d = emscripten::convertJSArrayToNumberVector<double>(distances);
    if (trials < 0 || d.size() != static_cast<std::size_t>(trials) * axisMethods().size())
      return error("invalid-input", "distances must hold trials x methods values");
    val rows = val::array();
    for (const auto& s : summariseCell(reproductionGrid()[static_cast<std::size_t>(cell)], d, trials)) {
      val o = val::object();
      o.set("scenario", std::string(scenarioName(s.cell.scenario)));
      o.set("noise", std::string(noiseName(s.cell.noise)));
      o.set("romDeg", s.cell.romDeg);
      o.set("method", std::string(methodName(s.method)));
      o.set("rmsCm", s.rmsCm);
      o.set("rmsAllCm", s.rmsAllCm);
      o.set("medianCm", s.medianCm);
      o.set("trials", s.trials);
      o.set("failures", s.failures);
      rows.call<void>("push", o);
    }
    return okValue(rows);
  });
}

val writeText(val xyz, int frames, int markers, val labels, double rateHz, int firstFrame, std::string format) {
  return guarded([&] {
    Trial t;
    const std::string bad = makeTrial(xyz, frames, markers, labels, t);
    if (!bad.empty()) return error("invalid-input", bad);
    t.rateHz = rateHz;
    t.firstFrame = firstFrame;
    if (format == "csv") return okValue(val(writeCsv(t)));
    if (format == "trc") return okValue(val(writeTrc(t)));
    return error("invalid-input", "format must be csv or trc");
  });
}

val segmentsOf(const Trial& t, val options);

val segments(val xyz, int frames, int markers, val labels, val options) {
  return guarded([&] {
    Trial t;
    const std::string bad = makeTrial(xyz, frames, markers, labels, t);
    if (!bad.empty()) return error("invalid-input", bad);
    return segmentsOf(t, options);
  });
}

// suggestSegments (analysis/segments.h) on a trial already in the module; options { fileName, side, joint }.
val segmentsOf(const Trial& t, val options) {
    SegmentOptions so;
    if (!options.isUndefined() && !options.isNull()) {
      if (has(options, "fileName")) so.fileName = options["fileName"].as<std::string>();
      if (has(options, "side") && !sideFromName(options["side"].as<std::string>(), so.side))
        return error("invalid-input", "side must be left or right");
      if (has(options, "joint") && !jointFromName(options["joint"].as<std::string>(), so.joint))
        return error("invalid-input", "joint must be knee, hip, ankle, shoulder, elbow or wrist");
    }
    const SegmentSuggestion s = suggestSegments(t, so);
    val cs = val::array();
    for (const auto& c : s.clusters) {
      val co = val::object();
      co.set("markers", i32(c.markers));
      co.set("rigidityMm", c.rigidityMm);
      co.set("visibleFraction", c.visibleFraction);
      co.set("subject", c.subject);
      co.set("part", std::string(bodyPartName(c.part)));
      co.set("side", c.side == Side::Unknown ? val::null() : val(std::string(sideName(c.side))));
      co.set("labelled", c.labelled);
      cs.call<void>("push", co);
    }
    if (!s.ok) {  // an error, with the clusters that were found (the page offers them as segments)
      val e = error("no-suggestion", s.message);
      e["error"].set("clusters", cs);
      e["error"].set("stillMarkers", i32(s.stillMarkers));
      return e;
    }
    val o = val::object();
    o.set("message", s.message);
    o.set("clusters", cs);
    o.set("reference", s.reference);
    o.set("moving", s.moving);
    o.set("relativeRomDeg", s.relativeRomDeg);
    const auto orNull = [](const std::string& x) { return x.empty() ? val::null() : val(x); };
    o.set("side", orNull(sideName(s.side)));
    o.set("sideSource", orNull(s.sideSource));
    o.set("joint", orNull(jointName(s.joint)));
    o.set("jointSource", orNull(s.jointSource));
    o.set("defaultMethod", orNull(s.defaultMethod));
    o.set("functionalMethod", orNull(s.functionalMethod));
    o.set("landmarks", i32(s.landmarks));
    o.set("stillMarkers", i32(s.stillMarkers));
    o.set("anatomical", s.anatomical);
    o.set("jointLike", s.jointLike);
    o.set("thresholdMm", s.thresholdMm);
    o.set("jointResidualMm", s.jointResidualMm);
    o.set("explainedResidualMm", s.explainedResidualMm);
    o.set("warnings", strings(s.warnings));
    return okValue(o);
}

// joints: [{ kind: 'axis'|'centre', reference: { point, direction } | centre point, moving: same,
//   side, joint, labels, movingCopy, halfLengthMm, referencePoses: { transforms } | { labels, shape },
//   movingPoses: same }]; format c3d | trc | csv. See analysis/virtual_markers.h.
val writeVirtualMarkers(val bytes, std::string fileName, val joints, std::string format) {
  return guarded([&] {
    const std::vector<std::uint8_t> b = emscripten::convertJSArrayToNumberVector<std::uint8_t>(bytes);
    auto v3 = [](const val& o, const char* k) {
      if (!has(o, k)) throw std::invalid_argument(std::string("virtual markers: missing ") + k);
      const std::vector<double> v = emscripten::convertJSArrayToNumberVector<double>(o[k]);
      if (v.size() != 3) throw std::invalid_argument(std::string("virtual markers: ") + k + " must have 3 numbers");
      return Eigen::Vector3d(v[0], v[1], v[2]);
    };
    auto source = [](const val& o) {
      SegmentSource s;
      if (o.isUndefined() || o.isNull()) return s;
      if (has(o, "transforms")) s.transforms = emscripten::convertJSArrayToNumberVector<double>(o["transforms"]);
      if (has(o, "labels")) s.labels = emscripten::vecFromJSArray<std::string>(o["labels"]);
      if (has(o, "shape")) {
        const std::vector<double> sh = emscripten::convertJSArrayToNumberVector<double>(o["shape"]);
        if (sh.size() != 3 * s.labels.size()) throw std::invalid_argument("virtual markers: shape must hold 3 numbers per label");
        s.shape = Eigen::Map<const Eigen::Matrix3Xd>(sh.data(), 3, static_cast<Eigen::Index>(s.labels.size()));
      }
      return s;
    };
    std::vector<VirtualMarkerJoint> list;
    const int n = joints["length"].as<int>();
    for (int i = 0; i < n; ++i) {
      const val j = joints[i];
      VirtualMarkerJoint vj;
      JointGeometry& g = vj.geometry;
      g.isAxis = !has(j, "kind") || j["kind"].as<std::string>() != "centre";
      if (g.isAxis) {
        g.pointReference = v3(j["reference"], "point");
        g.directionReference = v3(j["reference"], "direction");
        if (has(j, "moving")) {
          g.pointMoving = v3(j["moving"], "point");
          g.directionMoving = v3(j["moving"], "direction");
        }
      } else {
        g.pointReference = v3(j, "reference");
        if (has(j, "moving")) g.pointMoving = v3(j, "moving");
      }
      if (has(j, "side")) g.side = j["side"].as<std::string>();
      if (has(j, "joint")) g.joint = j["joint"].as<std::string>();
      if (has(j, "labels")) vj.options.labels = emscripten::vecFromJSArray<std::string>(j["labels"]);
      vj.options.movingCopy = flag(j, "movingCopy", false);
      vj.options.halfLengthMm = num(j, "halfLengthMm", vj.options.halfLengthMm);
      vj.reference = source(j["referencePoses"]);
      if (has(j, "movingPoses")) vj.moving = source(j["movingPoses"]);
      list.push_back(std::move(vj));
    }
    const VirtualExport e = exportVirtualMarkers(b.data(), b.size(), fileName, list, format);
    if (!e.ok) return error(e.code, e.message);
    val o = val::object();
    val u8 = val::global("Uint8Array").new_(e.bytes.size());
    if (!e.bytes.empty()) u8.call<void>("set", val(emscripten::typed_memory_view(e.bytes.size(), e.bytes.data())));
    o.set("bytes", u8);
    o.set("labels", strings(e.labels));
    o.set("missingFrames", i32(e.missingFrames));
    o.set("frames", e.frames);
    return okValue(o);
  });
}

// ---- trials kept in the module: decoded once, referred to by a handle -------------------
// The worker keeps the file it decoded here for the session, so that estimates, segment
// suggestions and exports do not copy the trial in again. releaseTrial frees it.

std::map<int, std::unique_ptr<const Recording>>& keptTrials() {
  static std::map<int, std::unique_ptr<const Recording>> trials;
  return trials;
}

const Recording* keptTrial(int handle) {
  const auto it = keptTrials().find(handle);
  return it == keptTrials().end() ? nullptr : it->second.get();
}

val noTrial(int handle) {
  return error("no-trial", "trial handle " + std::to_string(handle) + " is not open (released, or the worker was restarted): load the file again");
}

// readFile's answer plus { handle }; the decoded recording stays in the module.
val openTrial(val bytes, std::string fileName) {
  return guarded([&] {
    std::unique_ptr<Recording> rec;
    {
      ReadOutcome r = readPulled(bytes, fileName);
      if (!r.ok) return error(r.error.code, r.error.message);
      rec = std::make_unique<Recording>(std::move(r.recording));
    }
    static int nextHandle = 1;
    const int handle = nextHandle++;
    val o = recordingValue(*rec, true);  // the marker data as a view of the kept trial
    o.set("handle", handle);
    keptTrials()[handle] = std::move(rec);
    return okValue(o);
  });
}

val releaseTrial(int handle) { return okValue(val(keptTrials().erase(handle) > 0)); }

val analyseKept(int handle, val request, val onProgress) {
  return guarded([&] {
    const Recording* rec = keptTrial(handle);
    if (!rec) return noTrial(handle);
    return analyseOn(rec->trial, request, onProgress);
  });
}

val suggestSegmentsKept(int handle, val options) {
  return guarded([&] {
    const Recording* rec = keptTrial(handle);
    if (!rec) return noTrial(handle);
    return segmentsOf(rec->trial, options);
  });
}

val writeTextKept(int handle, std::string format) {
  return guarded([&] {
    const Recording* rec = keptTrial(handle);
    if (!rec) return noTrial(handle);
    if (format == "csv") return okValue(val(writeCsv(rec->trial)));
    if (format == "trc") return okValue(val(writeTrc(rec->trial)));
    return error("invalid-input", "format must be csv or trc");
  });
}

// The core's thresholds the page applies too, as web/src/generated/limits.json.
val limits() {
  val o = val::object();
  o.set("longTrialFrames", kLongTrialFrames);
  return o;
}

// analysis/prior.h checkHipCentres on a file (a session's static trial with its virtual markers):
// { frames, right, left, predictedRight, predictedLeft (pelvis frame, mm), mirrorMm,
//   rightFromPredictionMm, leftFromPredictionMm }.
val hipCentreCheck(val bytes, std::string fileName, std::string rightLabel, std::string leftLabel) {
  return guarded([&] {
    const ReadOutcome r = readPulled(bytes, fileName);
    if (!r.ok) return error(r.error.code, r.error.message);
    const Trial& t = r.recording.trial;
    const HipCentreCheck c = checkHipCentres(t, t.find(rightLabel), t.find(leftLabel));
    if (!c.ok) return error("no-hip-check", c.message);
    const auto v3 = [](const Eigen::Vector3d& x) { return vec3(x); };
    val o = val::object();
    o.set("frames", c.frames);
    o.set("right", v3(c.right));
    o.set("left", v3(c.left));
    o.set("predictedRight", v3(c.predictedRight));
    o.set("predictedLeft", v3(c.predictedLeft));
    o.set("mirrorMm", c.mirrorMm);
    o.set("rightFromPredictionMm", c.rightFromPredictionMm);
    o.set("leftFromPredictionMm", c.leftFromPredictionMm);
    return okValue(o);
  });
}

// Bytes of the wasm heap in use by malloc (for the leak test and the memory benchmarks).
double memoryInUse() { return static_cast<double>(mallinfo().uordblks); }

// ---- the core's rules for the JavaScript side (no copy of them is kept there) ------------------

std::string jsType(const val& v) { return v.typeOf().as<std::string>(); }
bool isNumberValue(const val& v) { return jsType(v) == "number"; }
// A field of an options object that must be a string when given ("" when absent or null).
std::string optionalString(const val& o, const char* k, const std::string& what) {
  if (!has(o, k)) return "";
  if (!o[k].isString()) throw std::invalid_argument(what + ": " + k + " must be a string");
  return o[k].as<std::string>();
}

// analysis/anatomy.h sideFromFileName / jointFromFileName: { side, joint }, null where the name
// says none (a name naming two joints, "knee_and_hip", names none).
val identityFromFileName(val name) {
  return guarded([&] {
    if (!name.isString()) return error("invalid-input", "identityFromFileName needs the file name as a string");
    const std::string n = name.as<std::string>();
    const auto orNull = [](const char* x) { return *x ? val(std::string(x)) : val::null(); };
    val o = val::object();
    o.set("side", orNull(sideName(sideFromFileName(n))));
    o.set("joint", orNull(jointName(jointFromFileName(n))));
    return okValue(o);
  });
}

// analysis/segments.h functionalMethodFor: the method when none is asked for, from the joint
// (null: none named) and the hinge-or-ball reading's kind (null: no reading).
// { joint, jointKind } -> { method, reason }.
val defaultMethodBound(val query) {
  return guarded([&] {
    if (query.isUndefined() || query.isNull() || jsType(query) != "object")
      return error("invalid-input", "defaultMethod needs { joint, jointKind }");
    JointName joint = JointName::Unknown;
    const std::string j = optionalString(query, "joint", "defaultMethod");
    if (!j.empty() && !jointFromName(j, joint))
      return error("invalid-input", "joint must be knee, hip, ankle, shoulder, elbow or wrist");
    const std::string k = optionalString(query, "jointKind", "defaultMethod");
    bool readingValid = false;
    JointKind kind = JointKind::Unclear;
    if (!k.empty()) {
      for (JointKind x : {JointKind::Hinge, JointKind::Ball, JointKind::Unclear})
        if (k == jointKindName(x)) { kind = x; readingValid = true; }
      if (!readingValid) return error("invalid-input", "jointKind must be hinge, ball or unclear");
    }
    const MethodChoice c = functionalMethodFor(joint, readingValid, kind);
    val o = val::object();
    o.set("method", c.method);
    o.set("reason", c.reason);
    return okValue(o);
  });
}

// analysis/virtual_markers.h: the labels virtual markers get (defaultVirtualLabels, or the given
// ones, checked; with movingCopy the moving segment's copies after them).
// { kind: 'axis' | 'centre', side, joint, labels, movingCopy } -> [labels].
val virtualLabels(val query) {
  return guarded([&] {
    if (query.isUndefined() || query.isNull() || jsType(query) != "object")
      return error("invalid-input", "virtualLabels needs { kind, side, joint }");
    const std::string kind = optionalString(query, "kind", "virtualLabels");
    if (kind != "axis" && kind != "centre") return error("invalid-input", "kind must be axis or centre");
    JointGeometry g;
    g.isAxis = kind == "axis";
    g.side = optionalString(query, "side", "virtualLabels");
    g.joint = optionalString(query, "joint", "virtualLabels");
    Side side = Side::Unknown;
    JointName joint = JointName::Unknown;
    if (!g.side.empty() && !sideFromName(g.side, side)) return error("invalid-input", "side must be left or right");
    if (!g.joint.empty() && !jointFromName(g.joint, joint))
      return error("invalid-input", "joint must be knee, hip, ankle, shoulder, elbow or wrist");
    VirtualMarkerOptions o;
    if (has(query, "labels")) {
      const val l = query["labels"];
      if (!l.isArray()) return error("invalid-input", "labels must be an array of strings");
      const int n = l["length"].as<int>();
      for (int i = 0; i < n; ++i) {
        if (!l[i].isString()) return error("invalid-input", "labels must be an array of strings");
        o.labels.push_back(l[i].as<std::string>());
      }
    }
    if (has(query, "movingCopy")) {
      if (jsType(query["movingCopy"]) != "boolean") return error("invalid-input", "movingCopy must be true or false");
      o.movingCopy = query["movingCopy"].as<bool>();
    }
    std::string message;
    const std::vector<VirtualMarker> markers = virtualMarkers(g, o, message);
    if (!message.empty()) return error("invalid-input", message);
    std::vector<std::string> labels;
    for (const VirtualMarker& m : markers) labels.push_back(m.label);
    return okValue(strings(labels));
  });
}

// simulation/reproduction.h reproductionCsv: the grid's rows (summariseCell's, in any order) as
// the reproduce CSV, byte for byte what the native program writes.
val reproductionCsvBound(val rows) {
  return guarded([&] {
    if (!rows.isArray()) return error("invalid-input", "reproductionCsv needs an array of rows");
    std::vector<CellSummary> list;
    const int n = rows["length"].as<int>();
    for (int i = 0; i < n; ++i) {
      const val r = rows[i];
      const std::string at = "reproductionCsv: row " + std::to_string(i) + ": ";
      if (r.isUndefined() || r.isNull() || jsType(r) != "object") return error("invalid-input", at + "not an object");
      CellSummary s{};
      if (!r["scenario"].isString() || !scenarioFromName(r["scenario"].as<std::string>(), s.cell.scenario))
        return error("invalid-input", at + "scenario must be A or B");
      if (!r["noise"].isString() || !noiseFromName(r["noise"].as<std::string>(), s.cell.noise))
        return error("invalid-input", at + "noise must be independent, collective or combined");
      if (!r["method"].isString() || !methodFromName(r["method"].as<std::string>(), s.method))
        return error("invalid-input", at + "unknown method");
      for (const char* k : {"romDeg", "rmsCm", "rmsAllCm", "medianCm", "trials", "failures"})
        if (!isNumberValue(r[k])) return error("invalid-input", at + k + " must be a number");
      s.cell.romDeg = r["romDeg"].as<double>();
      s.rmsCm = r["rmsCm"].as<double>();
      s.rmsAllCm = r["rmsAllCm"].as<double>();
      s.medianCm = r["medianCm"].as<double>();
      const double trials = r["trials"].as<double>(), failures = r["failures"].as<double>();
      const double most = std::numeric_limits<int>::max();
      if (!(trials >= 0 && trials <= most && trials == static_cast<int>(trials)) ||
          !(failures >= 0 && failures <= trials && failures == static_cast<int>(failures)))
        return error("invalid-input", at + "trials and failures must be whole numbers, 0 <= failures <= trials");
      s.trials = static_cast<int>(trials);
      s.failures = static_cast<int>(failures);
      list.push_back(s);
    }
    return okValue(val(reproductionCsv(list)));
  });
}

}  // namespace

EMSCRIPTEN_BINDINGS(jointfit) {
  emscripten::function("methods", &methods);
  emscripten::function("errorCodes", &errorCodes);
  emscripten::function("limits", &limits);
  emscripten::function("readFile", &readFile);
  emscripten::function("analyse", &analyseTrial);
  emscripten::function("simulate", &simulate);
  emscripten::function("scoreInDesign", &scoreInDesignBound);
  emscripten::function("reproductionGrid", &reproductionGridCells);
  emscripten::function("reproduceCell", &reproduceCell);
  emscripten::function("summariseCell", &summarise);
  emscripten::function("writeText", &writeText);
  emscripten::function("suggestSegments", &segments);
  emscripten::function("memoryInUse", &memoryInUse);
  emscripten::function("writeVirtualMarkers", &writeVirtualMarkers);
  emscripten::function("openTrial", &openTrial);
  emscripten::function("releaseTrial", &releaseTrial);
  emscripten::function("analyseKept", &analyseKept);
  emscripten::function("suggestSegmentsKept", &suggestSegmentsKept);
  emscripten::function("writeTextKept", &writeTextKept);
  emscripten::function("checkHipCentres", &hipCentreCheck);
  emscripten::function("fusionStudy", &fusionStudyAt);
  emscripten::function("fusionStudyRoms", &fusionStudyRomList);
  emscripten::function("identityFromFileName", &identityFromFileName);
  emscripten::function("defaultMethod", &defaultMethodBound);
  emscripten::function("virtualLabels", &virtualLabels);
  emscripten::function("reproductionCsv", &reproductionCsvBound);
}
