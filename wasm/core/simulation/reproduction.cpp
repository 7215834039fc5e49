#include "simulation/reproduction.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "estimators/geometry.h"
#include "estimators/method_registry.h"
#include "pose/rigid_fit.h"
#include "util/rng.h"

namespace jointfit {

const std::vector<double>& reproductionRoms() {
  static const std::vector<double> roms = {5, 10, 20, 30, 45, 90};
  return roms;
}

const std::vector<GridCell>& reproductionGrid() {
  static const std::vector<GridCell> grid = [] {
    std::vector<GridCell> g;
    for (Scenario s : {Scenario::A, Scenario::B})
      for (Noise n : {Noise::Independent, Noise::Collective, Noise::Combined})
        for (double rom : reproductionRoms()) g.push_back({s, n, rom});
    return g;
  }();
  return grid;
}

DesignScore scoreInDesign(const Eigen::Matrix3Xd& shapeLocal, const Eigen::Matrix3Xd& referenceDesign,
                          const std::vector<Line>& axesLocal, double planeOffsetMm) {
  DesignScore out;
  umeyamaRotation(shapeLocal, referenceDesign, out.R, out.t);  // design <- local
  Line exact;
  exact.point = Eigen::Vector3d::Zero();
  exact.direction = Eigen::Vector3d::UnitZ();
  for (const Line& l : axesLocal) {
    Line design;
    design.point = out.R * l.point + out.t;
    design.direction = out.R * l.direction;
    double d = std::numeric_limits<double>::infinity();
    if (!axisDistanceEq3(design, exact, Eigen::Vector3d::Zero(), d, planeOffsetMm)) d = std::numeric_limits<double>::infinity();
    out.axes.push_back(design);
    out.distancesMm.push_back(d);
  }
  return out;
}

SimulationOptions gridTrialOptions(const ReproductionOptions& o, const GridCell& c, int cell, int trial) {
  SimulationOptions so;
  so.scenario = c.scenario;
  so.noise = c.noise;
  so.romDeg = c.romDeg;
  so.frames = o.frames;
  so.noiseSdMm = o.noiseSdMm;
  so.angleLaw = o.angleLaw;
  so.layout = o.layout;
  so.globalTranslationMm = o.globalTranslationMm;
  so.globalRotationDeg = o.globalRotationDeg;
  so.seed = mixSeed(o.seed, static_cast<std::uint64_t>(cell), static_cast<std::uint64_t>(trial));
  return so;
}

namespace {

// One trial of one cell through the pipeline real data takes; each axis method's result in
// axisMethods() order, its axis mapped into the design frame (NaN when the method failed).
// `pairs` is storage for the frame pairs, kept from one trial to the next.
std::vector<Line> trialAxesInDesign(const ReproductionOptions& o, const GridCell& c, int cell, int trial,
                                    HelicalPairs& pairs) {
  const std::vector<Method>& methods = axisMethods();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Line failed;
  failed.point = Eigen::Vector3d::Constant(nan);
  failed.direction = Eigen::Vector3d::Constant(nan);
  const SimulatedTrial sim = simulateHinge(gridTrialOptions(o, c, cell, trial));
  const SegmentPoses ref = estimatePoses(sim.trial, sim.reference);
  const SegmentPoses mov = estimatePoses(sim.trial, sim.moving);
  if (ref.status != Status::Ok || mov.status != Status::Ok) return std::vector<Line>(methods.size(), failed);
  const JointData data = makeJointData(sim.trial, ref, mov);
  const std::vector<int> sel = allFrames(data);
  // The grid scores the axes only: the residual passes of SARA, the ATT and Schwartz (over the
  // frames, or the pairs) are skipped.
  EstimateOptions eo = o.estimate;
  eo.residuals = false;
  // Work several methods share, done once: SARA (also the Schwartz origin and the iterative fits'
  // second start), the frame pairs (five methods), the fits' samples and algebraic axis (three).
  const Result saraResult = runMethod(Method::Sara, data, sel, eo);
  helicalPairs(data, sel, eo, pairs, &saraResult);
  const std::array<Result, 3> sz = schwartzAll(data, sel, pairs, eo.residuals);
  const std::array<Result, 3> fits = axisFits(data, sel, eo, &saraResult);
  std::vector<Line> local;
  std::vector<bool> ok;
  for (Method m : methods) {
    Result r;
    switch (m) {
      case Method::Mha: r = meanHelicalAxis(data, sel, pairs, true); break;
      case Method::MhaUnweighted: r = meanHelicalAxis(data, sel, pairs, false); break;
      case Method::SchwartzMean: r = sz[0]; break;
      case Method::SchwartzMedian: r = sz[1]; break;
      case Method::SchwartzMode: r = sz[2]; break;
      case Method::Sara: r = saraResult; break;
      case Method::AlgebraicAxis: r = fits[0]; break;
      case Method::GeometricAxis: r = fits[1]; break;
      case Method::CylinderAxis: r = fits[2]; break;
      default: r = runMethod(m, data, sel, eo);
    }
    ok.push_back(r.ok());
    local.push_back(r.ok() ? r.axisRef : failed);
  }
  // Local reference frame -> design frame.
  std::vector<Line> design = scoreInDesign(ref.shapeLocal, sim.referenceDesign, local, o.planeOffsetMm).axes;
  for (std::size_t k = 0; k < design.size(); ++k)
    if (!ok[k]) design[k] = failed;
  return design;
}

}  // namespace

std::vector<Line> cellAxes(const ReproductionOptions& o, int cell, int begin, int end) {
  const GridCell& c = reproductionGrid().at(static_cast<std::size_t>(cell));
  std::vector<Line> out;
  out.reserve(static_cast<std::size_t>(std::max(0, end - begin)) * axisMethods().size());
  HelicalPairs pairs;
  for (int trial = begin; trial < end; ++trial) {
    const std::vector<Line> axes = trialAxesInDesign(o, c, cell, trial, pairs);
    out.insert(out.end(), axes.begin(), axes.end());
  }
  return out;
}

std::vector<double> cellDistances(const ReproductionOptions& o, int cell, int begin, int end) {
  const std::vector<Line> axes = cellAxes(o, cell, begin, end);
  std::vector<double> out;
  out.reserve(axes.size());
  const Line exact;  // design z through the origin
  for (const Line& design : axes) {
    double d = std::numeric_limits<double>::infinity();
    if (!axisDistanceEq3(design, exact, Eigen::Vector3d::Zero(), d, o.planeOffsetMm)) d = std::numeric_limits<double>::infinity();
    out.push_back(d);
  }
  return out;
}

std::vector<CellSummary> summariseCell(const GridCell& cell, const std::vector<double>& distances, int trials) {
  const std::vector<Method>& methods = axisMethods();
  std::vector<CellSummary> rows;
  for (std::size_t m = 0; m < methods.size(); ++m) {
    double ss = 0.0;
    int ok = 0, failures = 0;
    std::vector<double> all;
    for (int trial = 0; trial < trials; ++trial) {
      const double d = distances[static_cast<std::size_t>(trial) * methods.size() + m];
      all.push_back(std::isfinite(d) ? d : std::numeric_limits<double>::infinity());
      if (std::isfinite(d)) { ss += d * d; ++ok; } else { ++failures; }
    }
    CellSummary row;
    row.cell = cell;
    row.method = methods[m];
    row.trials = trials;
    row.failures = failures;
    row.rmsCm = ok > 0 ? std::sqrt(ss / ok) / 10.0 : std::numeric_limits<double>::quiet_NaN();  // Eq. (4), mm -> cm
    // Eq. (4) as the paper writes it, over all n_t trials: a failure has no finite distance, so
    // one failure makes the RMS infinite (written "inf").
    row.rmsAllCm = trials == 0 ? std::numeric_limits<double>::quiet_NaN()
                   : failures > 0 ? std::numeric_limits<double>::infinity()
                                  : row.rmsCm;
    row.medianCm = std::numeric_limits<double>::quiet_NaN();
    if (!all.empty()) {
      std::sort(all.begin(), all.end());
      const std::size_t n = all.size();
      const double med = n % 2 ? all[n / 2] : 0.5 * (all[n / 2 - 1] + all[n / 2]);
      row.medianCm = med / 10.0;
    }
    rows.push_back(row);
  }
  return rows;
}

std::string reproductionCsv(const std::vector<CellSummary>& rows) {
  std::string s = "scenario,noise,rom_deg,method,rms_cm,n_trials,failures,rms_all_cm,median_cm\n";
  char buf[200];
  for (const auto& r : rows) {
    std::snprintf(buf, sizeof buf, "%s,%s,%g,%s,%.6g,%d,%d,%.6g,%.6g\n", scenarioName(r.cell.scenario), noiseName(r.cell.noise),
                  r.cell.romDeg, methodName(r.method), r.rmsCm, r.trials, r.failures, r.rmsAllCm, r.medianCm);
    s += buf;
  }
  return s;
}

std::string reproductionSvg(const std::vector<CellSummary>& rows, const ReproductionOptions& o) {
  const int panelW = 360, panelH = 260, left = 70, top = 60, gapX = 40, gapY = 70;
  const int W = left + 3 * panelW + 2 * gapX + 190, H = top + 2 * panelH + gapY + 60;
  const double yMin = -2, yMax = 1.5;  // log10 cm
  const std::vector<double>& roms = reproductionRoms();
  const std::vector<Method>& methods = axisMethods();
  std::string s;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" font-family=\"sans-serif\" "
                "font-size=\"12\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n"
                "<text x=\"%d\" y=\"24\" font-size=\"16\">Ehrig et al. 2007 virtual hinge joint: RMS axis error (Eq. 4) vs "
                "RoM, %d trials per cell, seed %llu</text>\n",
                W, H, left, o.trials, static_cast<unsigned long long>(o.seed));
  s += buf;
  const char* rowTitle[2] = {"Fig. 3 - scenario A (one segment still)", "Fig. 4 - scenario B (both moving, noisy)"};
  const Noise noises[3] = {Noise::Independent, Noise::Collective, Noise::Combined};
  for (int row = 0; row < 2; ++row) {
    for (int col = 0; col < 3; ++col) {
      const int x0 = left + col * (panelW + gapX), y0 = top + row * (panelH + gapY);
      std::snprintf(buf, sizeof buf,
                    "<rect x=\"%d\" y=\"%d\" width=\"%d\" height=\"%d\" fill=\"none\" stroke=\"#444\"/>\n"
                    "<text x=\"%d\" y=\"%d\">%s, %s noise</text>\n",
                    x0, y0, panelW, panelH, x0, y0 - 8, col == 0 ? rowTitle[row] : (row == 0 ? "scenario A" : "scenario B"),
                    noiseName(noises[col]));
      s += buf;
      auto px = [&](double rom) {
        const double lx = std::log10(rom), l0 = std::log10(5.0), l1 = std::log10(90.0);
        return x0 + 10 + (panelW - 20) * (lx - l0) / (l1 - l0);
      };
      auto py = [&](double cm) {
        const double ly = std::max(yMin, std::min(yMax, std::log10(std::max(cm, 1e-9))));
        return y0 + panelH - panelH * (ly - yMin) / (yMax - yMin);
      };
      for (double e = yMin; e <= yMax + 1e-9; e += 0.5) {
        const double yy = y0 + panelH - panelH * (e - yMin) / (yMax - yMin);
        const bool major = std::abs(e - std::round(e)) < 1e-9;
        std::snprintf(buf, sizeof buf, "<line x1=\"%d\" x2=\"%d\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n", x0,
                      x0 + panelW, yy, yy);
        s += buf;
        if (major && col == 0) {
          std::snprintf(buf, sizeof buf, "<text x=\"%d\" y=\"%.1f\" text-anchor=\"end\">%g cm</text>\n", x0 - 6, yy + 4,
                        std::pow(10.0, e));
          s += buf;
        }
      }
      for (double rom : roms) {
        std::snprintf(buf, sizeof buf,
                      "<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%d\" y2=\"%d\" stroke=\"#eee\"/>\n"
                      "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">%g&#176;</text>\n",
                      px(rom), px(rom), y0, y0 + panelH, px(rom), y0 + panelH + 16, rom);
        s += buf;
      }
      const Scenario sc = row == 0 ? Scenario::A : Scenario::B;
      for (std::size_t m = 0; m < methods.size(); ++m) {
        std::string path;
        for (double rom : roms)
          for (const auto& r : rows)
            if (r.cell.scenario == sc && r.cell.noise == noises[col] && r.cell.romDeg == rom && r.method == methods[m] &&
                std::isfinite(r.rmsCm)) {
              std::snprintf(buf, sizeof buf, "%s%.1f,%.1f", path.empty() ? "M" : " L", px(rom), py(r.rmsCm));
              path += buf;
            }
        if (path.empty()) continue;
        std::snprintf(buf, sizeof buf, "<path d=\"%s\" fill=\"none\" stroke=\"%s\" stroke-width=\"%s\"/>\n", path.c_str(),
                      methodInfo(methods[m]).colour, m < 2 ? "2.5" : "1.5");
        s += buf;
      }
    }
  }
  const int lx = left + 3 * panelW + 2 * gapX + 20;
  for (std::size_t m = 0; m < methods.size(); ++m) {
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%d\" x2=\"%d\" y1=\"%zu\" y2=\"%zu\" stroke=\"%s\" stroke-width=\"2.5\"/>"
                  "<text x=\"%d\" y=\"%zu\">%s</text>\n",
                  lx, lx + 24, top + 10 + 20 * m, top + 10 + 20 * m, methodInfo(methods[m]).colour, lx + 30, top + 14 + 20 * m,
                  methodName(methods[m]));
    s += buf;
  }
  std::snprintf(buf, sizeof buf, "<text x=\"%d\" y=\"%d\">RoM (log scale); RMS error (log scale); failures not plotted</text>\n",
                left, H - 20);
  s += buf;
  s += "</svg>\n";
  return s;
}

}  // namespace jointfit
