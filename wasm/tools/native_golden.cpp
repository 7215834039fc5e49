// jointfit_native_golden: prints, as JSON, the native core's answers on seeded simulations, so
// the Vitest suite can check that the WebAssembly build gives the same numbers (to 1e-9).
#include <cmath>
#include <cstdio>
#include <string>

#include "analysis/analysis.h"
#include "simulation/reproduction.h"

using namespace jointfit;

static void vec(const Eigen::Vector3d& v) { std::printf("[%.17g,%.17g,%.17g]", v[0], v[1], v[2]); }

int main() {
  struct Case { Scenario s; Noise n; double rom; int seed; bool ball; };
  const Case cases[] = {{Scenario::A, Noise::Independent, 20, 1, false}, {Scenario::B, Noise::Combined, 45, 2, false},
                        {Scenario::B, Noise::Collective, 10, 3, false}, {Scenario::A, Noise::Combined, 90, 4, false},
                        {Scenario::B, Noise::Independent, 40, 5, true}};
  auto simulateCase = [](const Case& c) {
    SimulationOptions so;
    so.scenario = c.s; so.noise = c.n; so.romDeg = c.rom; so.seed = static_cast<std::uint64_t>(c.seed); so.ball = c.ball;
    return simulateHinge(so);
  };
  auto requestFor = [](const SimulatedTrial& sim) {
    AnalysisRequest q;
    q.reference = sim.reference;
    q.moving = sim.moving;
    return q;
  };
  std::printf("{\"cases\":[");
  bool firstCase = true;
  for (const Case& c : cases) {
    const SimulatedTrial sim = simulateCase(c);
    AnalysisRequest q = requestFor(sim);
    // The survey's axis methods and the centres, as "all" runs them (fused needs landmarks).
    for (Method m : axisMethods()) q.methods.push_back(m);
    for (Method m : centreMethods()) q.methods.push_back(m);
    q.estimate.bootstrap = 20;
    const Analysis a = analyse(sim.trial, q);
    std::printf("%s{\"scenario\":\"%s\",\"noise\":\"%s\",\"romDeg\":%g,\"seed\":%d,\"ball\":%s,\"firstSample\":%.17g,\"results\":[",
                firstCase ? "" : ",", scenarioName(c.s), noiseName(c.n), c.rom, c.seed, c.ball ? "true" : "false", sim.trial.xyz[0]);
    firstCase = false;
    bool first = true;
    for (const auto& o : a.outputs) {
      const Result& r = o.result;
      std::printf("%s{\"method\":\"%s\",\"status\":\"%s\"", first ? "" : ",", methodName(r.method), statusCode(r.status));
      first = false;
      if (r.ok()) {
        if (r.isAxis) {
          std::printf(",\"refPoint\":"); vec(r.axisRef.point);
          std::printf(",\"refDirection\":"); vec(r.axisRef.direction);
          std::printf(",\"movPoint\":"); vec(r.axisMov.point);
          std::printf(",\"labPoint\":"); vec(o.labAxis.point);
        } else {
          std::printf(",\"centreRef\":"); vec(r.centreRef);
          std::printf(",\"centreLab\":"); vec(o.labCentre);
        }
        std::printf(",\"residualRmsMm\":%.17g,\"cone\":%.17g,\"spread\":%.17g", r.residualRmsMm,
                    r.bootstrap.coneHalfAngleDeg, r.bootstrap.pointSpreadMm);
      }
      std::printf("}");
    }
    std::printf("]}");
  }
  ReproductionOptions ro;
  ro.trials = 3;
  ro.seed = 11;
  std::printf("],\"cells\":[");
  for (int cell : {0, 7, 20, 35}) {
    const auto d = cellDistances(ro, cell, 0, 3);
    std::printf("%s{\"cell\":%d,\"distances\":[", cell == 0 ? "" : ",", cell);
    for (std::size_t i = 0; i < d.size(); ++i) std::printf("%s%.17g", i ? "," : "", std::isfinite(d[i]) ? d[i] : -1.0);
    std::printf("]}");
  }
  // The expected error (analysis/accuracy.h): SARA on a hinge, SCoRE on a ball joint, 10 trials.
  std::printf("],\"accuracy\":[");
  bool firstAccuracy = true;
  for (const Case& c : {cases[1], cases[4]}) {
    const SimulatedTrial sim = simulateCase(c);
    AnalysisRequest q = requestFor(sim);
    q.methods = {c.ball ? Method::Score : Method::Sara};
    q.estimate.accuracy = 10;
    const AccuracySummary& acc = analyse(sim.trial, q).outputs[0].result.accuracy;
    std::printf("%s{\"seed\":%d,\"method\":\"%s\",\"failed\":%d,\"eq3\":%.17g,\"angle\":%.17g,\"centre\":%.17g,\"collective\":%.17g}",
                firstAccuracy ? "" : ",", c.seed, c.ball ? "score" : "sara", acc.failed, acc.eq3Mm.p95, acc.angleDeg.p95,
                acc.centreMm.p95, acc.collectiveSdMm);
    firstAccuracy = false;
  }
  std::printf("]}\n");
  return 0;
}
