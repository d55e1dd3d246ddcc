#include "core/kinematics/joint_limits.h"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Quat RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return QuatFromWxyz(n(rng), n(rng), n(rng), n(rng)).normalized();
}

TEST(SwingTwist, RecomposesAndSeparatesTheAxis) {
  std::mt19937 rng(1);
  const Vec3 axis = Vec3(0.3, -1, 0.2).normalized();
  for (int i = 0; i < 200; ++i) {
    const Quat q = RandomRotation(rng);
    Quat swing, twist;
    SwingTwist(q, axis, &swing, &twist);
    EXPECT_QUAT_NEAR(q, swing * twist, 1e-12);
    EXPECT_NEAR(twist.vec().normalized().cross(axis).norm(), 0.0, 1e-9);
    EXPECT_NEAR(swing.vec().dot(axis), 0.0, 1e-12) << "swing axis is perpendicular";
  }
}

TEST(ClampToLimit, HingeKeepsOnlyTheAxisAndClampsTheAngle) {
  const JointLimit elbow = JointLimit::Hinge(Vec3::UnitX(), -150 * kDeg, 5 * kDeg);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), -1.0),
                   ClampToLimit(elbow, AxisAngle(Vec3::UnitX(), -1.0)), 1e-12);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), 5 * kDeg),
                   ClampToLimit(elbow, AxisAngle(Vec3::UnitX(), 0.5)), 1e-12);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), -150 * kDeg),
                   ClampToLimit(elbow, AxisAngle(Vec3::UnitX(), -170 * kDeg)), 1e-12);
  // A rotation about another axis loses that part.
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), -0.4),
                   ClampToLimit(elbow, AxisAngle(Vec3::UnitX(), -0.4) * AxisAngle(Vec3::UnitY(), 0.3)),
                   1e-12);
  EXPECT_FALSE(WithinLimit(elbow, AxisAngle(Vec3::UnitY(), 0.3)));
  EXPECT_TRUE(WithinLimit(elbow, AxisAngle(Vec3::UnitX(), -0.3)));
}

TEST(ClampToLimit, BallClampsSwingPerQuadrantAndTwist) {
  const JointLimit l = JointLimit::Ball(-Vec3::UnitY(), Vec3::UnitX(), 80 * kDeg, 70 * kDeg,
                                        30 * kDeg, 20 * kDeg, -10 * kDeg, 40 * kDeg);
  // Swing about +X by 90 exceeds the +a range of 70.
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), 70 * kDeg),
                   ClampToLimit(l, AxisAngle(Vec3::UnitX(), 90 * kDeg)), 1e-9);
  // ... about -X by 75 is inside the -a range of 80.
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), -75 * kDeg),
                   ClampToLimit(l, AxisAngle(Vec3::UnitX(), -75 * kDeg)), 1e-12);
  // b = twist x a = -Y x X = +Z: +Z swing is limited to 20.
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitZ(), 20 * kDeg),
                   ClampToLimit(l, AxisAngle(Vec3::UnitZ(), 50 * kDeg)), 1e-9);
  // Twist about -Y: 60 is clamped to 40, -30 to -10.
  EXPECT_QUAT_NEAR(AxisAngle(-Vec3::UnitY(), 40 * kDeg),
                   ClampToLimit(l, AxisAngle(-Vec3::UnitY(), 60 * kDeg)), 1e-12);
  EXPECT_QUAT_NEAR(AxisAngle(-Vec3::UnitY(), -10 * kDeg),
                   ClampToLimit(l, AxisAngle(-Vec3::UnitY(), -30 * kDeg)), 1e-12);
}

TEST(ClampToLimit, IsIdempotentAndAlwaysWithinOnRandomRotations) {
  std::mt19937 rng(2);
  const Skeleton s = DefaultHumanoid();
  for (int j = 1; j < s.num_joints(); ++j) {
    const JointLimit& l = s.limits()[static_cast<size_t>(j)];
    ASSERT_NE(l.type, JointType::kFree) << s.name(j);
    for (int i = 0; i < 300; ++i) {
      const Quat q = RandomRotation(rng);
      const Quat c = ClampToLimit(l, q);
      EXPECT_TRUE(WithinLimit(l, c, 1e-7)) << s.name(j);
      EXPECT_QUAT_NEAR(c, ClampToLimit(l, c), 1e-7) << s.name(j);
      if (WithinLimit(l, q, 0.0)) {
        EXPECT_QUAT_NEAR(q, c, 1e-9) << s.name(j);
      }
    }
  }
}

TEST(DefaultHumanoid, ElbowsAndKneesAreHingesAndTheRestPoseIsAllowed) {
  const Skeleton s = DefaultHumanoid();
  EXPECT_EQ(s.limits()[static_cast<size_t>(*s.FindJoint("l_elbow"))].type, JointType::kHinge);
  EXPECT_EQ(s.limits()[static_cast<size_t>(*s.FindJoint("r_knee"))].dofs(), 1);
  EXPECT_EQ(s.limits()[static_cast<size_t>(*s.FindJoint("l_wrist"))].dofs(), 3);
  EXPECT_EQ(s.limits()[static_cast<size_t>(*s.FindJoint("l_ankle"))].dofs(), 2);
  EXPECT_EQ(s.limits()[0].type, JointType::kFree);
  for (int j = 0; j < s.num_joints(); ++j) {
    EXPECT_TRUE(WithinLimit(s.limits()[static_cast<size_t>(j)], Quat::Identity())) << s.name(j);
  }
  const Chain* arm = s.FindChain("l_arm");
  ASSERT_NE(arm, nullptr);
  EXPECT_EQ(arm->effector_offset_m, Vec3(0, -0.08, 0));
}

}  // namespace
}  // namespace pb
