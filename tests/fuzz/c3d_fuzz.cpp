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

namespace {
/// The bytes as a ByteSource (the page's path): a read through it must equal the byte-span read.
class FuzzSource : public jointfit::ByteSource {
 public:
  FuzzSource(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  std::size_t size() const override { return n_; }
  void copy(std::size_t offset, std::size_t length, std::uint8_t* dst) const override {
    if (offset + length > n_) std::abort();  // the reader asked for bytes past the end
    if (length) std::memcpy(dst, d_ + offset, length);
  }

 private:
  const std::uint8_t* d_;
  std::size_t n_;
};

/// Windows of 61 bytes, so that fuzz inputs cross many window boundaries.
jointfit::ReadOptions tinyWindows() {
  jointfit::ReadOptions o;
  o.windowBytes = 61;
  return o;
}

void checkSameRead(const jointfit::ReadOutcome& a, const jointfit::ReadOutcome& b) {
  if (a.ok != b.ok) std::abort();
  if (!a.ok) {
    if (a.error.code != b.error.code || a.error.message != b.error.message) std::abort();
    return;
  }
  const auto& x = a.recording.trial;
  const auto& y = b.recording.trial;
  if (x.frames != y.frames || x.markers != y.markers || x.labels != y.labels || a.recording.notes != b.recording.notes)
    std::abort();
  if (!x.xyz.empty() && std::memcmp(x.xyz.data(), y.xyz.data(), x.xyz.size() * sizeof(double)) != 0) std::abort();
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
