#include "core/io/file.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "tests/helpers/test_data.h"

namespace pb {
namespace {

TEST(WriteFileAtomic, WritesAndReplacesWholeFiles) {
  const std::string dir = testing::TempDir("atomic");
  const std::string path = dir + "/out.txt";
  ASSERT_TRUE(WriteFileAtomic(path, "first").has_value());
  ASSERT_TRUE(WriteFileAtomic(path, "second").has_value());
  EXPECT_EQ(*ReadFile(path), "second");
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1) << "no temporary file is left behind";
}

TEST(WriteFileAtomic, FailsClearlyInAMissingDirectory) {
  auto r = WriteFileAtomic("/nonexistent-dir/x/out.txt", "x");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_EQ(r.error().file, "/nonexistent-dir/x/out.txt");
}

TEST(ReadFile, ReportsMissingFiles) {
  auto r = ReadFile("/nonexistent-file.anvil");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(r.error().ToString(), "/nonexistent-file.anvil: no such file");
}

}  // namespace
}  // namespace pb
