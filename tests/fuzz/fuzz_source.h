// What both fuzz targets share: the input as a ByteSource read through tiny windows, and the
// check that such a read equals the byte-span read.
#pragma once
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "readers/recording.h"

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
