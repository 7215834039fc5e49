// libFuzzer target for the C3D reader. Besides "no crash, no hang, no leak, no UB" (ASan +
// UBSan), it checks properties a successful read must have:
//   - the Trial's shape is consistent and its labels unique and non-empty;
//   - writing the Trial back with writeC3d and reading that gives the same frames and markers.
// A failed read must carry a code and a message, never "internal". Reading the same bytes through
// a ByteSource (the page's windowed path) must give the same outcome, error or trial, bit for bit.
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

void checkTrial(const Trial& t) {
  check(t.frames >= 0 && t.markers >= 0);
  check(t.xyz.size() == static_cast<std::size_t>(t.frames) * static_cast<std::size_t>(t.markers) * 3);
  check(t.labels.size() == static_cast<std::size_t>(t.markers));
  std::set<std::string> unique(t.labels.begin(), t.labels.end());
  check(unique.size() == t.labels.size());
  for (const auto& l : t.labels) check(!l.empty());
}
}  // namespace


extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ReadOutcome r = readC3d(data, size);
  checkSameRead(r, readC3d(FuzzSource(data, size), {}, tinyWindows()));
  if (r.ok) {
    const Recording& rec = r.recording;
    checkTrial(rec.trial);
    check(rec.trial.markers > 0 && rec.trial.frames > 0);
    if (rec.modelOutputs.markers > 0) {
      checkTrial(rec.modelOutputs);
      check(rec.modelOutputs.frames == rec.trial.frames);
      check(rec.modelOutputKinds.size() == static_cast<std::size_t>(rec.modelOutputs.markers));
    }
    check(rec.residual.size() == static_cast<std::size_t>(rec.trial.frames) * rec.trial.markers);
    std::vector<std::uint8_t> bytes = writeC3d(rec.trial);
    ReadOutcome back = readC3d(bytes.data(), bytes.size());
    check(back.ok);
    check(back.recording.trial.frames == rec.trial.frames);
    check(back.recording.trial.markers == rec.trial.markers);
  } else {
    check(!r.error.code.empty() && !r.error.message.empty());
    check(r.error.code != "internal");
  }
  // readAny sends C3D-looking bytes to readC3d (done above); the others go to the text readers
  if (!looksLikeC3d(data, size)) {
    ReadOutcome a = readAny(data, size, "fuzz.c3d");
    if (!a.ok) check(a.error.code != "internal");
  }
  return 0;
}
