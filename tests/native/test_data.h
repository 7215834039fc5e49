// Where the tests find real files.
//
//  - The bundled corpus, tests/data/ (licence-clean files, listed in tests/data/SOURCES.md):
//    always there, so a fresh clone passes `npm test`.
//  - The extended corpus: $JOINTFIT_DATA if set, else ../shared/data beside the checkout.
//    Optional: a test that needs a file found in neither skips itself, visibly (the reason
//    names the file), and scripts/test.sh counts and names the skipped tests.
//
// Use JOINTFIT_REQUIRE_DATA(path, "c3d/right_hip.c3d") at the top of a test body: it declares
// `path` and skips the test when the file is absent (in neither corpus). Never use a read result after a
// non-fatal check: ASSERT_* before use.
#pragma once
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <dirent.h>

#include <algorithm>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "readers/recording.h"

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

/// Reads a whole file; a fatal failure when it is missing or empty. Use it as
/// ASSERT_NO_FATAL_FAILURE(loadBytesOrFail(path, &bytes)).
inline void loadBytesOrFail(const std::string& path, std::vector<std::uint8_t>* out) {
  ASSERT_FALSE(path.empty()) << "no path (a file in neither corpus)";
  *out = loadBytes(path);
  ASSERT_FALSE(out->empty()) << "cannot read " << path << " (missing or empty)";
}

/// Names of the regular files in `subdir` ("c3d") of the bundled corpus and, when present, of
/// the extended corpus (the union, sorted). For "every file in the folder" loops.
/// Reads a real file (bundled, or the extended corpus's) as a trial. On failure an empty trial
/// and a test failure; callers ASSERT on the trial's shape before using it.
inline jointfit::Trial readDataTrial(const std::string& relative) {
  const std::string path = dataPath(relative);
  const auto bytes = path.empty() ? std::vector<std::uint8_t>() : loadBytes(path);
  if (bytes.empty()) {
    ADD_FAILURE() << "cannot read " << relative;
    return jointfit::Trial();
  }
  const jointfit::ReadOutcome r = jointfit::readAny(bytes.data(), bytes.size(), relative);
  if (!r.ok) {
    ADD_FAILURE() << relative << ": " << r.error.message;
    return jointfit::Trial();
  }
  return r.recording.trial;
}

inline std::vector<std::string> listData(const std::string& subdir) {
  std::set<std::string> names;
  for (const std::string& root : {bundledDir(), extendedDir()}) {
    if (root.empty()) continue;
    const std::string dir = root + "/" + subdir;
    if (DIR* d = opendir(dir.c_str())) {
      while (dirent* e = readdir(d))
        if (e->d_name[0] != '.' && isFile(dir + "/" + e->d_name)) names.insert(e->d_name);
      closedir(d);
    }
  }
  return std::vector<std::string>(names.begin(), names.end());
}

/// Splits `relatives` into the files found (relative name, path) and those in neither corpus.
/// A loop over a list runs on the found ones and then JOINTFIT_SKIP_IF_MISSING(missing).
struct DataFiles {
  std::vector<std::pair<std::string, std::string>> found;
  std::vector<std::string> missing;
};
inline DataFiles findData(const std::vector<std::string>& relatives) {
  DataFiles out;
  for (const auto& r : relatives) {
    const std::string p = dataPath(r);
    if (p.empty()) out.missing.push_back(r);
    else out.found.emplace_back(r, p);
  }
  return out;
}
inline std::string joinNames(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace jointfit_test

namespace jointfit_test {
/// Records why a test skips as its "skip_reason" property (GoogleTest 1.12's JSON report has no
/// skip messages; scripts/test.sh prints this property). Returns true, for use in a condition.
inline bool recordSkip(const std::string& reason) {
  ::testing::Test::RecordProperty("skip_reason", reason);
  return true;
}
}  // namespace jointfit_test

/// Declares `var` = the path of `relative`, or skips the current test when the file is in
/// neither corpus.
#define JOINTFIT_REQUIRE_DATA(var, relative)                                                    \
  const std::string var = ::jointfit_test::dataPath(relative);                                 \
  if (var.empty() && ::jointfit_test::recordSkip(std::string("needs the extended corpus: ") + (relative))) \
  GTEST_SKIP() << "needs the extended corpus: " << (relative)

/// After a loop over the files found by findData: skips (visibly, naming them) when some were in
/// neither corpus, so a partly checked list is reported as skipped, not as passed.
#define JOINTFIT_SKIP_IF_MISSING(missing)                                                       \
  if (!(missing).empty() &&                                                                    \
      ::jointfit_test::recordSkip("needs the extended corpus: " + ::jointfit_test::joinNames(missing))) \
  GTEST_SKIP() << "needs the extended corpus: " << ::jointfit_test::joinNames(missing)
