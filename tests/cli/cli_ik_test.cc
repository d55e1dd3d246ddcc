// `posebridge ik`, end to end through Run(): the JSON parses, its joint
// rotations put the effector where it says (checked with FK), and the
// options and errors follow the command-line contract.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/cli.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/ik_analytic_arm.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/run_cli.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using testing::RunCli;
using testing::RunResult;

std::string Csv(const Vec3& v) {
  std::ostringstream s;
  s.precision(17);
  s << v.x() << ',' << v.y() << ',' << v.z();
  return s.str();
}

Vec3 JsonVec(const nlohmann::json& j) {
  return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

// The rest pose with the chain's joints from the command's JSON.
Pose PoseFromJson(const Skeleton& s, const nlohmann::json& j) {
  Pose p = Pose::Rest(s);
  for (const auto& [name, q] : j["joints"].items()) {
    const auto joint = s.FindJoint(name);
    EXPECT_TRUE(joint.has_value()) << name;
    if (!joint) continue;
    p.local_rotations[static_cast<size_t>(*joint)] =
        QuatFromWxyz(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                     q[3].get<double>());
  }
  return p;
}

Vec3 Effector(const Skeleton& s, const std::string& chain, const Pose& p) {
  const Chain& c = *s.FindChain(chain);
  std::vector<Transform> m(static_cast<size_t>(s.num_joints()));
  EXPECT_TRUE(LocalToModel(s, p, m));
  return m[static_cast<size_t>(c.joints.back())].Apply(c.effector_offset_m);
}

TEST(CliIk, JsonJointsReachTheTargetByFk) {
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const std::string chain : {"l_arm", "r_arm"}) {
    for (int i = 0; i < 10; ++i) {
      // A reachable target: the hand of a pose bent at the elbow and the
      // shoulder within their ranges.
      Pose goal = Pose::Rest(s);
      const Chain& c = *s.FindChain(chain);
      goal.local_rotations[static_cast<size_t>(c.joints[0])] =
          AxisAngle(Vec3(0.3 * g(rng), 0.2 * g(rng), (chain == "l_arm" ? 1 : -1) * 1.0).normalized(),
                    0.3 + 0.1 * i);
      goal.local_rotations[static_cast<size_t>(c.joints[1])] =
          AxisAngle(Vec3::UnitX(), -0.2 - 0.12 * i);
      const Vec3 target = Effector(s, chain, goal);
      const RunResult r =
          RunCli({"ik", "--skeleton", "default", "--chain", chain, "--target", Csv(target), "--json"});
      ASSERT_EQ(r.code, 0) << r.err;
      const auto j = nlohmann::json::parse(r.out);
      EXPECT_EQ(j["chain"], chain);
      EXPECT_EQ(j["solver"], "analytic");
      EXPECT_TRUE(j["reached"].get<bool>()) << j["note"];
      ASSERT_EQ(j["joints"].size(), 3u);
      const Pose solved = PoseFromJson(s, j);
      const Vec3 fk = Effector(s, chain, solved);
      EXPECT_VEC3_NEAR(fk, JsonVec(j["effector"]), 1e-12);
      EXPECT_NEAR((fk - target).norm(), j["error_m"].get<double>(), 1e-12);
      EXPECT_LT((fk - target).norm(), 1e-9);
      EXPECT_VEC3_NEAR(target, JsonVec(j["target"]), 1e-15);
      EXPECT_GE(j["iterations"].get<int>(), 1);
      EXPECT_NEAR(j["swivel_deg"].get<double>() * kDeg, *GetSwivel(s, solved, chain), 1e-9);
    }
  }
}

