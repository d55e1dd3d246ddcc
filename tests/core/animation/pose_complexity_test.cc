// Pose complexity K = T + R on motions whose paths are known in closed form.
#include "core/animation/pose_complexity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

class PoseComplexityTest : public ::testing::Test {
 protected:
  size_t J(const char* name) const { return static_cast<size_t>(*skel.FindJoint(name)); }
  KeyPose Key(double t, double elbow_rad) const {
    KeyPose k{t, 0, Pose::Rest(skel)};
    k.pose.local_rotations[J("l_elbow")] = AxisAngle(Vec3::UnitX(), elbow_rad);
    return k;
  }
  KeyPoseTrack Track(std::initializer_list<KeyPose> keys) const {
    KeyPoseTrack track;
    for (const KeyPose& k : keys) EXPECT_TRUE(track.Insert(skel, k).has_value());
    return track;
  }
  // Distance from the elbow to the l_arm effector at rest (forearm + hand).
  double ForearmRadius() const {
    std::vector<Transform> m(static_cast<size_t>(skel.num_joints()));
    EXPECT_TRUE(LocalToModel(skel, Pose::Rest(skel), m));
    const Chain* arm = skel.FindChain("l_arm");
    const Vec3 effector = m[J("l_wrist")].Apply(arm->effector_offset_m);
    return (effector - m[J("l_elbow")].translation_m).norm();
  }
  Skeleton skel = DefaultHumanoid();
};

TEST_F(PoseComplexityTest, AStillTrackHasNoComplexity) {
  auto c = MeasureComplexity(skel, Track({Key(0, 0.3), Key(1, 0.3)}));
  ASSERT_TRUE(c.has_value()) << c.error().ToString();
  EXPECT_NEAR(c->k, 0.0, 1e-12);
  EXPECT_EQ(c->effectors_moved, 0);
  EXPECT_EQ(c->joints_changed, 0);
  EXPECT_EQ(c->effectors, 4);
  EXPECT_EQ(c->movable_joints, 16);  // every joint but pelvis_root
}

TEST_F(PoseComplexityTest, AnElbowBendMovesOneEffectorAlongItsArc) {
  const double bend = -90 * kDeg;
  auto c = MeasureComplexity(skel, Track({Key(0, 0), Key(1, bend)}));
  ASSERT_TRUE(c.has_value());
  const double arc = std::abs(bend) * ForearmRadius();  // 0.34 m * pi/2
  ASSERT_EQ(c->effector_paths.size(), 4u);
  EXPECT_EQ(c->effector_paths[0].chain, "l_arm");
  EXPECT_NEAR(c->effector_paths[0].path_m, arc, 3e-6 * arc);
  EXPECT_LE(c->effector_paths[0].path_m, arc) << "chords converge from below";
  for (size_t i = 1; i < 4; ++i) EXPECT_EQ(c->effector_paths[i].path_m, 0.0);
  EXPECT_EQ(c->effectors_moved, 1);
  EXPECT_EQ(c->joints_changed, 1);
  EXPECT_NEAR(c->t_m, c->effector_paths[0].path_m / 4 * 1, 1e-15);
  EXPECT_NEAR(c->r_rad, std::abs(bend) / 16 * 1, 1e-12);
  EXPECT_DOUBLE_EQ(c->k, c->t_m + c->r_rad);
  EXPECT_EQ(c->samples, 201);  // 1 s at 5 ms steps, both ends included
}

TEST_F(PoseComplexityTest, PathsCountABendAndItsReturnTwice) {
  auto there = MeasureComplexity(skel, Track({Key(0, 0), Key(1, -1.2)}));
  auto back = MeasureComplexity(skel, Track({Key(0, 0), Key(1, -1.2), Key(2, 0)}));
  ASSERT_TRUE(there && back);
  EXPECT_NEAR(back->effector_paths[0].path_m, 2 * there->effector_paths[0].path_m, 1e-12);
  EXPECT_NEAR(back->r_rad, 2 * there->r_rad, 1e-12);
  EXPECT_NEAR(back->k, 2 * there->k, 1e-12);
}

