// `posebridge complexity`, and `posebridge sample --interpolation`, end to
// end through Run(): the numbers are the library's (pose_complexity.h) for
// the same keys, and a motion with a closed-form path gives its value.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/cli.h"
#include "core/animation/interpolation.h"
#include "core/animation/pose_complexity.h"
#include "core/formats/anvil_annotation.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"
#include "tests/helpers/run_cli.h"

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;

using testing::RunCli;
using testing::RunResult;

const std::string kGestures = testing::SourcePath("examples/gestures.anvil");

// An annotation with element 0: the left elbow bending by 90 degrees over 1 s;
// element 1: one key (the elbow bent by 1 rad); element 2: no pose attribute.
std::string WriteBendAnnotation(const std::string& dir) {
  const Skeleton skel = DefaultHumanoid();
  const auto elbow = static_cast<size_t>(*skel.FindJoint("l_elbow"));
  AnvilAnnotation doc = AnvilAnnotation::Create("spec.xml", "video.mp4");
  EXPECT_TRUE(doc.AddElement("gesture", 0, 1.0, 2.0).has_value());
  EXPECT_TRUE(doc.AddElement("gesture", 1, 3.0, 4.0).has_value());
  EXPECT_TRUE(doc.AddElement("gesture", 2, 5.0, 6.0).has_value());
  KeyPoseTrack bend, one;
  KeyPose a{1.0, 25, Pose::Rest(skel)}, b{2.0, 50, Pose::Rest(skel)}, c{3.5, 88, Pose::Rest(skel)};
  b.pose.local_rotations[elbow] = AxisAngle(Vec3::UnitX(), -kPi / 2);
  c.pose.local_rotations[elbow] = AxisAngle(Vec3::UnitX(), -1.0);
  EXPECT_TRUE(bend.Insert(skel, a) && bend.Insert(skel, b) && one.Insert(skel, c));
  EXPECT_TRUE(doc.WriteKeyPoses(skel, "gesture", 0, bend).has_value());
  EXPECT_TRUE(doc.WriteKeyPoses(skel, "gesture", 1, one).has_value());
  const std::string path = dir + "/bend.anvil";
  EXPECT_TRUE(doc.Save(path).has_value());
  return path;
}

