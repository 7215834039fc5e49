// jointfit_bench: native benchmarks of the estimator core.
//   SARA end to end (both segments' poses + the solve) on 1k..1M frames of two 4-marker
//   clusters; the bootstrap; every method on 10k frames; the reproduction grid at N = 100;
//   the expected error (--accuracy 100) on tests/data/c3d/right_knee.c3d (run from the repository root).
// --analysis-only: the whole SARA analysis at 100 k frames alone, the fastest of five (one round
// of scripts/bench.sh's paired wasm/native measurement).
// Prints a table, or with --json one object per line:
//   {"bench":"sara","impl":"native","frames":N,"median_s":t,...}
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include <malloc.h>

#include "analysis/analysis.h"
#include "readers/recording.h"
#include "parallel_grid.h"
#include "pose/rigid_fit.h"
#include "simulation/virtual_joint.h"

using namespace jointfit;

namespace {
bool json = false;

double medianSeconds(int repeats, const std::function<void()>& f) {
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

// The fastest of `repeats` timed runs of f after one unmeasured (the paired rounds' statistic:
// the first run pays for the heap's growth and, in wasm, for V8's optimising tier).
double fastestSeconds(int repeats, const std::function<void()>& f) {
  double best = 1e300;
  for (int r = 0; r <= repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r > 0) best = std::min(best, s);
  }
  return best;
}

// Built with em++ (the jointfit_bench_wasm target, run by Node), the same rows are the core's
// own wasm: "wasm-core", beside the "wasm" rows of the JS library (tests/bench/wasm_bench.mjs).
#ifdef __EMSCRIPTEN__
constexpr const char* kImpl = "wasm-core";
#else
constexpr const char* kImpl = "native";
#endif

void report(const std::string& bench, const std::string& extraJson, const std::string& text, double s) {
  if (json) std::printf("{\"bench\":\"%s\",\"impl\":\"%s\"%s,\"median_s\":%.6g}\n", bench.c_str(), kImpl, extraJson.c_str(), s);
  else std::printf("%-34s %12.6f s   %s\n", text.c_str(), s, "");
  std::fflush(stdout);
}

SimulatedTrial hingeTrial(int frames) {
  SimulationOptions o;
  o.scenario = Scenario::B;
  o.noise = Noise::Combined;
  o.romDeg = 45;
  o.frames = frames;
  o.seed = 42;
  return simulateHinge(o);
}
// A lean reference for the SARA hot path (issue 14), numpy-free: QCP poses of the two clusters
// fitted to a fixed reference shape (the first frame's, centred), with no visibility tests, no
// residuals or rigidity statistics, no mean-shape passes and no copies, plus the update of
// SARA's 6x6 normal equations (sum R^T S, sum R^T b, sum S^T b with b = d - t). The core's
// end-to-end SARA is reported against it ("sara-lean").
double leanSara(const SimulatedTrial& sim) {
  const Trial& T = sim.trial;
  const std::vector<int>* segs[2] = {&sim.reference, &sim.moving};
  Eigen::Matrix3Xd shape[2];
  for (int s = 0; s < 2; ++s) {
    const int K = static_cast<int>(segs[s]->size());
    shape[s].resize(3, K);
    for (int k = 0; k < K; ++k) shape[s].col(k) = T.at(0, (*segs[s])[k]);
    shape[s] = shape[s].colwise() - shape[s].rowwise().mean();
  }
  Eigen::Matrix3d sumQ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g1 = Eigen::Vector3d::Zero(), g2 = Eigen::Vector3d::Zero();
  const std::size_t stride = static_cast<std::size_t>(T.markers) * 3;
  for (int f = 0; f < T.frames; ++f) {
    Eigen::Matrix3d R[2];
    Eigen::Vector3d t[2];
    for (int s = 0; s < 2; ++s) {
      const std::vector<int>& m = *segs[s];
      const int K = static_cast<int>(m.size());
      const double* row = T.xyz.data() + f * stride;
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int k = 0; k < K; ++k) c += Eigen::Vector3d(row[3 * m[k]], row[3 * m[k] + 1], row[3 * m[k] + 2]);
      c /= K;
      Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
      double G = 0;
      for (int k = 0; k < K; ++k) {
        const Eigen::Vector3d a = shape[s].col(k);
        const Eigen::Vector3d b = Eigen::Vector3d(row[3 * m[k]], row[3 * m[k] + 1], row[3 * m[k] + 2]) - c;
        H.noalias() += a * b.transpose();
        G += a.squaredNorm() + b.squaredNorm();
      }
      qcpRotation(H, 0.5 * G, R[s]);
      t[s] = c;  // the shape is centred
    }
    const Eigen::Vector3d b = t[1] - t[0];
    sumQ.noalias() += R[0].transpose() * R[1];
    g1.noalias() += R[0].transpose() * b;
    g2.noalias() -= R[1].transpose() * b;
  }
  return sumQ.sum() + g1.sum() + g2.sum();
}