TEST(CliIk, SwivelAndOrientationOptions) {
  const Skeleton s = DefaultHumanoid();
  const RunResult r = RunCli({"ik", "--chain", "l_arm", "--target", "0.3,1.05,0.35", "--swivel",
                              "-20", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["reached"].get<bool>()) << j["note"];
  EXPECT_EQ(j["note"], "");
  EXPECT_NEAR(j["swivel_deg"].get<double>(), -20.0, 1e-9);
  EXPECT_NEAR(*GetSwivel(s, PoseFromJson(s, j), "l_arm"), -20 * kDeg, 1e-9);

  // With the hand's orientation: the wrist joint's model rotation matches.
  const Quat q = AxisAngle(Vec3::UnitX(), -60 * kDeg);
  const RunResult o = RunCli({"ik", "--chain", "l_arm", "--target", "0.3,1.05,0.35",
                              "--orientation", "0.8660254037844387,-0.5,0,0", "--json"});
  ASSERT_EQ(o.code, 0) << o.err;
  const auto jo = nlohmann::json::parse(o.out);
  EXPECT_TRUE(jo["reached"].get<bool>()) << jo["note"];
  std::vector<Transform> m(static_cast<size_t>(s.num_joints()));
  ASSERT_TRUE(LocalToModel(s, PoseFromJson(s, jo), m));
  EXPECT_QUAT_NEAR(q, m[static_cast<size_t>(*s.FindJoint("l_wrist"))].rotation, 1e-9);
}

TEST(CliIk, OutOfReachIsAnAnswerNotAFailure) {
  const RunResult r = RunCli({"ik", "--chain", "r_arm", "--target", "-0.19,1.27,3", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["reached"].get<bool>());
  EXPECT_NE(j["note"].get<std::string>().find("beyond reach"), std::string::npos);
  // The arm points at the target, fully stretched (0.64 m from the shoulder).
  const Vec3 shoulder(-0.19, 1.47, 0.0);
  const Vec3 e = JsonVec(j["effector"]);
  EXPECT_NEAR((e - shoulder).norm(), 0.64, 1e-9);
  EXPECT_NEAR(j["error_m"].get<double>(), (Vec3(-0.19, 1.27, 3) - shoulder).norm() - 0.64, 1e-9);
}

TEST(CliIk, PrintsAReadableSummary) {
  const RunResult r = RunCli({"ik", "--chain", "l_arm", "--target", "0.3,1.05,0.35"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("solver analytic: reached"), std::string::npos) << r.out;
  for (const char* name : {"l_shoulder", "l_elbow", "l_wrist", "effector", "swivel"}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name << "\n" << r.out;
  }
  const RunResult far = RunCli({"ik", "--chain", "l_arm", "--target", "0,0,5"});
  EXPECT_EQ(far.code, 0);
  EXPECT_NE(far.out.find("NOT reached"), std::string::npos) << far.out;
  EXPECT_NE(far.out.find("note: target beyond reach"), std::string::npos) << far.out;
}

TEST(CliIk, OtherSolversComeFromMakeIkSolver) {
  // Whatever they reach, their joints must put the effector where the JSON
  // says, and the limits must hold.
  const Skeleton s = DefaultHumanoid();
  for (const std::string solver : {"ccd", "fabrik", "dls", "analytic"}) {
    const RunResult r = RunCli({"ik", "--chain", "l_arm", "--target", "0.3,1.05,0.35", "--solver",
                                solver, "--json"});
    ASSERT_EQ(r.code, 0) << solver << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["solver"], solver);
    const Pose p = PoseFromJson(s, j);
    EXPECT_VEC3_NEAR(Effector(s, "l_arm", p), JsonVec(j["effector"]), 1e-12) << solver;
    EXPECT_NEAR((Effector(s, "l_arm", p) - Vec3(0.3, 1.05, 0.35)).norm(),
                j["error_m"].get<double>(), 1e-9)
        << solver;
  }
}

TEST(CliIk, UsageAndErrors) {
  const RunResult help = RunCli({"ik", "--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_EQ(help.out.rfind("usage: posebridge ik", 0), 0u);
  EXPECT_EQ(RunCli({"help", "ik"}).code, 0);
  auto check = [](std::vector<std::string> argv, int code, const std::string& says) {
    const RunResult r = RunCli(argv);
    EXPECT_EQ(r.code, code) << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
    EXPECT_EQ(r.err.rfind("posebridge ik: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_TRUE(r.out.empty());
  };
  check({"ik", "--chain", "l_arm"}, 2, "--target");
  check({"ik", "--chain", "l_arm", "--target", "1,2"}, 2, "three numbers");
  check({"ik", "--chain", "l_arm", "--target", "1,x,2"}, 2, "not a number");
  check({"ik", "--chain", "l_arm", "--target", "0,1,0", "--swivel", "abc"}, 2, "not a number");
  check({"ik", "--chain", "l_arm", "--target", "0,1,0", "--orientation", "0,0,0,0"}, 2,
        "all zero");
  check({"ik", "--chain", "l_arm", "--target", "0,1,0", "--solver", "nosuch"}, 2, "nosuch");
  check({"ik", "--chain", "l_arm", "--target", "0,1,0", "--solver", "ccd", "--swivel", "10"}, 2,
        "analytic");
  check({"ik", "--chain", "l_arm", "--target", "0,1,0", "--bogus"}, 2, "--bogus");
  check({"ik", "--chain", "tail", "--target", "0,1,0"}, 1, "l_arm");
  check({"ik", "--skeleton", "nosuch", "--chain", "l_arm", "--target", "0,1,0"}, 1, "nosuch");
}

}  // namespace
}  // namespace pb
