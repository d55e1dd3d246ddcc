// The posebridge command with a DIY encoder board: --mapping and the One
// Euro filter flags of replay, capture and record, in-process through Run().
#include <gtest/gtest.h>

#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli/cli.h"
#include "core/formats/anvil_annotation.h"
#include "core/io/file.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/as5600_board.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"
#include "tests/helpers/run_cli.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
using testing::kAs5600StepRad;

using testing::RunCli;
using testing::RunResult;

Quat JsonQuat(const nlohmann::json& j) {
  return QuatFromWxyz(j[0].get<double>(), j[1].get<double>(), j[2].get<double>(),
                      j[3].get<double>());
}

const std::string kMap = testing::SourcePath("examples/as5600-six-axis.map");
const std::string kBoard = testing::SourcePath("examples/as5600-six-axis.hid");

std::string Write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  EXPECT_TRUE(WriteFileAtomic(path, text).has_value());
  return path;
}

TEST(CliMapping, ReplayPrintsTheBoardsPosesWithinOneEncoderStep) {
  const RunResult r =
      RunCli({"replay", kBoard, "--mapping", kMap, "--fast", "--jsonl", "--no-filter"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream in(r.out);
  std::vector<nlohmann::json> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(nlohmann::json::parse(l));
  ASSERT_EQ(lines.size(), 301u);
  const auto& held = lines[200];
  EXPECT_DOUBLE_EQ(held["t"].get<double>(), 2.0);
  const auto deg = testing::As5600ScriptDeg(2.0);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), deg[3] * kDeg), JsonQuat(held["joints"]["l_elbow"]),
                   kAs5600StepRad);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitZ(), deg[0] * kDeg) *
                       AxisAngle(Vec3::UnitY(), deg[1] * kDeg) *
                       AxisAngle(Vec3::UnitX(), deg[2] * kDeg),
                   JsonQuat(held["joints"]["l_shoulder"]), 3 * kAs5600StepRad);
  EXPECT_QUAT_NEAR(
      AxisAngle(Vec3::UnitY(), deg[4] * kDeg) * AxisAngle(Vec3::UnitX(), deg[5] * kDeg),
      JsonQuat(held["joints"]["l_wrist"]), 2 * kAs5600StepRad);
  EXPECT_QUAT_NEAR(Quat::Identity(), JsonQuat(held["joints"]["r_elbow"]), 1e-12);
  // At rest the wrist shows the file's 5 degree offset.
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), 5 * kDeg), JsonQuat(lines[0]["joints"]["l_wrist"]),
                   kAs5600StepRad);
}

TEST(CliMapping, TheSummarySaysWhetherTheFilterRan) {
  const RunResult mapped = RunCli({"replay", kBoard, "--mapping", kMap, "--fast"});
  ASSERT_EQ(mapped.code, 0) << mapped.err;
  EXPECT_NE(mapped.out.find("301 poses"), std::string::npos) << mapped.out;
  EXPECT_NE(mapped.out.find("1 capture presses"), std::string::npos) << mapped.out;
  EXPECT_NE(mapped.out.find("no faults"), std::string::npos) << mapped.out;
  EXPECT_NE(mapped.out.find("One Euro filter on"), std::string::npos) << "on for mapped boards";

  const RunResult off = RunCli({"replay", kBoard, "--mapping", kMap, "--fast", "--no-filter"});
  ASSERT_EQ(off.code, 0) << off.err;
  EXPECT_EQ(off.out.find("filter on"), std::string::npos) << off.out;

  const std::string wave = testing::SourcePath("examples/virtual-puppet-wave.hid");
  const RunResult profile = RunCli({"replay", wave, "--fast"});
  ASSERT_EQ(profile.code, 0) << profile.err;
  EXPECT_EQ(profile.out.find("filter on"), std::string::npos) << "profile replays stay exact";
  const RunResult forced = RunCli({"replay", wave, "--fast", "--filter-beta", "2"});
  ASSERT_EQ(forced.code, 0) << forced.err;
  EXPECT_NE(forced.out.find("One Euro filter on"), std::string::npos)
      << "--filter-* implies --filter";
}