TEST(CliComplexity, ScoresEveryElementOfTheTrackAsTheLibraryDoes) {
  const RunResult r = RunCli({"complexity", kGestures, "--track", "gesture", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["interpolation"], "slerp");
  const Skeleton skel = DefaultHumanoid();
  auto doc = AnvilAnnotation::Load(kGestures);
  ASSERT_TRUE(doc.has_value());
  size_t with_poses = 0;
  for (const AnvilTrackInfo& t : doc->Tracks()) {
    if (t.name != "gesture") continue;
    for (const AnvilElementInfo& e : t.elements) {
      auto keys = doc->ReadKeyPoses(skel, "gesture", e.index);
      if (!keys || keys->empty()) continue;
      ASSERT_LT(with_poses, j["elements"].size());
      const auto& el = j["elements"][with_poses++];
      EXPECT_EQ(el["index"].get<int64_t>(), e.index);
      EXPECT_EQ(el["keys"].get<size_t>(), keys->size());
      auto c = MeasureComplexity(skel, *keys);
      ASSERT_TRUE(c.has_value());
      EXPECT_DOUBLE_EQ(el["K"].get<double>(), c->k);
      EXPECT_DOUBLE_EQ(el["T_m"].get<double>(), c->t_m);
      EXPECT_DOUBLE_EQ(el["R_rad"].get<double>(), c->r_rad);
      EXPECT_EQ(el["effectors_moved"].get<int>(), c->effectors_moved);
      EXPECT_EQ(el["joints_changed"].get<int>(), c->joints_changed);
      EXPECT_EQ(el["effector_paths_m"].size(), 4u);
      EXPECT_EQ(el["joint_angles_rad"].size(), 16u);
      EXPECT_GT(c->k, 0.0) << "the example's gestures move";
    }
  }
  EXPECT_GE(with_poses, 2u);
  EXPECT_EQ(j["elements"].size(), with_poses);
}

TEST(CliComplexity, AnElbowBendScoresItsArcAndItsAngle) {
  const std::string dir = testing::TempDir("cli-complexity");
  const std::string path = WriteBendAnnotation(dir);
  const RunResult r = RunCli({"complexity", path, "--track", "gesture", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["elements"].size(), 2u);
  // Element 0: only l_arm's effector moves, on a quarter circle about the
  // elbow; only the elbow turns, by pi/2.
  const Skeleton skel = DefaultHumanoid();
  std::vector<Transform> m(static_cast<size_t>(skel.num_joints()));
  ASSERT_TRUE(LocalToModel(skel, Pose::Rest(skel), m));
  const Vec3 effector = m[7].Apply(skel.FindChain("l_arm")->effector_offset_m);
  const double arc = (kPi / 2) * (effector - m[6].translation_m).norm();
  const auto& bend = j["elements"][0];
  EXPECT_NEAR(bend["effector_paths_m"]["l_arm"].get<double>(), arc, 3e-6 * arc);
  EXPECT_NEAR(bend["T_m"].get<double>(), arc / 4 * 1, 3e-6 * arc);
  EXPECT_NEAR(bend["R_rad"].get<double>(), (kPi / 2) / 16 * 1, 1e-12);
  EXPECT_EQ(bend["effectors_moved"], 1);
  EXPECT_EQ(bend["joints_changed"], 1);
  EXPECT_EQ(bend["start_s"], 1.0);
  // Element 1 has one key: no motion, unless scored from rest.
  EXPECT_NEAR(j["elements"][1]["K"].get<double>(), 0.0, 1e-12);
  ASSERT_EQ(j["skipped"].size(), 1u);
  EXPECT_EQ(j["skipped"][0]["index"], 2);
  const RunResult rest =
      RunCli({"complexity", path, "--track", "gesture", "--element", "1", "--from-rest", "--json"});
  ASSERT_EQ(rest.code, 0) << rest.err;
  const auto jr = nlohmann::json::parse(rest.out);
  ASSERT_EQ(jr["elements"].size(), 1u);
  EXPECT_NEAR(jr["elements"][0]["R_rad"].get<double>(), 1.0 / 16, 1e-12);
  EXPECT_TRUE(jr["from_rest"].get<bool>());
  // The table says the same.
  const RunResult text = RunCli({"complexity", path, "--track", "gesture"});
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("element  keys         K"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("element 2 skipped: no pose attribute"), std::string::npos) << text.out;
  char k[32];
  std::snprintf(k, sizeof k, "%8.4f", bend["K"].get<double>());
  EXPECT_NE(text.out.find(k), std::string::npos) << text.out;
}

TEST(CliComplexity, TheInterpolatorChangesTheMotionItScores) {
  // Element 0 of the example has three keys: the spline's path differs.
  const RunResult slerp =
      RunCli({"complexity", kGestures, "--track", "gesture", "--element", "0", "--json"});
  const RunResult spline = RunCli({"complexity", kGestures, "--track", "gesture", "--element",
                                   "0", "--interpolation", "spline", "--json"});
  ASSERT_EQ(slerp.code, 0) << slerp.err;
  ASSERT_EQ(spline.code, 0) << spline.err;
  const auto a = nlohmann::json::parse(slerp.out), b = nlohmann::json::parse(spline.out);
  ASSERT_EQ(a["elements"].size(), 1u);
  EXPECT_EQ(b["interpolation"], "spline");
  EXPECT_GT(std::abs(a["elements"][0]["K"].get<double>() - b["elements"][0]["K"].get<double>()),
            1e-6);
}

TEST(CliComplexity, BadInputGetsOneClearLineAndANonZeroExit) {
  struct Case {
    std::vector<std::string> argv;
    int code;
    const char* words;
  } cases[] = {
      {{"complexity", kGestures}, 2, "needs --track T"},
      {{"complexity", "--track", "gesture"}, 2, "name an annotation file"},
      {{"complexity", kGestures, "--track", "nope"}, 1, "no track 'nope'"},
      {{"complexity", kGestures, "--track", "gesture", "--element", "99"}, 1, "no element 99"},
      {{"complexity", kGestures, "--track", "gesture", "--interpolation", "cubic"}, 2,
       "available: slerp, nlerp, spline"},
      {{"complexity", "/no/such.anvil", "--track", "gesture"}, 1, "/no/such.anvil"},
  };
  for (const Case& c : cases) {
    const RunResult r = RunCli(c.argv);
    EXPECT_EQ(r.code, c.code) << r.err;
    EXPECT_NE(r.err.find(c.words), std::string::npos) << "stderr: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  const RunResult help = RunCli({"complexity", "--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("K = T + R"), std::string::npos);
  EXPECT_NE(RunCli({"--help"}).out.find("complexity"), std::string::npos);
}

TEST(CliSampleInterpolation, SamplesWithTheChosenInterpolator) {
  const Skeleton skel = DefaultHumanoid();
  auto doc = AnvilAnnotation::Load(kGestures);
  auto keys = doc->ReadKeyPoses(skel, "gesture", 0);
  ASSERT_TRUE(keys.has_value());
  for (Interpolation i : kAllInterpolations) {
    const RunResult r = RunCli({"sample", kGestures, "--track", "gesture", "--element", "0",
                                "--fps", "30", "--interpolation",
                                std::string(InterpolationName(i)), "--jsonl"});
    ASSERT_EQ(r.code, 0) << r.err;
    std::istringstream in(r.out);
    std::string line;
    int lines = 0;
    while (std::getline(in, line)) {
      const auto l = nlohmann::json::parse(line);
      const double t = l["t"].get<double>();
      auto pose = keys->Sample(skel, t, i);
      ASSERT_TRUE(pose.has_value());
      const auto& q = l["joints"]["l_elbow"];
      EXPECT_QUAT_NEAR(pose->local_rotations[6],
                       QuatFromWxyz(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                                    q[3].get<double>()),
                       1e-12)
          << InterpolationName(i) << " t=" << t;
      ++lines;
    }
    EXPECT_GT(lines, 30);
  }
  const RunResult bad = RunCli({"sample", kGestures, "--track", "gesture", "--element", "0",
                                "--interpolation", "squad", "--jsonl"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown interpolation 'squad' (available: slerp, nlerp, spline)"),
            std::string::npos)
      << bad.err;
  EXPECT_NE(RunCli({"sample", "--help"}).out.find("slerp|nlerp|spline"), std::string::npos);
}

}  // namespace
}  // namespace pb