void benchAccuracy() {
  // The expected error of SARA on right_knee.c3d (RTHI1-3 / RLEG1-3, 922 frames): the whole
// analyse() with 100 simulated trials, beside the same call without them.
{
  std::ifstream in("tests/data/c3d/right_knee.c3d", std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const ReadOutcome rd = readAny(bytes.data(), bytes.size(), "right_knee.c3d");
  if (!rd.ok) {
    std::fprintf(stderr, "accuracy bench skipped: tests/data/c3d/right_knee.c3d: %s\n", rd.error.message.c_str());
  } else {
    const Trial& trial = rd.recording.trial;
    AnalysisRequest q;
    for (const char* l : {"RTHI1", "RTHI2", "RTHI3"}) q.reference.push_back(trial.find(l));
    for (const char* l : {"RLEG1", "RLEG2", "RLEG3"}) q.moving.push_back(trial.find(l));
    q.methods = {Method::Sara};
    for (int trials : {0, 100}) {
      q.estimate.accuracy = trials;
      int frames = 0;
      const double s = medianSeconds(trials ? 3 : 11, [&] { frames = analyse(trial, q).data.size(); });
      char extra[128];
      std::snprintf(extra, sizeof extra, ",\"method\":\"sara\",\"frames\":%d,\"trials\":%d", frames, trials);
      report("accuracy", extra, "right_knee sara, expected error x" + std::to_string(trials), s);
    }
  }
}
}
}  // namespace

