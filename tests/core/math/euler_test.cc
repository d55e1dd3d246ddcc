// Tests for core/math/euler.h: Z·Y·X angles reproduce the rotation, follow
// the previous sample (no 360-degree jumps, no family flips) and stay finite
// and nearest the previous sample at gimbal lock.
#include "core/math/euler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(EulerZyxTest, OrderIsZThenYThenXAboutLocalAxes) {
  // Rz(90) Ry(90) Rx(0) maps local X to... column 0 of Rz Ry = (0, 0, -1).
  const Quat q = QuatFromEulerZyx({90 * kDeg, 90 * kDeg, 0});
  EXPECT_VEC3_NEAR(Vec3(0, 0, -1), q * Vec3::UnitX(), 1e-15);
  const Quat r = QuatFromEulerZyx({0.3, -0.4, 1.1});
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitZ(), 0.3) * AxisAngle(Vec3::UnitY(), -0.4) *
                       AxisAngle(Vec3::UnitX(), 1.1),
                   r, 1e-15);
}

TEST(EulerZyxTest, RandomRotationsReproduceAndTheNearestSolutionWins) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> angle(-10.0, 10.0);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int i = 0; i < 2000; ++i) {
    const EulerZyx e{angle(rng), angle(rng), angle(rng)};
    const Quat q = QuatFromEulerZyx(e);
    // From any previous value: the same rotation.
    const EulerZyx any = EulerZyxNear(q, {angle(rng), angle(rng), angle(rng)});
    EXPECT_QUAT_NEAR(q, QuatFromEulerZyx(any), 1e-14) << i;
    // From near e (away from the lock): e itself, with its 2 pi turns.
    if (std::abs(std::cos(e.y_rad)) < 0.05) continue;
    const EulerZyx previous{e.z_rad + noise(rng), e.y_rad + noise(rng), e.x_rad + noise(rng)};
    const EulerZyx got = EulerZyxNear(q, previous);
    EXPECT_NEAR(got.z_rad, e.z_rad, 1e-11) << i;
    EXPECT_NEAR(got.y_rad, e.y_rad, 1e-11) << i;
    EXPECT_NEAR(got.x_rad, e.x_rad, 1e-11) << i;
  }
}

TEST(EulerZyxTest, AJointThatKeepsTurningGoesPast180Degrees) {
  EulerZyx previous;
  for (int k = 0; k <= 200; ++k) {
    const double a = 7 * kDeg * k;  // 1400 deg in all
    previous = EulerZyxNear(AxisAngle(Vec3::UnitX(), -a), previous);
    EXPECT_NEAR(previous.x_rad, -a, 1e-12) << k;
    EXPECT_NEAR(previous.z_rad, 0.0, 1e-12) << k;
    EXPECT_NEAR(previous.y_rad, 0.0, 1e-12) << k;
  }
}

TEST(EulerZyxTest, ATurnAboutYAloneGoesThroughTheLockWithoutAFlip) {
  // The other family would give y coming back down from 90 with z = x =
  // 180 deg; the nearest solution keeps turning about Y.
  for (double sign : {1.0, -1.0}) {
    EulerZyx previous;
    for (int k = 0; k <= 72; ++k) {
      const double a = sign * 5 * kDeg * k;  // through +-90 (k = 18) to +-360
      previous = EulerZyxNear(AxisAngle(Vec3::UnitY(), a), previous);
      ASSERT_TRUE(std::isfinite(previous.z_rad + previous.y_rad + previous.x_rad));
      EXPECT_NEAR(previous.y_rad, a, 1e-12) << k;
      EXPECT_NEAR(previous.z_rad, 0.0, 1e-12) << k;
      EXPECT_NEAR(previous.x_rad, 0.0, 1e-12) << k;
    }
  }
}

