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
#include <system_error>
#include <vector>

#include <unistd.h>

namespace pb::testing {

inline std::string SourcePath(const std::string& relative) {
  return std::string(PB_SOURCE_DIR) + "/" + relative;
}

inline std::string SharedDataPath(const std::string& relative) {
  return std::string(PB_SHARED_DATA) + "/" + relative;
}

// The directories TempDir made in this process. They are removed at exit
// when every test passed, and kept for a look when one failed.
class TempDirs {
 public:
  static TempDirs& Get() {
    static TempDirs dirs;
    return dirs;
  }
  void Add(const std::filesystem::path& dir) { dirs_.push_back(dir); }
  ~TempDirs() {
    const ::testing::UnitTest* unit = ::testing::UnitTest::GetInstance();
    if (unit == nullptr || !unit->Passed()) return;
    for (const std::filesystem::path& dir : dirs_) {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  }

 private:
  TempDirs() = default;
  std::vector<std::filesystem::path> dirs_;
};

// A fresh, empty directory for one test's outputs. The name carries the
// process id: ctest runs the tests of one fixture in parallel processes, and
// each must have its own directory (a shared one was emptied under a
// neighbour's feet).
inline std::string TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("posebridge-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  TempDirs::Get().Add(dir);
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