TEST(CliMapping, CaptureTakesTheKeyPoseWhenTheBoardsButtonIsPressed) {
  const std::string dir = testing::TempDir("cli-mapping-capture");
  const RunResult r = RunCli({"capture", "--replay", kBoard, "--mapping", kMap, "-o",
                              dir + "/arm.anvil", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(r.out);
  ASSERT_EQ(report["keys"].size(), 1u);
  EXPECT_NEAR(report["keys"][0]["t"].get<double>(), testing::kAs5600CaptureAtS, 1e-9);
  const Skeleton skel = DefaultHumanoid();
  auto doc = AnvilAnnotation::Load(dir + "/arm.anvil");
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  auto keys = doc->ReadKeyPoses(skel, "gesture", 0);
  ASSERT_TRUE(keys.has_value()) << keys.error().ToString();
  ASSERT_EQ(keys->size(), 1u);
  // Filtered (the default for a mapped board), yet settled by then.
  EXPECT_QUAT_NEAR(
      AxisAngle(Vec3::UnitX(), -90 * kDeg),
      keys->keys()[0].pose.local_rotations[static_cast<size_t>(*skel.FindJoint("l_elbow"))],
      kAs5600StepRad);
}

TEST(CliMapping, RecordCopiesTheBoardsRawReports) {
  const std::string dir = testing::TempDir("cli-mapping-record");
  const RunResult r =
      RunCli({"record", "--device", kBoard, "--mapping", kMap, "-o", dir + "/copy.hid"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("301 reports"), std::string::npos) << r.out;
  EXPECT_EQ(*ReadFile(dir + "/copy.hid"), *ReadFile(kBoard));
}

TEST(CliMapping, ErrorsNameTheMappingFileLineAndColumn) {
  const std::string dir = testing::TempDir("cli-mapping-errors");
  std::string text = *ReadFile(kMap);
  const size_t at = text.find("joint = l_elbow");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 15, "joint = l_elbw");
  const std::string typo = Write(dir, "typo.map", text);
  int64_t line = 1;
  for (size_t i = 0; i < at; ++i) line += text[i] == '\n';
  const RunResult r = RunCli({"replay", kBoard, "--mapping", typo, "--fast"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(typo + ":" + std::to_string(line) + ":9: unknown joint 'l_elbw'"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("did you mean 'l_elbow'"), std::string::npos) << r.err;

  const std::string bad = Write(dir, "bad.map", "version = 1\n[axis]\nusage = generic-desktop:q\n");
  const RunResult p =
      RunCli({"capture", "--replay", kBoard, "--mapping", bad, "-o", dir + "/x.anvil"});
  EXPECT_EQ(p.code, 1);
  EXPECT_NE(p.err.find(bad + ":3:25: unknown usage 'q'"), std::string::npos) << p.err;
}

TEST(CliMapping, UsageErrors) {
  struct Case {
    std::vector<std::string> argv;
    int code;
    std::string err_part;
  };
  const std::vector<Case> cases = {
      {{"replay", kBoard, "--fast"}, 1, "needs a mapping file"},
      {{"replay", kBoard, "--mapping", kMap, "--no-filter", "--filter-beta", "2"},
       2,
       "--no-filter excludes"},
      {{"replay", kBoard, "--mapping", kMap, "--no-filter", "--filter"}, 2, "--no-filter excludes"},
      {{"replay", kBoard, "--mapping", kMap, "--filter-min-cutoff", "0"},
       2,
       "min_cutoff_hz must be > 0"},
      {{"replay", kBoard, "--mapping", kMap, "--filter-beta", "fast"}, 2, "--filter-beta"},
      {{"replay", kBoard, "--mapping", "/no/such.map"}, 1, "/no/such.map: no such file"},
      {{"capture", "--mapping", kMap, "-o", "/tmp/unused.anvil"}, 1, "speaks the puppet profile"},
  };
  for (const Case& c : cases) {
    const RunResult r = RunCli(c.argv);
    EXPECT_EQ(r.code, c.code) << c.argv[0] << " " << r.err;
    EXPECT_NE(r.err.find(c.err_part), std::string::npos) << r.err << "\nwanted: " << c.err_part;
  }
}

TEST(CliMapping, HelpDocumentsTheOptions) {
  for (const char* cmd : {"replay", "capture", "record"}) {
    const RunResult r = RunCli({cmd, "--help"});
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.out.find("--mapping"), std::string::npos) << cmd;
  }
  const RunResult r = RunCli({"replay", "--help"});
  EXPECT_NE(r.out.find("--no-filter"), std::string::npos);
}

}  // namespace
}  // namespace pb
