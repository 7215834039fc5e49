// readAny: C3D by content, otherwise one of the text formats (detected from the content too).
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "readers/reader_util.h"
#include "readers/recording.h"

namespace jointfit {

namespace {
/// A text file has no control bytes other than tab, CR, LF (and maybe a form feed) in its
/// first block; a C3D header always has some (zero high bytes of small 16-bit words).
bool hasBinaryBytes(const std::uint8_t* b, std::size_t n) {
  std::size_t m = n < 512 ? n : 512;
  for (std::size_t i = 0; i < m; ++i)
    if (b[i] < 0x09 || (b[i] > 0x0d && b[i] < 0x20)) return true;
  return false;
}
}  // namespace

bool looksLikeC3d(const std::uint8_t* bytes, std::size_t size) {
  if (!bytes || size < 2 || bytes[1] != 0x50) return false;
  std::size_t block = bytes[0];
  std::size_t pstart = block ? (block - 1) * 512 : 0;
  bool paramOk = block && size >= pstart + 4 && bytes[pstart + 3] >= 84 && bytes[pstart + 3] <= 86 &&
                 (bytes[pstart + 1] == 0x50 || (bytes[pstart] == 0 && bytes[pstart + 1] == 0));
  return paramOk || hasBinaryBytes(bytes, size);
}

ReadOutcome readAny(const std::uint8_t* bytes, std::size_t size, const std::string& fileName,
                    const ProgressFn& progress) {
  return readers_detail::guardedRead("the file", [&]() -> ReadOutcome {
    if (size == 0) return readers_detail::fail("empty", "the file is empty (0 bytes)", 0);
    if (!bytes) return readers_detail::fail("invalid-input", "null byte pointer", 0);
    // C3D: header byte 1 is the key 0x50 and the parameter section (header byte 0 gives its
    // block) has processor byte 84..86 with its own key 0x50, or zeros in its bytes 0-1
    // (Qualisys, c3d.org Sample08). Truncated files whose header is binary go to the C3D reader
    // too, so they get a C3D error message rather than "unknown format".
    if (looksLikeC3d(bytes, size)) return readC3d(bytes, size, progress);
    std::string lower;
    for (char c : fileName) lower.push_back(readers_detail::lower(c));
    if (lower.size() >= 4 && lower.compare(lower.size() - 4, 4, ".c3d") == 0 && hasBinaryBytes(bytes, size)) {
      ReadOutcome out = readC3d(bytes, size, progress);
      if (!out.ok && out.error.code == "not-c3d")
        out.error.message += " (the name ends in .c3d but the content is not C3D)";
      return out;
    }
    return readText(reinterpret_cast<const char*>(bytes), size, fileName, progress);
  });
}

ReadOutcome readAny(const ByteSource& source, const std::string& fileName, const ProgressFn& progress,
                    const ReadOptions& options) {
  return readers_detail::guardedRead("the file", [&]() -> ReadOutcome {
    const std::size_t size = source.size();
    if (size == 0) return readers_detail::fail("empty", "the file is empty (0 bytes)", 0);
    // The bytes the C3D test looks at: the first block and the parameter section's first word.
    std::vector<std::uint8_t> head(size < 512 ? size : 512);
    source.copy(0, head.size(), head.data());
    const std::size_t pstart = head[0] ? (static_cast<std::size_t>(head[0]) - 1) * 512 : 0;
    if (pstart + 4 > head.size() && pstart + 4 <= size) {
      const std::size_t have = head.size();
      head.resize(pstart + 4);
      source.copy(have, head.size() - have, head.data() + have);
    }
    std::string lower;
    for (char c : fileName) lower.push_back(readers_detail::lower(c));
    const bool c3dName = lower.size() >= 4 && lower.compare(lower.size() - 4, 4, ".c3d") == 0;
    if (looksLikeC3d(head.data(), size))  // reads bytes < 512 and [pstart, pstart + 4) only
      return readC3d(source, progress, options);
    if (c3dName && hasBinaryBytes(head.data(), head.size())) {
      ReadOutcome out = readC3d(source, progress, options);
      if (!out.ok && out.error.code == "not-c3d")
        out.error.message += " (the name ends in .c3d but the content is not C3D)";
      return out;
    }
    return readText(source, fileName, progress, options);
  });
}

}  // namespace jointfit
