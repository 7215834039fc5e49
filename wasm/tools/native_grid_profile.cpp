// jointfit_native_grid_profile: where one trial of the paper's grid spends its time, by stage,
// on one thread. The stages are those of the grid's trial (simulation/reproduction.cpp): the
// simulated markers, the two segments' poses, the joint data, SARA (solved once: also the
// Schwartz origin and the iterative fits' second start), the frame pairs' helical axes (with the
// mean helical axis's sums), the three Schwartz averages, the mean helical axes, the three axis
// fits (axisFits: the samples and the algebraic axis shared), and each remaining axis method.
//   jointfit_native_grid_profile [--trials N (per cell, default 10)] [--seed S] [--json]
// The same program builds to WebAssembly for Node (in build-wasm, not built by default):
//   cmake --build build-wasm --target jointfit_grid_profile && node build-wasm/jointfit_grid_profile.cjs
// After one unmeasured pass over the same trials (the warm-up: V8 runs WebAssembly in its
// baseline tier until it has optimised it), prints one line per stage: total seconds over all 36
// cells and microseconds per trial, in this thread's CPU time (the machine is shared: wall time
// would count other processes' turns); then the whole trials again with one clock reading per
// cell, since the stages' own readings cost time. --json prints the same figures as JSON lines
// instead (npm run bench's grid-stage and grid-trial rows).
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "estimators/method_registry.h"
#include "simulation/reproduction.h"
#include "util/rng.h"

using namespace jointfit;

#ifdef __EMSCRIPTEN__
#include <emscripten.h>
constexpr const char* kImpl = "wasm-core";
// Node's process CPU time (WebAssembly's clock_gettime has no CPU clocks).
EM_JS(double, cpuSeconds, (), {
  const u = process.cpuUsage();
  return (u.user + u.system) / 1e6;
});
#else
constexpr const char* kImpl = "native";
namespace {
double cpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace
#endif

int main(int argc, char** argv) {
  ReproductionOptions o;
  o.trials = 10;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json")) json = true;
    else if (i + 1 < argc && !std::strcmp(argv[i], "--trials")) o.trials = std::atoi(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--seed")) o.seed = std::strtoull(argv[++i], nullptr, 10);
  }
  std::vector<std::string> names = {"simulate", "poses", "joint data", "sara", "helical pairs", "schwartz x3", "mha x2",
                                     "axis fits x3"};
  const std::vector<Method>& methods = axisMethods();
  std::vector<Method> others;
  for (Method m : methods)
    if (m != Method::Mha && m != Method::MhaUnweighted && m != Method::SchwartzMean && m != Method::SchwartzMedian &&
        m != Method::SchwartzMode && m != Method::Sara && m != Method::AlgebraicAxis && m != Method::GeometricAxis &&
        m != Method::CylinderAxis) {
      others.push_back(m);
      names.push_back(methodName(m));
    }
  std::vector<double> secs(names.size(), 0.0);
  double sink = 0.0;
  int trials = 0;
  // One trial's stages; `lap(t, k)` charges the time since t to stage k. The frame pairs' storage
  // is kept from trial to trial, as the grid keeps it (cellAxes).
  const auto& grid = reproductionGrid();
  HelicalPairs pairs;
  auto runTrial = [&](int cell, int trial, auto&& lap) {
    const GridCell& c = grid[static_cast<std::size_t>(cell)];
    double t = cpuSeconds();
    const SimulatedTrial sim = simulateHinge(gridTrialOptions(o, c, cell, trial));
    lap(t, 0);
    const SegmentPoses ref = estimatePoses(sim.trial, sim.reference);
    const SegmentPoses mov = estimatePoses(sim.trial, sim.moving);
    lap(t, 1);
    const JointData data = makeJointData(sim.trial, ref, mov);
    const std::vector<int> sel = allFrames(data);
    lap(t, 2);
    const Result sara = runMethod(Method::Sara, data, sel, o.estimate);
    lap(t, 3);
    helicalPairs(data, sel, o.estimate, pairs, &sara);
    lap(t, 4);
    const std::array<Result, 3> sz = schwartzAll(data, sel, pairs, false);
    lap(t, 5);
    const Result mha = meanHelicalAxis(data, sel, pairs, true), mhu = meanHelicalAxis(data, sel, pairs, false);
    lap(t, 6);
    const std::array<Result, 3> fits = axisFits(data, sel, o.estimate, &sara);
    lap(t, 7);
    sink += sara.axisRef.point.x() + sz[2].axisRef.point.x() + mha.axisRef.point.x() + mhu.axisRef.point.x() +
            fits[2].axisRef.point.x();
    for (std::size_t k = 0; k < others.size(); ++k) {
      const Result r = runMethod(others[k], data, sel, o.estimate);
      lap(t, 8 + k);
      sink += r.axisRef.point.x();
    }
  };
  auto noLap = [](double&, std::size_t) {};
  auto lap = [&](double& t, std::size_t k) {
    const double now = cpuSeconds();
    secs[k] += now - t;
    t = now;
  };
  // A warm-up pass first: WebAssembly starts in V8's baseline compiler and is optimised as it
  // runs, and the first pass over the grid would charge that to whichever stages ran early.
  for (int cell = 0; cell < static_cast<int>(grid.size()); ++cell)
    for (int trial = 0; trial < o.trials; ++trial) runTrial(cell, trial, noLap);
  for (int cell = 0; cell < static_cast<int>(grid.size()); ++cell)
    for (int trial = 0; trial < o.trials; ++trial, ++trials) runTrial(cell, trial, lap);
  // The same trials again with one clock reading per cell: the stages' clock readings (15 a
  // trial) cost time of their own, most of all in WebAssembly, where each is a call into Node.
  double whole = 0.0;
  for (int cell = 0; cell < static_cast<int>(grid.size()); ++cell) {
    const double t0 = cpuSeconds();
    for (int trial = 0; trial < o.trials; ++trial) runTrial(cell, trial, noLap);
    whole += cpuSeconds() - t0;
  }
  double total = 0.0;
  for (double s : secs) total += s;
  if (json) {
    // One line per stage and one for the whole trial, as npm run bench reads them (median_s: the
    // seconds a trial, so that bench-table's wasm/native column compares them).
    for (std::size_t k = 0; k < names.size(); ++k)
      std::printf("{\"bench\":\"grid-stage\",\"impl\":\"%s\",\"of\":\"%s\",\"trials\":%d,\"median_s\":%.6g,\"us_per_trial\":%.1f}\n",
                  kImpl, names[k].c_str(), trials, secs[k] / trials, 1e6 * secs[k] / trials);
    std::printf("{\"bench\":\"grid-trial\",\"impl\":\"%s\",\"trials\":%d,\"median_s\":%.6g,\"us_per_trial\":%.1f,\"checksum\":%.6g}\n",
                kImpl, trials, whole / trials, 1e6 * whole / trials, sink);
    return 0;
  }
  std::printf("%d trials (%d per cell), seed %llu, one thread\n", trials, o.trials, static_cast<unsigned long long>(o.seed));
  for (std::size_t k = 0; k < names.size(); ++k)
    std::printf("%-28s %8.3f s %9.1f us/trial %5.1f%%\n", names[k].c_str(), secs[k], 1e6 * secs[k] / trials,
                100.0 * secs[k] / total);
  std::printf("%-28s %8.3f s %9.1f us/trial\n", "total", total, 1e6 * total / trials);
  std::printf("%-28s %8.3f s %9.1f us/trial  (checksum %.6g)\n", "whole trials, unstaged", whole, 1e6 * whole / trials,
              sink);
  return 0;
}
