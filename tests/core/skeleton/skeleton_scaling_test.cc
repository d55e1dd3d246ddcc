// Scaling the skeleton to a speaker: proportional by height, segment lengths
// where given, feet on the floor, and clear errors for impossible bodies.
#include "core/skeleton/skeleton_scaling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>
#include <limits>
#include <random>
#include <string>

#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

std::vector<Transform> RestModels(const Skeleton& s, const Pose& pose) {
  std::vector<Transform> m(static_cast<size_t>(s.num_joints()));
  EXPECT_TRUE(LocalToModel(s, pose, m));
  return m;
}

Skeleton Build(const RawSkeleton& raw) {
  auto s = BuildSkeleton(raw);
  EXPECT_TRUE(s.has_value()) << s.error().ToString();
  return std::move(s).value();
}

SpeakerMeasurements Speaker(double height_m) {
  SpeakerMeasurements m;
  m.height_m = height_m;
  return m;
}

size_t J(const Skeleton& s, const char* name) { return static_cast<size_t>(*s.FindJoint(name)); }

TEST(SkeletonScaling, HeightAloneScalesEveryLengthAndKeepsAnglesAndChains) {
  const RawSkeleton source = DefaultHumanoidRaw();
  auto scaled = ScaleToSpeaker(source, Speaker(1.55));
  ASSERT_TRUE(scaled.has_value()) << scaled.error().ToString();
  const Skeleton a = DefaultHumanoid();
  const Skeleton b = Build(*scaled);
  const double s = 1.55 / 1.75;
  ASSERT_EQ(a.num_joints(), b.num_joints());
  for (int j = 0; j < a.num_joints(); ++j) {
    const auto u = static_cast<size_t>(j);
    EXPECT_EQ(a.name(j), b.name(j));
    EXPECT_EQ(a.parent(j), b.parent(j));
    EXPECT_VEC3_NEAR(s * a.rest_locals()[u].translation_m, b.rest_locals()[u].translation_m,
                     1e-15);
    EXPECT_QUAT_NEAR(a.rest_locals()[u].rotation, b.rest_locals()[u].rotation, 0.0);
    EXPECT_EQ(a.limits()[u].type, b.limits()[u].type);
    EXPECT_EQ(a.limits()[u].swing_a_pos_rad, b.limits()[u].swing_a_pos_rad);
    EXPECT_EQ(a.limits()[u].max_rad, b.limits()[u].max_rad);
  }
  ASSERT_EQ(a.chains().size(), b.chains().size());
  for (size_t c = 0; c < a.chains().size(); ++c) {
    EXPECT_EQ(a.chains()[c].joints, b.chains()[c].joints);
    EXPECT_VEC3_NEAR(s * a.chains()[c].effector_offset_m, b.chains()[c].effector_offset_m, 1e-15);
  }
  // Any pose: every model position of the scaled figure is s times the
  // original's (with the root translation scaled too).
  std::mt19937 rng(4);
  std::normal_distribution<double> n;
  Pose pose = Pose::Rest(a);
  for (Quat& q : pose.local_rotations) q = QuatFromWxyz(n(rng), n(rng), n(rng), n(rng)).normalized();
  Pose scaled_pose = pose;
  scaled_pose.root_translation_m *= s;
  const auto ma = RestModels(a, pose), mb = RestModels(b, scaled_pose);
  for (size_t j = 0; j < ma.size(); ++j) {
    EXPECT_VEC3_NEAR(s * ma[j].translation_m, mb[j].translation_m, 1e-14) << a.name(int(j));
  }
}

TEST(SkeletonScaling, SegmentLengthsOverrideBothSidesAndKeepTheirDirection) {
  SpeakerMeasurements m = Speaker(1.80);
  m.upper_arm_m = 0.33;
  m.forearm_m = 0.25;
  m.hand_m = 0.09;
  m.thigh_m = 0.47;
  m.shank_m = 0.44;
  auto raw = ScaleToSpeaker(DefaultHumanoidRaw(), m);
  ASSERT_TRUE(raw.has_value()) << raw.error().ToString();
  const Skeleton s = Build(*raw);
  const Skeleton d = DefaultHumanoid();
  const struct {
    const char* joint;
    double length;
  } expect[] = {{"l_elbow", 0.33}, {"r_elbow", 0.33}, {"l_wrist", 0.25}, {"r_wrist", 0.25},
                {"l_knee", 0.47},  {"r_knee", 0.47},  {"l_ankle", 0.44}, {"r_ankle", 0.44}};
  for (const auto& e : expect) {
    const Vec3 t = s.rest_locals()[J(s, e.joint)].translation_m;
    EXPECT_NEAR(t.norm(), e.length, 1e-15) << e.joint;
    EXPECT_VEC3_NEAR(d.rest_locals()[J(d, e.joint)].translation_m.normalized(), t.normalized(),
                     1e-15);
  }
  for (const Chain& c : s.chains()) {
    if (c.name == "l_arm" || c.name == "r_arm") {
      EXPECT_NEAR(c.effector_offset_m.norm(), 0.09, 1e-15) << c.name;
    }
  }
  // What was not given follows the height: the neck, the spine.
  EXPECT_VEC3_NEAR(d.rest_locals()[J(d, "neck")].translation_m * (1.80 / 1.75),
                   s.rest_locals()[J(s, "neck")].translation_m, 1e-15);
}

