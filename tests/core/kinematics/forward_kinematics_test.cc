#include "core/kinematics/forward_kinematics.h"

#include <gtest/gtest.h>

#include <numbers>

#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(LocalToModel, RestPoseAccumulatesTranslations) {
  const Skeleton s = DefaultHumanoid();
  std::vector<Transform> m(static_cast<size_t>(s.num_joints()));
  ASSERT_TRUE(LocalToModel(s, Pose::Rest(s), m));
  const auto w = static_cast<size_t>(*s.FindJoint("l_wrist"));
  // pelvis 0.98 + waist 0.10 + chest 0.20 + shoulder 0.19 - 0.30 - 0.26
  EXPECT_VEC3_NEAR(Vec3(0.19, 0.91, 0.0), m[w].translation_m, 1e-12);
}

TEST(LocalToModel, ShoulderRotationSwingsTheWholeArm) {
  const Skeleton s = DefaultHumanoid();
  Pose p = Pose::Rest(s);
  const auto sh = static_cast<size_t>(*s.FindJoint("l_shoulder"));
  // Raise the left arm sideways: rotate +90 deg about +Z takes -Y to +X.
  p.local_rotations[sh] = AxisAngle(Vec3::UnitZ(), kPi / 2);
  std::vector<Transform> m(static_cast<size_t>(s.num_joints()));
  ASSERT_TRUE(LocalToModel(s, p, m));
  const Vec3 shoulder = m[sh].translation_m;
  const Vec3 wrist = m[static_cast<size_t>(*s.FindJoint("l_wrist"))].translation_m;
  EXPECT_VEC3_NEAR(Vec3(shoulder.x() + 0.56, shoulder.y(), 0.0), wrist, 1e-12);
  // The right arm is untouched.
  const auto rw = static_cast<size_t>(*s.FindJoint("r_wrist"));
  EXPECT_VEC3_NEAR(Vec3(-0.19, 0.91, 0.0), m[rw].translation_m, 1e-12);
}

TEST(LocalToModel, ComposesRotationsDownTheChain) {
  RawSkeleton raw;
  raw.roots.push_back({"a", {}, {{"b", {Vec3(1, 0, 0), Quat::Identity()},
                                  {{"c", {Vec3(1, 0, 0), Quat::Identity()}, {}}}}}});
  auto s = BuildSkeleton(raw);
  ASSERT_TRUE(s.has_value());
  Pose p = Pose::Rest(*s);
  p.local_rotations[0] = AxisAngle(Vec3::UnitZ(), kPi / 2);
  p.local_rotations[1] = AxisAngle(Vec3::UnitZ(), kPi / 2);
  p.root_translation_m = Vec3(0, 0, 5);
  std::vector<Transform> m(3);
  ASSERT_TRUE(LocalToModel(*s, p, m));
  EXPECT_VEC3_NEAR(Vec3(0, 0, 5), m[0].translation_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(0, 1, 5), m[1].translation_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(-1, 1, 5), m[2].translation_m, 1e-12);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitZ(), kPi), m[2].rotation, 1e-12);
}

TEST(LocalToModel, RejectsWrongBufferSizes) {
  const Skeleton s = DefaultHumanoid();
  std::vector<Transform> m(3);
  EXPECT_FALSE(LocalToModel(s, Pose::Rest(s), m));
  Pose short_pose;
  std::vector<Transform> full(static_cast<size_t>(s.num_joints()));
  EXPECT_FALSE(LocalToModel(s, short_pose, full));
}

}  // namespace
}  // namespace pb