int main(int argc, char** argv) {
  bool quick = false, accuracyOnly = false, saraOnly = false, analysisOnly = false;
  const char* xyzPath = nullptr;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json")) json = true;
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    if (!std::strcmp(argv[i], "--accuracy-only")) accuracyOnly = true;
    if (!std::strcmp(argv[i], "--sara-only")) saraOnly = true;  // the SARA rows only (the wasm build runs these)
    if (!std::strcmp(argv[i], "--analysis-only")) analysisOnly = true;
    if (!std::strcmp(argv[i], "--write-xyz") && i + 1 < argc) xyzPath = argv[++i];
  }
  if (xyzPath) {
    // The 100 k-frame trial of the SARA rows, for the numpy reference (tests/bench/numpy_sara.py):
    // Trial::xyz as raw doubles, frames x markers x 3, and one JSON line with its shape and segments.
    const SimulatedTrial sim = hingeTrial(100000);
    std::FILE* f = std::fopen(xyzPath, "wb");
    const bool written = f && std::fwrite(sim.trial.xyz.data(), sizeof(double), sim.trial.xyz.size(), f) == sim.trial.xyz.size();
    if (f) std::fclose(f);
    if (!written) {
      std::fprintf(stderr, "cannot write %s\n", xyzPath);
      return 1;
    }
    auto list = [](const std::vector<int>& v) {
      std::string out;
      for (int i : v) out += (out.empty() ? "" : ",") + std::to_string(i);
      return out;
    };
    std::printf("{\"frames\":%d,\"markers\":%d,\"reference\":\"%s\",\"moving\":\"%s\"}\n", sim.trial.frames,
                sim.trial.markers, list(sim.reference).c_str(), list(sim.moving).c_str());
    return 0;
  }
  if (analysisOnly) {
    // One round of the paired wasm/native measurement (scripts/bench.sh runs this program and its
    // wasm build alternately, several times, and keeps each one's fastest): the whole SARA
    // analysis at 100 k frames, the fastest of five after one unmeasured, with the heap kept.
#ifdef __GLIBC__
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    mallopt(M_MMAP_MAX, 0);
#endif
    const SimulatedTrial sim = hingeTrial(100000);
    AnalysisRequest q;
    q.reference = sim.reference;
    q.moving = sim.moving;
    q.methods = {Method::Sara};
    const double best = fastestSeconds(5, [&] {
      const Analysis an = analyse(sim.trial, q);
      if (an.status != Status::Ok || an.outputs.empty() || !an.outputs[0].result.ok()) std::fprintf(stderr, "sara analysis failed\n");
    });
    report("sara-analysis-paired", ",\"frames\":100000,\"statistic\":\"fastest of 5\"", "sara analysis 100000 frames, fastest of 5", best);
    // Poses and solve alone (the "sara" row's work, and what the numpy reference does), the same way.
    double sink = 0;
    Eigen::Vector3d direction = Eigen::Vector3d::Zero();
    const double core = fastestSeconds(5, [&] {
      const SegmentPoses a = estimatePoses(sim.trial, sim.reference);
      const SegmentPoses b = estimatePoses(sim.trial, sim.moving);
      const JointData d = makeJointData(sim.trial, a, b, false);
      direction = sara(d, allFrames(d)).axisRef.direction;
    });
    const double lean = fastestSeconds(5, [&] { sink += leanSara(sim); });
    if (sink == 12345.678) std::printf(" ");
    report("sara-lean-paired", ",\"frames\":100000,\"statistic\":\"fastest of 5\"", "lean QCP+normal-equation loop 100000 frames, fastest of 5", lean);
    // (The direction in the reference frame, for the numpy reference's check that it found the same axis.)
    char extra[200];
    std::snprintf(extra, sizeof extra, ",\"frames\":100000,\"statistic\":\"fastest of 5\",\"direction\":[%.17g,%.17g,%.17g]",
                  direction.x(), direction.y(), direction.z());
    report("sara-core-paired", extra, "sara poses + solve 100000 frames, fastest of 5", core);
    return 0;
  }
  if (accuracyOnly) {  // just the expected-error figures (a quick check of that cost)
    benchAccuracy();
    return 0;
  }
  // SARA end to end, first "cold" (each run's arrays are fresh pages from the kernel, as in a
  // one-off run; page faults are expensive on these VMs), then with the heap kept ("sara": freed
  // memory is reused, as in a long-lived process and always in the wasm heap, which never
  // shrinks — the like-for-like basis of the wasm/native ratio).
  for (int frames : {100000, 1000000}) {
    if (quick && frames > 100000) break;
    const SimulatedTrial sim = hingeTrial(frames);
    const double s = medianSeconds(3, [&] {
      const SegmentPoses a = estimatePoses(sim.trial, sim.reference);
      const SegmentPoses b = estimatePoses(sim.trial, sim.moving);
      const JointData d = makeJointData(sim.trial, a, b, false);
      if (!sara(d, allFrames(d)).ok()) std::fprintf(stderr, "sara failed\n");
    });
    char extra[128];
    std::snprintf(extra, sizeof extra, ",\"frames\":%d,\"frames_per_s\":%.4g", frames, frames / s);
    report("sara-cold", extra, "sara end-to-end cold " + std::to_string(frames), s);
  }
