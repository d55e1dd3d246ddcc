// The acceptance path, through the command line: capture from the
// bundled session, export COLLADA, and check that Blender 3.4 puts every
// joint where `posebridge sample` says it is, at every key and between keys.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli/cli.h"
#include "core/io/file.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

int Cli(std::vector<std::string> argv, std::string* out) {
  std::ostringstream o, e;
  const int code = cli::Run(argv, o, e);
  *out = o.str();
  if (code != 0) ADD_FAILURE() << argv[0] << ": " << e.str();
  return code;
}

TEST(CliBlender, JointsSitWherePosebridgeSampleSaysWithinATenthOfAMillimetre) {
  const std::string blender = testing::FindOnPath("blender");
  if (blender.empty()) GTEST_SKIP() << "blender is not installed (apt-get install blender)";
  const std::string dir = testing::TempDir("cli-blender");
  std::string out;
  ASSERT_EQ(Cli({"capture", "--replay", testing::SourcePath("examples/virtual-puppet-wave.hid"),
                 "-o", dir + "/wave.anvil"}, &out), 0);
  ASSERT_EQ(Cli({"export", dir + "/wave.anvil", "--track", "gesture", "--element", "0",
                 "--collada", dir + "/wave.dae", "--fps", "25"}, &out), 0);
  std::string lines;
  ASSERT_EQ(Cli({"sample", dir + "/wave.anvil", "--track", "gesture", "--element", "0", "--fps",
                 "25", "--jsonl"}, &lines), 0);
  std::vector<nlohmann::json> samples;
  std::istringstream in(lines);
  for (std::string l; std::getline(in, l);) samples.push_back(nlohmann::json::parse(l));
  ASSERT_GT(samples.size(), 50u);

  nlohmann::json request;
  request["dae"] = dir + "/wave.dae";
  request["fps"] = 25.0;
  request["times_s"] = nlohmann::json::array();
  for (const auto& s : samples) request["times_s"].push_back(s["t"]);
  ASSERT_TRUE(WriteFileAtomic(dir + "/request.json", request.dump()));
  const std::string command =
      "'" + blender + "' -b --factory-startup --python-exit-code 3 --python '" +
      testing::SourcePath("tests/scripts/blender_joint_positions.py") + "' -- '" + dir +
      "/request.json' '" + dir + "/result.json' > '" + dir + "/blender.log' 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << ReadFile(dir + "/blender.log").value_or("");
  const auto result = nlohmann::json::parse(*ReadFile(dir + "/result.json"));
  ASSERT_EQ(result["samples"].size(), samples.size());

  double worst_m = 0.0;
  size_t compared = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    const auto& heads = result["samples"][i]["heads"];
    for (const auto& [joint, p] : samples[i]["positions"].items()) {
      ASSERT_TRUE(heads.contains(joint)) << "Blender has no bone " << joint;
      // Blender is Z up: posebridge (x, y, z) is Blender (x, -z, y).
      const auto& b = heads[joint];
      const double dx = b[0].get<double>() - p[0].get<double>();
      const double dy = b[2].get<double>() - p[1].get<double>();
      const double dz = -b[1].get<double>() - p[2].get<double>();
      worst_m = std::max(worst_m, std::sqrt(dx * dx + dy * dy + dz * dz));
      ++compared;
    }
  }
  EXPECT_EQ(compared, samples.size() * 17);
  EXPECT_LT(worst_m, 1e-4) << "worst joint distance " << worst_m << " m";
  char worst[32];
  std::snprintf(worst, sizeof worst, "%.3g", worst_m);
  RecordProperty("worst_joint_distance_m", worst);
}

}  // namespace
}  // namespace pb
