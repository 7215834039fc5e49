// Reader digest: reads each file named on the command line with readAny and prints one line
//   <64-bit FNV-1a of everything the reader returned> <format or error code> <path>
// The digest covers every field of the ReadOutcome bit for bit (coordinates, residuals and camera
// masks as their bytes, labels, events, notes, counts), so two builds of the readers that print
// the same lines decoded the same files identically. Used to check that a change to the readers
// leaves their output unchanged: build the old and the new readers, run both over a corpus, diff.
//   jointfit_native_reader_digest FILE...
// With --fuzz-seeds N, also digests N truncations and byte flips of each file (the error paths).
// With --via-source, reads through a ByteSource (the page's path: readAny over windows) instead
// of the byte span (--window BYTES: its window, default 4 MB); the lines must be the same.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "readers/recording.h"

using namespace jointfit;

namespace {

struct Fnv {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <class T>
  void pod(const T& v) {
    bytes(&v, sizeof v);
  }
  void str(const std::string& s) {
    pod(s.size());
    bytes(s.data(), s.size());
  }
  void strs(const std::vector<std::string>& v) {
    pod(v.size());
    for (const auto& s : v) str(s);
  }
  void trial(const Trial& t) {
    pod(t.frames);
    pod(t.markers);
    pod(t.rateHz);
    pod(t.firstFrame);
    strs(t.labels);
    pod(t.xyz.size());
    bytes(t.xyz.data(), t.xyz.size() * sizeof(double));
  }
};

std::uint64_t digest(const ReadOutcome& r) {
  Fnv h;
  h.pod(r.ok);
  if (!r.ok) {
    h.str(r.error.code);
    h.str(r.error.message);
    h.pod(r.error.offset);
    return h.h;
  }
  const Recording& rec = r.recording;
  h.str(rec.format);
  h.trial(rec.trial);
  h.str(rec.sourceUnits);
  h.strs(rec.subjects);
  h.trial(rec.modelOutputs);
  h.strs(rec.modelOutputKinds);
  h.pod(rec.events.size());
  for (const Event& e : rec.events) {
    h.str(e.label);
    h.str(e.context);
    h.pod(e.timeS);
    h.pod(e.frame);
  }
  h.strs(rec.notes);
  h.pod(rec.residual.size());
  h.bytes(rec.residual.data(), rec.residual.size() * sizeof(float));
  h.pod(rec.cameraMask.size());
  h.bytes(rec.cameraMask.data(), rec.cameraMask.size());
  h.pod(rec.invalidSamples);
  h.pod(rec.nonFiniteSamples);
  h.pod(rec.analogChannels);
  h.pod(rec.analogRateHz);
  return h.h;
}

class MemorySource : public ByteSource {
 public:
  explicit MemorySource(const std::vector<std::uint8_t>& b) : b_(b) {}
  std::size_t size() const override { return b_.size(); }
  void copy(std::size_t offset, std::size_t length, std::uint8_t* dst) const override {
    if (length) std::memcpy(dst, b_.data() + offset, length);
  }

 private:
  const std::vector<std::uint8_t>& b_;
};

bool viaSource = false;
ReadOptions sourceOptions;

void print(const std::vector<std::uint8_t>& bytes, const std::string& name, const std::string& tag) {
  const ReadOutcome r = viaSource ? readAny(MemorySource(bytes), name, {}, sourceOptions) : readAny(bytes.data(), bytes.size(), name);
  std::printf("%016llx %s %s%s\n", static_cast<unsigned long long>(digest(r)),
              r.ok ? r.recording.format.c_str() : r.error.code.c_str(), name.c_str(), tag.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  int variants = 0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--via-source")) {
      viaSource = true;
      continue;
    }
    if (!std::strcmp(argv[i], "--window") && i + 1 < argc) {
      sourceOptions.windowBytes = static_cast<std::size_t>(std::atoll(argv[++i]));
      continue;
    }
    if (!std::strcmp(argv[i], "--fuzz-seeds") && i + 1 < argc) {
      variants = std::atoi(argv[++i]);
      continue;
    }
    std::ifstream in(argv[i], std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "cannot open %s\n", argv[i]);
      return 1;
    }
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    print(bytes, argv[i], "");
    // Damaged copies: truncations at spread-out lengths, and single-byte changes, chosen by a
    // fixed xorshift sequence so that every build digests the same variants.
    std::uint64_t s = 0x9e3779b97f4a7c15ull ^ bytes.size();
    for (int v = 0; v < variants && !bytes.empty(); ++v) {
      s ^= s << 13;
      s ^= s >> 7;
      s ^= s << 17;
      std::vector<std::uint8_t> b = bytes;
      std::string tag;
      if (v % 2 == 0) {
        b.resize(static_cast<std::size_t>(s % bytes.size()));
        tag = " truncated:" + std::to_string(b.size());
      } else {
        const std::size_t at = static_cast<std::size_t>(s % std::min<std::size_t>(bytes.size(), 4096));
        b[at] = static_cast<std::uint8_t>(s >> 32);
        tag = " byte:" + std::to_string(at);
      }
      print(b, argv[i], tag);
    }
  }
  return 0;
}