#ifdef __GLIBC__  // (the wasm heap never shrinks: nothing to set there)
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_MMAP_MAX, 0);
#endif
  for (int frames : {1000, 10000, 100000, 1000000}) {
    if (quick && frames > 100000) break;
    const SimulatedTrial sim = hingeTrial(frames);
    const int repeats = frames >= 1000000 ? 3 : frames >= 100000 ? 5 : 21;
    Result r;
    const double s = medianSeconds(repeats, [&] {
      const SegmentPoses a = estimatePoses(sim.trial, sim.reference);
      const SegmentPoses b = estimatePoses(sim.trial, sim.moving);
      const JointData d = makeJointData(sim.trial, a, b, false);
      r = sara(d, allFrames(d));
    });
    if (!r.ok()) std::fprintf(stderr, "sara failed: %s\n", r.message.c_str());
    char extra[128], text[128];
    std::snprintf(extra, sizeof extra, ",\"frames\":%d,\"frames_per_s\":%.4g", frames, frames / s);
    std::snprintf(text, sizeof text, "sara end-to-end %7d frames", frames);
    report("sara", extra, std::string(text) + "  (" + std::to_string(static_cast<long long>(frames / s)) + " frames/s)", s);
  }
  // The lean reference loop beside the core's end to end, on the same 100k frames.
  {
    const SimulatedTrial sim = hingeTrial(100000);
    double sink = 0;
    const double lean = medianSeconds(5, [&] { sink += leanSara(sim); });
    const double core = medianSeconds(5, [&] {
      const SegmentPoses a = estimatePoses(sim.trial, sim.reference);
      const SegmentPoses b = estimatePoses(sim.trial, sim.moving);
      const JointData d = makeJointData(sim.trial, a, b, false);
      sink += sara(d, allFrames(d)).axisRef.point.x();
    });
    char extra[160];
    std::snprintf(extra, sizeof extra, ",\"frames\":100000,\"frames_per_s\":%.4g,\"core_over_lean\":%.3g", 100000 / lean, core / lean);
    report("sara-lean", extra, "lean QCP+normal-equation loop, 100k frames (core " + std::to_string(core / lean).substr(0, 4) + "x)", lean);
    if (sink == 12345.678) std::printf(" ");
  }
  // The whole analysis with SARA, as the page and the CLI run it (poses, per-marker rigidity,
  // range of motion, the hinge-or-ball reading, SARA, the lab axis): the work of the wasm
  // "sara-analysis" row (jointfit.js estimate), so that their ratio compares the same call.
  for (int frames : {1000, 10000, 100000, 1000000}) {
    if (quick && frames > 100000) break;
    const SimulatedTrial sim = hingeTrial(frames);
    AnalysisRequest q;
    q.reference = sim.reference;
    q.moving = sim.moving;
    q.methods = {Method::Sara};
    const int repeats = frames >= 1000000 ? 3 : frames >= 100000 ? 5 : 21;
    Analysis an;
    const double s = medianSeconds(repeats, [&] { an = analyse(sim.trial, q); });
    if (an.status != Status::Ok || an.outputs.empty() || !an.outputs[0].result.ok()) std::fprintf(stderr, "sara analysis failed\n");
    char extra[128], text[128];
    std::snprintf(extra, sizeof extra, ",\"frames\":%d,\"frames_per_s\":%.4g", frames, frames / s);
    std::snprintf(text, sizeof text, "sara analysis %7d frames", frames);
    report("sara-analysis", extra, std::string(text) + "  (" + std::to_string(static_cast<long long>(frames / s)) + " frames/s)", s);
  }
  // Poses alone and the solve alone at 100k frames, to see where the time goes.
  {
    const SimulatedTrial sim = hingeTrial(100000);
    const double sp = medianSeconds(5, [&] { estimatePoses(sim.trial, sim.reference); });
    report("poses", ",\"frames\":100000", "poses of one segment, 100k frames", sp);
    const SegmentPoses a = estimatePoses(sim.trial, sim.reference), b = estimatePoses(sim.trial, sim.moving);
    const double sj = medianSeconds(5, [&] { makeJointData(sim.trial, a, b, false); });
    report("joint-data", ",\"frames\":100000", "joint data, 100k frames", sj);
    const JointData d = makeJointData(sim.trial, a, b);
    const std::vector<int> sel = allFrames(d);
    const double ss = medianSeconds(11, [&] { sara(d, sel); });
    report("sara-solve", ",\"frames\":100000", "sara solve only, 100k frames", ss);
  }
  if (saraOnly) return 0;
  // Bootstrap: SARA on 10k frames, 200 resamples.
  const SimulatedTrial sim10k = hingeTrial(10000);
  const SegmentPoses a = estimatePoses(sim10k.trial, sim10k.reference), b = estimatePoses(sim10k.trial, sim10k.moving);
  const JointData d10k = makeJointData(sim10k.trial, a, b);
  {
    EstimateOptions o;
    o.bootstrap = 200;
    const double s = medianSeconds(3, [&] { estimate(Method::Sara, d10k, o); });
    report("bootstrap", ",\"method\":\"sara\",\"frames\":10000,\"resamples\":200", "bootstrap sara 10k frames x 200", s);
  }
  benchAccuracy();
  // Every method on 10k frames.
  for (int k = 0; k < kMethodCount; ++k) {
    const Method m = static_cast<Method>(k);
    Result r;
    const double s = medianSeconds(3, [&] { r = runMethod(m, d10k, allFrames(d10k), EstimateOptions{}); });
    char extra[128];
    std::snprintf(extra, sizeof extra, ",\"method\":\"%s\",\"frames\":10000,\"status\":\"%s\"", methodName(m), statusCode(r.status));
    report("method", extra, std::string("method ") + methodName(m) + " 10k frames (" + statusCode(r.status) + ")", s);
  }
  // The reproduction grid at N = 100 on all cores.
  {
    ReproductionOptions o;
    o.trials = quick ? 10 : 100;
    const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const double s = medianSeconds(1, [&] { reproduceParallel(o, threads); });
    char extra[128];
    std::snprintf(extra, sizeof extra, ",\"trials\":%d,\"threads\":%d", o.trials, threads);
    report("reproduce", extra, "reproduction grid N=" + std::to_string(o.trials) + ", " + std::to_string(threads) + " threads", s);
  }
  return 0;
}
