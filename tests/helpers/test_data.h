// tests/helpers/test_data.h: where test inputs live.
//
// SourcePath("examples/...") is inside this repository. SharedDataPath("...")
// is under ../shared/data (third-party files, never copied here); tests that
// need it call PB_REQUIRE_SHARED_DATA, which skips with a visible message
// when the folder is absent so a newcomer's clone still passes.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

namespace pb::testing {

inline std::string SourcePath(const std::string& relative) {
  return std::string(PB_SOURCE_DIR) + "/" + relative;
}

inline std::string SharedDataPath(const std::string& relative) {
  return std::string(PB_SHARED_DATA) + "/" + relative;
}

// A fresh, empty directory for one test's outputs.
inline std::string TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("posebridge-test-" + name + "-" +
                    std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

// The full path of `program` in a directory of $PATH, or "" when it is not
// installed (tests of external programs skip with a message then).
inline std::string FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return "";
  std::istringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    std::error_code ec;
    const std::string candidate = dir + "/" + program;
    if (!dir.empty() && std::filesystem::exists(candidate, ec)) return candidate;
  }
  return "";
}

}  // namespace pb::testing

#define PB_REQUIRE_SHARED_DATA(relative)                                     \
  do {                                                                       \
    if (!std::filesystem::exists(::pb::testing::SharedDataPath(relative))) { \
      GTEST_SKIP() << "shared data not found: "                             \
                   << ::pb::testing::SharedDataPath(relative)                \
                   << " (conformance test skipped)";                         \
    }                                                                        \
  } while (0)