TEST(SkeletonScaling, LongerLegsLiftThePelvisSoTheFeetStayOnTheFloor) {
  SpeakerMeasurements proportional = Speaker(1.80);
  SpeakerMeasurements long_legs = proportional;
  long_legs.thigh_m = 0.50;
  long_legs.shank_m = 0.46;
  const Skeleton p = Build(*ScaleToSpeaker(DefaultHumanoidRaw(), proportional));
  const Skeleton l = Build(*ScaleToSpeaker(DefaultHumanoidRaw(), long_legs));
  const auto mp = RestModels(p, Pose::Rest(p)), ml = RestModels(l, Pose::Rest(l));
  for (const char* ankle : {"l_ankle", "r_ankle"}) {
    EXPECT_NEAR(mp[J(p, ankle)].translation_m.y(), ml[J(l, ankle)].translation_m.y(), 1e-14);
  }
  const double proportional_leg = (0.43 + 0.40) * 1.80 / 1.75;
  EXPECT_NEAR(ml[0].translation_m.y() - mp[0].translation_m.y(), 0.96 - proportional_leg, 1e-14);
}

TEST(SkeletonScaling, WidthsMoveThePairApartAboutTheirMidpoint) {
  SpeakerMeasurements m = Speaker(1.75);
  m.shoulder_width_m = 0.44;
  m.hip_width_m = 0.20;
  const Skeleton s = Build(*ScaleToSpeaker(DefaultHumanoidRaw(), m));
  const Skeleton d = DefaultHumanoid();
  const auto ms = RestModels(s, Pose::Rest(s)), md = RestModels(d, Pose::Rest(d));
  for (auto [l, r, w] : {std::tuple{"l_shoulder", "r_shoulder", 0.44},
                         std::tuple{"l_hip", "r_hip", 0.20}}) {
    const Vec3 ls = ms[J(s, l)].translation_m, rs = ms[J(s, r)].translation_m;
    EXPECT_NEAR((ls - rs).norm(), w, 1e-15) << l;
    EXPECT_VEC3_NEAR(0.5 * (md[J(d, l)].translation_m + md[J(d, r)].translation_m),
                     0.5 * (ls + rs), 1e-15);
  }
  // The arms hang from the moved shoulders unchanged.
  EXPECT_VEC3_NEAR(d.rest_locals()[J(d, "l_elbow")].translation_m,
                   s.rest_locals()[J(s, "l_elbow")].translation_m, 1e-15);
}

TEST(SkeletonScaling, RefusesNonPositiveAndAbsurdValuesWithAHint) {
  const RawSkeleton d = DefaultHumanoidRaw();
  for (double h : {0.0, -1.7, std::nan(""), std::numeric_limits<double>::infinity()}) {
    auto r = ScaleToSpeaker(d, Speaker(h));
    ASSERT_FALSE(r.has_value()) << h;
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument) << h;
    EXPECT_NE(r.error().message.find("height_m"), std::string::npos);
  }
  auto cm = ScaleToSpeaker(d, Speaker(172));
  ASSERT_FALSE(cm.has_value());
  EXPECT_EQ(cm.error().code, ErrorCode::kOutOfRange);
  EXPECT_NE(cm.error().message.find("centimetres?"), std::string::npos) << cm.error().message;
  EXPECT_FALSE(ScaleToSpeaker(d, Speaker(0.2)).has_value());
  SpeakerMeasurements m = Speaker(1.8);
  m.forearm_m = 260;  // millimetres
  auto mm = ScaleToSpeaker(d, m);
  ASSERT_FALSE(mm.has_value());
  EXPECT_EQ(mm.error().code, ErrorCode::kOutOfRange);
  EXPECT_NE(mm.error().message.find("forearm_m"), std::string::npos);
  EXPECT_NE(mm.error().message.find("millimetres?"), std::string::npos) << mm.error().message;
  m.forearm_m = 0.05;  // a fifth of a forearm: no person
  EXPECT_EQ(ScaleToSpeaker(d, m).error().code, ErrorCode::kOutOfRange);
  m.forearm_m = -0.25;
  EXPECT_EQ(ScaleToSpeaker(d, m).error().code, ErrorCode::kInvalidArgument);
  m.forearm_m.reset();
  m.shoulder_width_m = 0.0;
  EXPECT_EQ(ScaleToSpeaker(d, m).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(ScaleToSpeaker(d, Speaker(1.8), 0.0).error().code, ErrorCode::kInvalidArgument);
}

TEST(SkeletonScaling, OtherSkeletonsScaleByHeightAndNameWhatTheyLack) {
  RawSkeleton raw;
  raw.roots.push_back(
      RawJoint{"hips", {Vec3(0, 1, 0), Quat::Identity()},
               {RawJoint{"spine", {Vec3(0, 0.3, 0), Quat::Identity()}, {}, JointLimit::Free()}},
               JointLimit::Free()});
  auto scaled = ScaleToSpeaker(raw, Speaker(0.9), 1.8);
  ASSERT_TRUE(scaled.has_value());
  EXPECT_VEC3_NEAR(Vec3(0, 0.5, 0), scaled->roots[0].rest_local.translation_m, 1e-15);
  EXPECT_VEC3_NEAR(Vec3(0, 0.15, 0), scaled->roots[0].children[0].rest_local.translation_m, 1e-15);
  SpeakerMeasurements m = Speaker(0.9);
  m.upper_arm_m = 0.15;
  auto missing = ScaleToSpeaker(raw, m, 1.8);
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message.find("'l_elbow'"), std::string::npos) << missing.error().message;
}

}  // namespace
}  // namespace pb