TEST_F(PoseComplexityTest, ThresholdsDecideWhatCountsButSmallMotionsStayInTheMeans) {
  KeyPose a = Key(0, 0), b = Key(1, 0);
  b.pose.local_rotations[J("r_wrist")] = AxisAngle(-Vec3::UnitY(), 0.5 * kDeg);  // jitter
  b.pose.local_rotations[J("l_shoulder")] = AxisAngle(Vec3::UnitZ(), 40 * kDeg);
  auto c = MeasureComplexity(skel, Track({a, b}));
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->joints_changed, 1);
  EXPECT_NEAR(c->mean_joint_angle_rad, (40 + 0.5) * kDeg / 16, 1e-12);
  EXPECT_NEAR(c->r_rad, (40 + 0.5) * kDeg / 16, 1e-12);
  // The wrist's twist moves its effector (on the twist axis) not at all.
  EXPECT_EQ(c->effectors_moved, 1);
  ComplexityOptions fussy;
  fussy.joint_threshold_rad = 0.1 * kDeg;
  auto f = MeasureComplexity(skel, Track({a, b}), fussy);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->joints_changed, 2);
  EXPECT_NEAR(f->r_rad, 2 * c->r_rad, 1e-12);
}

TEST_F(PoseComplexityTest, MovingTheRootMovesEveryEffector) {
  KeyPose a = Key(0, 0), b = Key(2, 0);
  b.pose.root_translation_m += Vec3(0.3, 0, 0.4);
  auto c = MeasureComplexity(skel, Track({a, b}));
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->effectors_moved, 4);
  for (const EffectorPath& p : c->effector_paths) EXPECT_NEAR(p.path_m, 0.5, 1e-12) << p.chain;
  EXPECT_NEAR(c->t_m, 0.5 * 4, 1e-11);
  EXPECT_EQ(c->joints_changed, 0);
  EXPECT_NEAR(c->r_rad, 0.0, 1e-12);
}

TEST_F(PoseComplexityTest, FromRestScoresASingleKeyAsTheOriginalPerPoseMeasure) {
  const KeyPoseTrack one = Track({Key(3, -1.0)});
  auto still = MeasureComplexity(skel, one);
  ASSERT_TRUE(still.has_value());
  EXPECT_EQ(still->samples, 1);
  EXPECT_EQ(still->k, 0.0);
  ComplexityOptions from_rest;
  from_rest.from_rest = true;
  auto posed = MeasureComplexity(skel, one, from_rest);
  auto change = MeasurePoseChange(skel, Pose::Rest(skel), one.keys()[0].pose);
  ASSERT_TRUE(posed && change);
  EXPECT_GT(posed->k, 0.0);
  EXPECT_NEAR(posed->k, change->k, 1e-15);
  EXPECT_NEAR(change->r_rad, 1.0 / 16, 1e-12);
}

TEST_F(PoseComplexityTest, TheSplineFollowsTheSameArcBetweenTwoKeys) {
  // Two keys: the spline eases in and out along SLERP's arc, so the path
  // lengths agree; with a third key its path differs.
  ComplexityOptions spline;
  spline.interpolation = Interpolation::kSpline;
  const KeyPoseTrack two = Track({Key(0, 0), Key(1, -1.2)});
  auto s = MeasureComplexity(skel, two, spline);
  auto l = MeasureComplexity(skel, two);
  ASSERT_TRUE(s && l);
  EXPECT_NEAR(s->r_rad, l->r_rad, 1e-12);
  EXPECT_NEAR(s->t_m, l->t_m, 1e-5 * l->t_m);
  KeyPose side = Key(2, -0.4);
  side.pose.local_rotations[J("l_shoulder")] = AxisAngle(Vec3::UnitZ(), 0.8);
  const KeyPoseTrack three = Track({Key(0, 0), Key(1, -1.2), side});
  auto s3 = MeasureComplexity(skel, three, spline);
  auto l3 = MeasureComplexity(skel, three);
  ASSERT_TRUE(s3 && l3);
  EXPECT_GT(std::abs(s3->t_m - l3->t_m), 1e-4);
}

