#include "core/animation/key_pose_track.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;

class KeyPoseTrackTest : public ::testing::Test {
 protected:
  KeyPose Key(double t, double elbow_rad) {
    KeyPose k{t, static_cast<int64_t>(std::lround(t * 25)), Pose::Rest(skel)};
    k.pose.local_rotations[elbow()] = AxisAngle(Vec3::UnitX(), elbow_rad);
    return k;
  }
  size_t elbow() const { return static_cast<size_t>(*skel.FindJoint("l_elbow")); }
  Skeleton skel = DefaultHumanoid();
};

TEST_F(KeyPoseTrackTest, KeepsKeysSortedAndReplacesEqualTimes) {
  KeyPoseTrack track;
  ASSERT_TRUE(track.Insert(skel, Key(2.0, 0.2)).has_value());
  ASSERT_TRUE(track.Insert(skel, Key(1.0, 0.1)).has_value());
  ASSERT_TRUE(track.Insert(skel, Key(3.0, 0.3)).has_value());
  auto replaced = track.Insert(skel, Key(2.0, 0.25));
  ASSERT_TRUE(replaced.has_value());
  EXPECT_EQ(*replaced, 1u);
  ASSERT_EQ(track.size(), 3u);
  EXPECT_EQ(track.keys()[0].time_s, 1.0);
  EXPECT_EQ(track.keys()[2].time_s, 3.0);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), 0.25),
                   track.keys()[1].pose.local_rotations[elbow()], 1e-12);
  EXPECT_TRUE(track.Remove(0));
  EXPECT_FALSE(track.Remove(5));
  EXPECT_EQ(track.size(), 2u);
}

TEST_F(KeyPoseTrackTest, InterpolatesWithSlerpBetweenKeys) {
  KeyPoseTrack track;
  ASSERT_TRUE(track.Insert(skel, Key(1.0, 0.0)).has_value());
  ASSERT_TRUE(track.Insert(skel, Key(2.0, 1.2)).has_value());
  for (double t : {1.0, 1.25, 1.5, 1.9, 2.0}) {
    auto p = track.Sample(skel, t);
    ASSERT_TRUE(p.has_value());
    EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), 1.2 * (t - 1.0)),
                     p->local_rotations[elbow()], 1e-12);
  }
}

TEST_F(KeyPoseTrackTest, HoldsFirstAndLastPoseOutsideTheKeys) {
  KeyPoseTrack track;
  ASSERT_TRUE(track.Insert(skel, Key(1.0, 0.3)).has_value());
  ASSERT_TRUE(track.Insert(skel, Key(2.0, 0.6)).has_value());
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), 0.3),
                   track.Sample(skel, -5.0)->local_rotations[elbow()], 1e-12);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), 0.6),
                   track.Sample(skel, 99.0)->local_rotations[elbow()], 1e-12);
}

TEST_F(KeyPoseTrackTest, InsertingAKeyChangesOnlyTheNeighbouringSpans) {
  KeyPoseTrack before;
  for (auto [t, a] : {std::pair{0.0, 0.0}, {1.0, 0.5}, {2.0, 1.0}, {3.0, 0.2}, {4.0, 0.9}}) {
    ASSERT_TRUE(before.Insert(skel, Key(t, a)).has_value());
  }
  KeyPoseTrack after = before;
  ASSERT_TRUE(after.Insert(skel, Key(2.5, -0.7)).has_value());
  for (int i = 0; i <= 400; ++i) {
    const double t = i / 100.0;
    const Quat qb = before.Sample(skel, t)->local_rotations[elbow()];
    const Quat qa = after.Sample(skel, t)->local_rotations[elbow()];
    if (t <= 2.0 || t >= 3.0) {
      EXPECT_QUAT_NEAR(qb, qa, 0.0) << "t=" << t;
    } else {
      EXPECT_GT(AngleBetween(qb, qa), 1e-3) << "t=" << t;
    }
  }
}

TEST_F(KeyPoseTrackTest, RejectsZeroAndNonUnitQuaternions) {
  KeyPoseTrack track;
  KeyPose k = Key(1.0, 0.0);
  k.pose.local_rotations[elbow()] = QuatFromWxyz(0, 0, 0, 0);
  auto r = track.Insert(skel, k);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("l_elbow"), std::string::npos);
  k.pose.local_rotations[elbow()] = QuatFromWxyz(1, 1, 0, 0);
  EXPECT_FALSE(track.Insert(skel, k).has_value());
  k.pose.local_rotations[elbow()] = QuatFromWxyz(std::nan(""), 0, 0, 0);
  EXPECT_FALSE(track.Insert(skel, k).has_value());
  EXPECT_TRUE(track.empty());
}

TEST_F(KeyPoseTrackTest, RejectsPosesOfAnotherSkeletonAndEmptySampling) {
  KeyPoseTrack track;
  KeyPose k = Key(1.0, 0.0);
  k.pose.local_rotations.pop_back();
  EXPECT_FALSE(track.Insert(skel, k).has_value());
  EXPECT_FALSE(track.Sample(skel, 0.0).has_value());
}

TEST_F(KeyPoseTrackTest, InterpolatesRootTranslationLinearly) {
  KeyPoseTrack track;
  KeyPose a = Key(0.0, 0.0), b = Key(2.0, 0.0);
  b.pose.root_translation_m = a.pose.root_translation_m + Vec3(0.4, 0, 0);
  ASSERT_TRUE(track.Insert(skel, a).has_value());
  ASSERT_TRUE(track.Insert(skel, b).has_value());
  EXPECT_VEC3_NEAR(Vec3(0.1, 0.98, 0), track.Sample(skel, 0.5)->root_translation_m, 1e-12);
}

TEST_F(KeyPoseTrackTest, SlerpTakesShortArcAcrossKeysWithOppositeSigns) {
  KeyPoseTrack track;
  ASSERT_TRUE(track.Insert(skel, Key(0.0, kPi - 0.1)).has_value());
  ASSERT_TRUE(track.Insert(skel, Key(1.0, -kPi + 0.1)).has_value());
  // The short way between +170 and -170 degrees passes through 180.
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), kPi),
                   track.Sample(skel, 0.5)->local_rotations[elbow()], 1e-9);
}

}  // namespace
}  // namespace pb

namespace pb {
namespace {

TEST(KeyPoseTrack, KeepsAlreadyUnitQuaternionsBitForBit) {
  const Skeleton skel = DefaultHumanoid();
  std::mt19937 rng(11);
  std::normal_distribution<double> n;
  int changed_by_normalize = 0;
  for (int i = 0; i < 200; ++i) {
    const Quat q = Canonicalize(QuatFromWxyz(n(rng), n(rng), n(rng), n(rng)).normalized());
    if (q.normalized().coeffs() != q.coeffs()) ++changed_by_normalize;
    KeyPose k{1.0, 25, Pose::Rest(skel)};
    k.pose.local_rotations[3] = q;
    KeyPoseTrack track;
    ASSERT_TRUE(track.Insert(skel, k).has_value());
    const Quat& stored = track.keys()[0].pose.local_rotations[3];
    EXPECT_EQ(stored.w(), q.w());
    EXPECT_EQ(stored.x(), q.x());
    EXPECT_EQ(stored.y(), q.y());
    EXPECT_EQ(stored.z(), q.z());
  }
  EXPECT_GT(changed_by_normalize, 0) << "the case this guards against occurs";
}

}  // namespace
}  // namespace pb
