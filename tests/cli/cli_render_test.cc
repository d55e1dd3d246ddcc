// posebridge render: both ways to name a pose draw the same image, and bad
// options and inputs get clear errors without touching the output.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/common.h"
#include "core/io/file.h"
#include "core/skeleton/default_humanoid.h"
#include "gui/image.h"
#include "tests/helpers/run_cli.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

using testing::RunCli;
using testing::RunResult;

const std::string kAnvil = testing::SourcePath("examples/gestures.anvil");

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

gui::Image Load(const std::string& path) {
  auto image = gui::LoadPng(path);
  EXPECT_TRUE(image.has_value()) << image.error().ToString();
  return image.value_or(gui::Image());
}

TEST(CliRender, AnElementAtATimeDrawsWhatItsSampledPoseLineDraws) {
  const std::string dir = testing::TempDir("cli-render");
  RunResult r =
      RunCli({"sample", kAnvil, "--track", "gesture", "--element", "0", "--fps", "25", "--jsonl"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_GT(lines.size(), 10u);
  const size_t k = lines.size() / 2;  // a frame between keys
  const auto line = nlohmann::json::parse(lines[k]);
  const double t = line["t"].get<double>();
  ASSERT_TRUE(WriteFileAtomic(dir + "/pose.jsonl", lines[k] + "\n").has_value());
  std::string all;
  for (const std::string& l : lines) all += l + "\n";
  ASSERT_TRUE(WriteFileAtomic(dir + "/all.jsonl", all).has_value());

  std::ostringstream time;
  time.precision(17);
  time << t;
  r = RunCli({"render", kAnvil, "--track", "gesture", "--element", "0", "--time", time.str(),
              "--size", "320x240", "-o", dir + "/at.png"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCli(
      {"render", "--pose", dir + "/pose.jsonl", "--size", "320x240", "-o", dir + "/pose.png"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCli({"render", "--pose", dir + "/all.jsonl", "--line", std::to_string(k + 1), "--size",
              "320x240", "-o", dir + "/line.png"});
  ASSERT_EQ(r.code, 0) << r.err;
  const gui::Image at = Load(dir + "/at.png");
  EXPECT_EQ(at.width, 320);
  EXPECT_EQ(at.height, 240);
  EXPECT_EQ(at.rgba, Load(dir + "/pose.png").rgba);
  EXPECT_EQ(at.rgba, Load(dir + "/line.png").rgba);
  // Another frame is another image; the default size is 800 x 600.
  r = RunCli(
      {"render", "--pose", dir + "/all.jsonl", "--size", "320x240", "-o", dir + "/first.png"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(at.rgba, Load(dir + "/first.png").rgba);
  r = RunCli(
      {"render", "--pose", dir + "/pose.jsonl", "--view", "side", "-o", dir + "/deep/er/side.png"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Load(dir + "/deep/er/side.png").width, 800);
}

TEST(CliRender, UsageErrorsExitTwo) {
  const std::string dir = testing::TempDir("cli-render-usage");
  const std::string out = dir + "/x.png";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"render", "--pose", "p.jsonl"}, "needs -o"},
      {{"render", "-o", out}, "either an annotation"},
      {{"render", kAnvil, "--pose", "p.jsonl", "-o", out}, "either an annotation"},
      {{"render", kAnvil, "--track", "gesture", "--element", "0", "-o", out}, "needs --time"},
      {{"render", "--pose", "p.jsonl", "--time", "1", "-o", out}, "--pose takes no"},
      {{"render", kAnvil, "--track", "gesture", "--element", "0", "--time", "1", "--line", "2",
        "-o", out},
       "--line goes with --pose"},
      {{"render", "--pose", "p.jsonl", "--view", "back", "-o", out}, "unknown view 'back'"},
      {{"render", "--pose", "p.jsonl", "--size", "0x10", "-o", out}, "1 to 8192"},
      {{"render", "--pose", "p.jsonl", "--size", "800", "-o", out}, "WIDTHxHEIGHT"},
      {{"render", "--pose", "p.jsonl", "--size", "99999999999x2", "-o", out}, "1 to 8192"},
      {{"render", "--pose", "p.jsonl", "--size", "8x-2", "-o", out}, "WIDTHxHEIGHT"},
      {{"render", "--pose", "p.jsonl", "--line", "0", "-o", out}, "--line counts from 1"},
      {{"render", kAnvil, "--element", "0", "--time", "1", "-o", out}, "--track T"},
  };
  for (const auto& [argv, message] : cases) {
    const RunResult r = RunCli(argv);
    EXPECT_EQ(r.code, 2) << argv.back() << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(RunCli({"render", "--help"}).code, 0);
}

TEST(CliRender, BadPoseFilesNameTheFileAndLineAndKeepTheOldImage) {
  const std::string dir = testing::TempDir("cli-render-bad");
  const std::string out = dir + "/keep.png";
  ASSERT_TRUE(gui::SavePng(out, gui::Image(4, 4, gui::Rgba{1, 2, 3, 255})).has_value());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{\"joints\":{}}\nnot json\n", ":2: not a JSON object"},
      {"{\"joints\":{\"tail\":[1,0,0,0]}}\n", ":1: joint 'tail' is not in the skeleton"},
      {"{\"joints\":{\"l_elbow\":[1,0,0]}}\n", ":1: joint 'l_elbow': want [w,x,y,z]"},
      {"{\"joints\":{\"l_elbow\":[0,0,0,0]}}\n", ":1: joint 'l_elbow': a zero rotation"},
      {"{\"t\":0}\n", ":1: the line has no \"joints\" object"},
      {"{\"joints\":{},\"positions\":{\"pelvis_root\":[0,\"a\",0]}}\n",
       ":1: position of 'pelvis_root': want [x,y,z]"},
  };
  int n = 0;
  for (const auto& [text, message] : cases) {
    const std::string pose = dir + "/p" + std::to_string(n++) + ".jsonl";
    ASSERT_TRUE(WriteFileAtomic(pose, text).has_value());
    const RunResult r = RunCli({"render", "--pose", pose, "--line",
                                text.find("not json") != std::string::npos ? "2" : "1", "-o", out});
    EXPECT_EQ(r.code, 1) << text;
    EXPECT_NE(r.err.find(pose + message), std::string::npos) << r.err;
  }
  RunResult r = RunCli({"render", "--pose", dir + "/p0.jsonl", "--line", "5", "-o", out});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("has 2 line(s); --line 5 is past its end"), std::string::npos) << r.err;
  r = RunCli({"render", "--pose", dir + "/none.jsonl", "-o", out});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(dir + "/none.jsonl"), std::string::npos) << r.err;
  r = RunCli({"render", kAnvil, "--track", "nope", "--element", "0", "--time", "1", "-o", out});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("nope"), std::string::npos) << r.err;
  EXPECT_EQ(Load(out).width, 4);  // untouched
}

TEST(ParsePoseLine, NormalisesAnyNonZeroQuaternionAndBoundsTheRoot) {
  const Skeleton s = DefaultHumanoid();
  const int elbow = *s.FindJoint("l_elbow");
  // Components that would over- or underflow a plain norm.
  auto big = cli::ParsePoseLine(R"({"joints":{"l_elbow":[1e200,1e200,0,0]}})", s);
  ASSERT_TRUE(big.has_value()) << big.error().message;
  EXPECT_NEAR(big->local_rotations[static_cast<size_t>(elbow)].w(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(big->local_rotations[static_cast<size_t>(elbow)].x(), std::sqrt(0.5), 1e-15);
  auto tiny = cli::ParsePoseLine(R"({"joints":{"l_elbow":[1e-170,0,0,0]}})", s);
  ASSERT_TRUE(tiny.has_value()) << tiny.error().message;
  EXPECT_EQ(tiny->local_rotations[static_cast<size_t>(elbow)].w(), 1.0);
  // Joints the line leaves out keep their rest rotation; integers are numbers.
  auto rest = cli::ParsePoseLine(
      R"({"joints":{"l_elbow":[1,0,0,0]},"positions":{"pelvis_root":[0,1,2]}})", s);
  ASSERT_TRUE(rest.has_value()) << rest.error().message;
  EXPECT_EQ(rest->root_translation_m, Vec3(0, 1, 2));
  EXPECT_EQ(rest->local_rotations, Pose::Rest(s).local_rotations);
  auto far = cli::ParsePoseLine(R"({"joints":{},"positions":{"pelvis_root":[2e6,0,0]}})", s);
  ASSERT_FALSE(far.has_value());
  EXPECT_EQ(far.error().message, "position of 'pelvis_root' is beyond 1000000 m of the origin");
  auto zero = cli::ParsePoseLine(R"({"joints":{"l_elbow":[0,0,0,0]}})", s);
  ASSERT_FALSE(zero.has_value());
  EXPECT_EQ(zero.error().message, "joint 'l_elbow': a zero rotation");
}

TEST(CliRender, AColladaSkeletonBringsItsMeshesUnlessToldNot) {
  const std::string dir = testing::TempDir("cli-render-meshes");
  const std::string puppet = testing::SourcePath("tests/data/render/wooden-puppet.dae");
  ASSERT_TRUE(WriteFileAtomic(dir + "/rest.jsonl", "{\"joints\":{}}\n").has_value());
  RunResult r = RunCli({"render", "--pose", dir + "/rest.jsonl", "--skeleton", puppet, "--size",
                        "200x200", "-o", dir + "/with.png"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  r = RunCli({"render", "--pose", dir + "/rest.jsonl", "--skeleton", puppet, "--no-meshes",
              "--size", "200x200", "-o", dir + "/without.png"});
  ASSERT_EQ(r.code, 0) << r.err;
  const gui::Image with = Load(dir + "/with.png"), without = Load(dir + "/without.png");
  auto d = gui::CompareImages(with, without, 8);
  ASSERT_TRUE(d.has_value());
  EXPECT_GT(d->share_over_tolerance, 0.02);  // the squares
  // Meshes that do not read cost the meshes only, with a note that says
  // where: the skeleton reads without the geometry library.
  std::string broken = *ReadFile(puppet);
  const size_t at = broken.find("<p>0 1 2 0 2 3</p>");
  ASSERT_NE(at, std::string::npos);
  broken.replace(at, 18, "<p>0 1 2 0 2 9</p>");
  ASSERT_TRUE(WriteFileAtomic(dir + "/broken.dae", broken).has_value());
  r = RunCli({"render", "--pose", dir + "/rest.jsonl", "--skeleton", dir + "/broken.dae", "--size",
              "200x200", "-o", dir + "/broken.png"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find(dir + "/broken.dae:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("drawing the skeleton without meshes"), std::string::npos) << r.err;
  EXPECT_EQ(Load(dir + "/broken.png").rgba, without.rgba);
}

}  // namespace
}  // namespace pb