TEST_F(PoseComplexityTest, FinerSamplingChangesLittle) {
  KeyPose side = Key(2, -0.4);
  side.pose.local_rotations[J("l_shoulder")] = AxisAngle(Vec3::UnitZ(), 0.8);
  const KeyPoseTrack track = Track({Key(0, 0), Key(1, -1.2), side});
  ComplexityOptions coarse, fine;
  coarse.interpolation = fine.interpolation = Interpolation::kSpline;
  fine.max_step_s = coarse.max_step_s / 10;
  auto c = MeasureComplexity(skel, track, coarse);
  auto f = MeasureComplexity(skel, track, fine);
  ASSERT_TRUE(c && f);
  EXPECT_NEAR(c->k, f->k, 1e-5 * f->k);
  EXPECT_LE(c->t_m, f->t_m + 1e-15);
  EXPECT_GT(f->samples, 9 * c->samples);
}

TEST(PoseComplexity, GeneralizesToSkeletonsWithoutLimitsAndSkipsFixedJoints) {
  RawSkeleton raw;
  RawJoint tip{"tip", {Vec3(0, 0.5, 0), Quat::Identity()}, {}, JointLimit::Free()};
  RawJoint fixed{"fixed", {Vec3(0, 0.5, 0), Quat::Identity()}, {tip},
                 JointLimit::Hinge(Vec3::UnitX(), 0.2, 0.2)};
  RawJoint mid{"mid", {Vec3(0, 1, 0), Quat::Identity()}, {fixed}, JointLimit::Free()};
  raw.roots.push_back(RawJoint{"base", {}, {mid}, JointLimit::Free()});
  raw.chains.push_back({"arm", "mid", "tip", Vec3(0, 0.5, 0)});
  const Skeleton s = std::move(BuildSkeleton(raw)).value();
  const std::vector<int> movable = MovableJoints(s);
  ASSERT_EQ(movable.size(), 2u);  // mid and tip; not the root, not the fixed hinge
  EXPECT_EQ(s.name(movable[0]), "mid");
  EXPECT_EQ(s.name(movable[1]), "tip");
  KeyPoseTrack track;
  KeyPose a{0, 0, Pose::Rest(s)}, b{1, 0, Pose::Rest(s)};
  b.pose.local_rotations[1] = AxisAngle(Vec3::UnitZ(), kPi / 2);  // mid
  ASSERT_TRUE(track.Insert(s, a) && track.Insert(s, b));
  auto c = MeasureComplexity(s, track);
  ASSERT_TRUE(c.has_value());
  // The effector is 1.5 m from mid: a quarter circle.
  EXPECT_NEAR(c->effector_paths[0].path_m, 1.5 * kPi / 2, 3e-6 * 1.5 * kPi / 2);
  EXPECT_NEAR(c->r_rad, (kPi / 2) / 2 * 1, 1e-12);
  EXPECT_NEAR(c->t_m, c->effector_paths[0].path_m, 1e-15);
}

TEST_F(PoseComplexityTest, RefusesEmptyTracksAndBadOptions) {
  KeyPoseTrack empty;
  EXPECT_FALSE(MeasureComplexity(skel, empty).has_value());
  const KeyPoseTrack track = Track({Key(0, 0), Key(1, 1)});
  for (auto bad : {+[](ComplexityOptions& o) { o.max_step_s = 0; },
                   +[](ComplexityOptions& o) { o.max_step_s = std::nan(""); },
                   +[](ComplexityOptions& o) { o.joint_threshold_rad = -1; },
                   +[](ComplexityOptions& o) { o.effector_threshold_m = std::numeric_limits<double>::infinity(); },
                   +[](ComplexityOptions& o) { o.min_steps_per_span = 0; }}) {
    ComplexityOptions o;
    bad(o);
    auto c = MeasureComplexity(skel, track, o);
    ASSERT_FALSE(c.has_value());
    EXPECT_EQ(c.error().code, ErrorCode::kInvalidArgument);
  }
  Pose broken = Pose::Rest(skel);
  broken.local_rotations[3] = QuatFromWxyz(0, 0, 0, 0);
  EXPECT_FALSE(MeasurePoseChange(skel, Pose::Rest(skel), broken).has_value());
}

}  // namespace
}  // namespace pb
