// One list of error codes (util/error_codes.h): every result status and every code the core's
// readers and the binding write is in it, and "internal" stays reserved for traps.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "util/error_codes.h"
#include "util/status.h"

namespace jointfit {
namespace {

std::set<std::string> listed() {
  std::set<std::string> s;
  for (const ErrorCodeInfo& e : kErrorCodes) s.insert(e.code);
  return s;
}

TEST(ErrorCodes, AreUniqueAndEachHasAMeaning) {
  EXPECT_EQ(listed().size(), sizeof kErrorCodes / sizeof kErrorCodes[0]);
  for (const ErrorCodeInfo& e : kErrorCodes) EXPECT_GT(std::string(e.meaning).size(), 10u) << e.code;
  EXPECT_TRUE(isErrorCode("no-rotation"));
  EXPECT_FALSE(isErrorCode("no-rotatio"));
  EXPECT_FALSE(isErrorCode("no-rotation "));
}

TEST(ErrorCodes, ListEveryResultStatus) {
  for (int s = 0; s <= static_cast<int>(Status::NotConverged); ++s) {
    const char* code = statusCode(static_cast<Status>(s));
    EXPECT_TRUE(isErrorCode(code)) << code;
  }
}

// Every literal code in the core's and the binding's sources: fail("..."), error("..."),
// ReadError codes compared with ==. A new code must be added to the list to pass.
TEST(ErrorCodes, ListEveryCodeTheCoreAndTheBindingWrite) {
  const std::filesystem::path root = std::filesystem::path(JOINTFIT_SOURCE_DIR) / "wasm";
  const std::regex call(R"re(\b(?:fail|error|failure|failWith|exportFailure)\("([a-z][a-z0-9-]*)")re"), compare(R"re(code == "([a-z][a-z0-9-]*)")re");
  const std::set<std::string> codes = listed();
  int seen = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".cpp" && ext != ".h") continue;
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    const std::string s = text.str();
    for (const std::regex* re : {&call, &compare})
      for (std::sregex_iterator it(s.begin(), s.end(), *re), end; it != end; ++it) {
        ++seen;
        const std::string code = (*it)[1];
        EXPECT_TRUE(codes.count(code)) << code << " in " << entry.path();
        EXPECT_NE(code, "internal") << "internal is reserved for traps; " << entry.path();
      }
  }
  EXPECT_GT(seen, 20);  // the scan found the readers' and the binding's codes
}

}  // namespace
}  // namespace jointfit
