#include "core/math/quat.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

TEST(Quat, FromWxyzAndXyzwNameTheSameComponents) {
  const Quat a = QuatFromWxyz(0.5, 0.1, 0.2, 0.3);
  const Quat b = QuatFromXyzw(0.1, 0.2, 0.3, 0.5);
  EXPECT_EQ(a.w(), 0.5);
  EXPECT_EQ(a.x(), 0.1);
  EXPECT_EQ(b.w(), 0.5);
  EXPECT_EQ(b.z(), 0.3);
}

TEST(Quat, CanonicalizeMakesWNonNegative) {
  const Quat q = Canonicalize(QuatFromWxyz(-0.5, 0.5, -0.5, 0.5));
  EXPECT_EQ(q.w(), 0.5);
  EXPECT_EQ(q.x(), -0.5);
  const Quat zero_w = Canonicalize(QuatFromWxyz(0.0, -1.0, 0.0, 0.0));
  EXPECT_EQ(zero_w.x(), 1.0);
}

TEST(Quat, AngleBetweenTreatsNegatedQuaternionAsEqual) {
  const Quat q = AxisAngle(Vec3::UnitY(), 0.7);
  const Quat neg = QuatFromWxyz(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_NEAR(AngleBetween(q, neg), 0.0, 1e-12);
  EXPECT_NEAR(AngleBetween(Quat::Identity(), q), 0.7, 1e-12);
  EXPECT_NEAR(AngleBetween(Quat::Identity(), AxisAngle(Vec3::UnitX(), 3.0)), 3.0,
              1e-12);
}

TEST(Quat, SlerpHasConstantAngularSpeed) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Quat a = QuatFromWxyz(u(rng), u(rng), u(rng), u(rng)).normalized();
    const Quat b = QuatFromWxyz(u(rng), u(rng), u(rng), u(rng)).normalized();
    const double total = AngleBetween(a, b);
    for (int i = 0; i <= 10; ++i) {
      const double t = i / 10.0;
      EXPECT_NEAR(AngleBetween(a, SlerpShortest(a, b, t)), t * total, 1e-9);
    }
  }
}

TEST(Quat, SlerpTakesTheShortestArc) {
  const Quat a = AxisAngle(Vec3::UnitZ(), 0.1);
  const Quat b = AxisAngle(Vec3::UnitZ(), 0.3);
  const Quat b_neg = QuatFromWxyz(-b.w(), -b.x(), -b.y(), -b.z());
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitZ(), 0.2), SlerpShortest(a, b_neg, 0.5), 1e-12);
}

TEST(Quat, IsUnitRejectsZeroAndNan) {
  EXPECT_FALSE(IsUnit(QuatFromWxyz(0, 0, 0, 0)));
  EXPECT_FALSE(IsUnit(QuatFromWxyz(std::nan(""), 0, 0, 0)));
  EXPECT_FALSE(IsUnit(QuatFromWxyz(2, 0, 0, 0)));
  EXPECT_TRUE(IsUnit(QuatFromWxyz(1, 0, 0, 0)));
}

}  // namespace
}  // namespace pb
