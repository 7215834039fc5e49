// Where the tests find real files.
//
//  - The bundled corpus, tests/data/ (licence-clean files, listed in tests/data/SOURCES.md):
//    always there, so a fresh clone passes `npm test`.
//  - The extended corpus: $JOINTFIT_DATA if set, else ../shared/data beside the checkout.
//    Optional: a test that needs a file found in neither skips itself, visibly (the reason
//    names the file), and scripts/test.sh counts and names the skipped tests.
//
// Use JOINTFIT_REQUIRE_DATA(path, "c3d/right_hip.c3d") at the top of a test body: it declares
// `path` and skips the test when the file is absent. Never use a read result after a
// non-fatal check: ASSERT_* before use.
#pragma once
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace jointfit_test {

inline bool isFile(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}
inline bool isDir(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

/// tests/data in the source tree.
inline std::string bundledDir() { return std::string(JOINTFIT_SOURCE_DIR) + "/tests/data"; }

/// $JOINTFIT_DATA, else ../shared/data; "" when that folder does not exist.
inline std::string extendedDir() {
  const char* env = std::getenv("JOINTFIT_DATA");
  const std::string dir = (env && *env) ? std::string(env) : std::string(JOINTFIT_SHARED_DATA);
  return isDir(dir) ? dir : std::string();
}

/// The path of `relative` ("c3d/right_knee.c3d"): the bundled copy if there is one, else the
/// extended corpus's, else "".
inline std::string dataPath(const std::string& relative) {
  const std::string b = bundledDir() + "/" + relative;
  if (isFile(b)) return b;
  const std::string ext = extendedDir();
  if (!ext.empty() && isFile(ext + "/" + relative)) return ext + "/" + relative;
  return "";
}

inline std::vector<std::uint8_t> loadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace jointfit_test

/// Declares `var` = the path of `relative`, or skips the current test when the file is in
/// neither corpus.
#define JOINTFIT_REQUIRE_DATA(var, relative)                                                    \
  const std::string var = ::jointfit_test::dataPath(relative);                                 \
  if (var.empty())                                                                             \
  GTEST_SKIP() << "needs the extended corpus: " << (relative)                                  \
               << " is not in tests/data and no JOINTFIT_DATA or ../shared/data holds it"