TEST(EulerZyxTest, AtTheLockTheFreePartIsSplitNearestThePrevious) {
  // Exactly at y = +90 only x - z is fixed: Ry(90) has x - z = 0. From
  // (0.3, 1.5, -0.2) the nearest is z = x = 0.05.
  EulerZyx got = EulerZyxNear(AxisAngle(Vec3::UnitY(), 90 * kDeg), {0.3, 1.5, -0.2});
  EXPECT_NEAR(got.y_rad, 90 * kDeg, 1e-15);
  EXPECT_NEAR(got.z_rad, 0.05, 1e-12);
  EXPECT_NEAR(got.x_rad, 0.05, 1e-12);
  // At y = -90, x + z is fixed (0 for Ry(-90)): from (0.3, -1.5, 0.5),
  // z + t, x - t with the smallest change: z = -0.1, x = 0.1.
  got = EulerZyxNear(AxisAngle(Vec3::UnitY(), -90 * kDeg), {0.3, -1.5, 0.5});
  EXPECT_NEAR(got.y_rad, -90 * kDeg, 1e-15);
  EXPECT_NEAR(got.z_rad, -0.1, 1e-12);
  EXPECT_NEAR(got.x_rad, 0.1, 1e-12);
  // With 2 pi turns in the previous value, the result keeps them.
  got = EulerZyxNear(QuatFromEulerZyx({0.4, 90 * kDeg, -0.6}),
                     {0.4 + 4 * std::numbers::pi, 1.5, -0.6 - 2 * std::numbers::pi});
  EXPECT_NEAR(got.x_rad - got.z_rad, -1.0 - 6 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(got.z_rad, 0.4 + 4 * std::numbers::pi, 1e-12);
}

TEST(EulerZyxTest, PassingNearTheLockFollowsTheGeneratingAngles) {
  // Smooth angles whose y crosses 90 deg exactly at k = 10; at the lock the
  // split may differ from them (only x - z is fixed), elsewhere the result
  // is exactly the generating curve.
  EulerZyx previous{0.5 - 0.02, 79 * kDeg, -0.3 - 0.01};
  for (int k = 0; k <= 20; ++k) {
    const EulerZyx e{0.5 + 0.02 * k, (80.0 + k) * kDeg, -0.3 + 0.01 * k};
    const Quat q = QuatFromEulerZyx(e);
    previous = EulerZyxNear(q, previous);
    EXPECT_QUAT_NEAR(q, QuatFromEulerZyx(previous), 1e-13) << k;
    EXPECT_NEAR(previous.y_rad, e.y_rad, 1e-12) << k;
    if (k == 10) {
      EXPECT_NEAR(previous.x_rad - previous.z_rad, e.x_rad - e.z_rad, 1e-12);
    } else {
      EXPECT_NEAR(previous.z_rad, e.z_rad, 1e-9) << k;
      EXPECT_NEAR(previous.x_rad, e.x_rad, 1e-9) << k;
    }
  }
}

TEST(EulerZyxTest, QuaternionsNearTheLockNeverGiveNaN) {
  // Ry(90 deg) disturbed by rotations of 1e-17 .. 1e-6 rad about random axes.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> axis(0.0, 1.0);
  EulerZyx previous{0.2, 1.5, 0.1};
  for (int i = 0; i < 2000; ++i) {
    const double tiny = std::pow(10.0, -17.0 + 11.0 * (i % 100) / 100.0);
    const Vec3 a(axis(rng), axis(rng), axis(rng));
    const Quat q = (AxisAngle(Vec3::UnitY(), 90 * kDeg) * AxisAngle(a.normalized(), tiny))
                       .normalized();
    const EulerZyx got = EulerZyxNear(q, previous);
    ASSERT_TRUE(std::isfinite(got.z_rad) && std::isfinite(got.y_rad) &&
                std::isfinite(got.x_rad));
    EXPECT_QUAT_NEAR(q, QuatFromEulerZyx(got), 1e-12) << i;
  }
}

}  // namespace
}  // namespace pb
