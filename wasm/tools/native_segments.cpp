// Segment suggestion probe: reads each file named on the command line and prints what
// suggestSegments (analysis/segments.h) finds: the clusters with their labels and body parts,
// the suggested pair, its joint test and the message. For developers tuning the suggestion on a
// corpus (the CLI's `jointfit segments` gives the same through the WebAssembly module).
//   jointfit_native_segments [-v] FILE...   (-v: the distance SDs within the suggested pair)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "analysis/plausibility.h"
#include "analysis/segments.h"
#include "readers/recording.h"

using namespace jointfit;

namespace {

std::string labelsOf(const Trial& t, const std::vector<int>& markers) {
  std::string s;
  for (int m : markers) s += (s.empty() ? "" : ",") + t.labels[static_cast<std::size_t>(m)];
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  bool verbose = false;
  for (int a = 1; a < argc; ++a) {
    if (std::string(argv[a]) == "-v") { verbose = true; continue; }
    std::ifstream in(argv[a], std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string path = argv[a];
    const ReadOutcome r = readAny(bytes.data(), bytes.size(), path);
    std::printf("== %s\n", path.c_str());
    if (!r.ok) {
      std::printf("  read error: %s\n", r.error.message.c_str());
      continue;
    }
    const Trial& t = r.recording.trial;
    SegmentOptions o;
    o.fileName = path;
    const SegmentSuggestion s = suggestSegments(t, o);
    std::printf("  %s: %s\n", s.ok ? "ok" : "no suggestion", s.message.c_str());
    std::printf("  noise %.2f mm, threshold %.2f mm, %d frames\n", s.noiseMm, s.thresholdMm, s.sampledFrames);
    for (std::size_t k = 0; k < s.clusters.size(); ++k) {
      const Cluster& c = s.clusters[k];
      const bool ref = static_cast<int>(k) == s.reference, mov = static_cast<int>(k) == s.moving;
      std::printf("  %s [%s %s] sd %.2f  lab %.0f deg %.0f mm  %s\n", ref ? "REF" : mov ? "MOV" : "   ",
                  bodyPartName(c.part), sideName(c.side), c.rigidityMm, c.labRotationDeg, c.labMotionMm,
                  labelsOf(t, c.markers).c_str());
    }
    if (s.ok)
      std::printf("  pair: rom %.1f deg, residual %.1f mm (explained %.1f mm), gap %.0f mm, joint %s %s, "
                  "method %s, landmarks %s\n",
                  s.relativeRomDeg, s.jointResidualMm, s.explainedResidualMm, s.jointGapMm, sideName(s.side),
                  jointName(s.joint), s.defaultMethod.c_str(), labelsOf(t, s.landmarks).c_str());
    if (!s.stillMarkers.empty()) std::printf("  still: %s\n", labelsOf(t, s.stillMarkers).c_str());
    for (const std::string& w : s.warnings) std::printf("  warning: %s\n", w.c_str());
    if (verbose && s.ok)
      for (int k : {s.reference, s.moving}) {
        const std::vector<int>& ms = s.clusters[static_cast<std::size_t>(k)].markers;
        std::printf("  distance SDs (mm) of the %s cluster:\n", k == s.reference ? "reference" : "moving");
        for (std::size_t x = 0; x < ms.size(); ++x) {
          std::printf("    %-8s", t.labels[static_cast<std::size_t>(ms[x])].c_str());
          for (std::size_t y = 0; y < ms.size(); ++y) std::printf(" %6.2f", distanceSd(t, ms[x], ms[y], 0, t.frames - 1));
          std::printf("\n");
        }
      }
  }
  return 0;
}
