// libFuzzer target for the text readers (format detection, Vicon/Qualisys/Motion Analysis/
// OptiTrack CSV, TRC, bare CSV). Properties of a successful read:
//   - the Trial's shape is consistent and its labels unique and non-empty;
//   - writeCsv -> readText gives back the same Trial: frames, markers, labels, first frame,
//     rate, NaN pattern, values to the printed 4 decimals;
//   - writeTrc -> readText gives back the same frames and markers.
// A failed read must carry a code and a message (never "internal"). Reading through a ByteSource
// (4 MB windows, the page's path) must give the same outcome and trial, bit for bit.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <cstdlib>
#include <set>
#include <string>

#include "readers/recording.h"
#include "fuzz_source.h"

using namespace jointfit;

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace


extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const char* text = reinterpret_cast<const char*>(data);
  ReadOutcome r = readText(text, size, "fuzz.csv");
  checkSameRead(r, readText(FuzzSource(data, size), "fuzz.csv", {}, tinyWindows()));
  if (r.ok) {
    const Trial& t = r.recording.trial;
    check(t.frames > 0 && t.markers > 0);
    check(t.xyz.size() == static_cast<std::size_t>(t.frames) * static_cast<std::size_t>(t.markers) * 3);
    check(t.labels.size() == static_cast<std::size_t>(t.markers));
    std::set<std::string> unique(t.labels.begin(), t.labels.end());
    check(unique.size() == t.labels.size());
    for (const auto& l : t.labels) check(!l.empty());
    check(std::isfinite(t.rateHz) && t.rateHz >= 0);

    std::string csv = writeCsv(t);
    ReadOutcome back = readText(csv.data(), csv.size(), "back.csv");
    check(back.ok);
    const Trial& b = back.recording.trial;
    check(b.frames == t.frames && b.markers == t.markers && b.labels == t.labels);
    check(b.firstFrame == t.firstFrame && b.rateHz == t.rateHz);
    for (std::size_t i = 0; i < t.xyz.size(); ++i) {
      check(std::isnan(t.xyz[i]) == std::isnan(b.xyz[i]));
      if (!std::isnan(t.xyz[i])) check(std::fabs(t.xyz[i] - b.xyz[i]) <= 1e-4 + 1e-12 * std::fabs(t.xyz[i]));
    }
    std::string trc = writeTrc(t);
    ReadOutcome tb = readText(trc.data(), trc.size(), "back.trc");
    check(tb.ok);
    check(tb.recording.trial.frames == t.frames && tb.recording.trial.markers == t.markers);
  } else {
    check(!r.error.code.empty() && !r.error.message.empty());
    check(r.error.code != "internal");
  }
  // readAny sends text to readText (done above); C3D-looking bytes go to readC3d
  if (looksLikeC3d(data, size)) {
    ReadOutcome a = readAny(data, size, "fuzz.txt");
    if (!a.ok) check(a.error.code != "internal");
  }
  return 0;
}
