#include "core/skeleton/skeleton.h"

#include <gtest/gtest.h>

#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"

namespace pb {
namespace {

TEST(DefaultHumanoid, HasTheHAnimJointsParentsFirst) {
  const Skeleton s = DefaultHumanoid();
  const char* expected[] = {"pelvis_root", "waist",   "chest",      "neck",
                            "head",        "l_shoulder", "l_elbow", "l_wrist",
                            "r_shoulder",  "r_elbow", "r_wrist",    "l_hip",
                            "l_knee",      "l_ankle", "r_hip",      "r_knee",
                            "r_ankle"};
  ASSERT_EQ(s.num_joints(), 17);
  for (int j = 0; j < s.num_joints(); ++j) {
    EXPECT_EQ(s.name(j), expected[j]);
    EXPECT_LT(s.parent(j), j) << "parents come before children";
  }
  EXPECT_EQ(s.parent(*s.FindJoint("l_elbow")), *s.FindJoint("l_shoulder"));
  EXPECT_EQ(s.parent(*s.FindJoint("head")), *s.FindJoint("neck"));
}

TEST(DefaultHumanoid, HasArmChains) {
  const Skeleton s = DefaultHumanoid();
  const Chain* l = s.FindChain("l_arm");
  ASSERT_NE(l, nullptr);
  ASSERT_EQ(l->joints.size(), 3u);
  EXPECT_EQ(s.name(l->joints[0]), "l_shoulder");
  EXPECT_EQ(s.name(l->joints[2]), "l_wrist");
  EXPECT_NE(s.FindChain("r_arm"), nullptr);
  EXPECT_EQ(s.FindChain("tail"), nullptr);
}

TEST(DefaultHumanoid, HasAdultProportionsYUp) {
  const Skeleton s = DefaultHumanoid();
  const Pose rest = Pose::Rest(s);
  std::vector<Transform> m(static_cast<size_t>(s.num_joints()));
  ASSERT_TRUE(LocalToModel(s, rest, m));
  auto pos = [&](const char* n) { return m[static_cast<size_t>(*s.FindJoint(n))].translation_m; };
  EXPECT_GT(pos("head").y(), 1.5);
  EXPECT_LT(pos("head").y(), 1.75);
  EXPECT_GT(pos("l_shoulder").x(), 0.1) << "the figure's left is +X";
  EXPECT_LT(pos("r_shoulder").x(), -0.1);
  EXPECT_NEAR((pos("l_elbow") - pos("l_shoulder")).norm(), 0.30, 1e-12);
  EXPECT_GT(pos("l_ankle").y(), 0.0);
  EXPECT_LT(pos("l_ankle").y(), 0.15);
}

TEST(SkeletonBuilder, RejectsDuplicateNames) {
  RawSkeleton raw;
  raw.roots.push_back({"a", {}, {{"b", {}, {}}, {"b", {}, {}}}});
  auto s = BuildSkeleton(raw);
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find("'b' appears twice"), std::string::npos);
}

TEST(SkeletonBuilder, RejectsEmptySkeletonAndEmptyName) {
  EXPECT_FALSE(BuildSkeleton(RawSkeleton{}).has_value());
  RawSkeleton raw;
  raw.roots.push_back({"", {}, {}});
  EXPECT_FALSE(BuildSkeleton(raw).has_value());
}

TEST(SkeletonBuilder, RejectsNonUnitRestRotation) {
  RawSkeleton raw;
  Transform t;
  t.rotation = QuatFromWxyz(0, 0, 0, 0);
  raw.roots.push_back({"a", t, {}});
  auto s = BuildSkeleton(raw);
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("unit quaternion"), std::string::npos);
}

TEST(SkeletonBuilder, RejectsChainWhoseTipIsNotADescendant) {
  RawSkeleton raw = DefaultHumanoidRaw();
  raw.chains.push_back({"bad", "l_shoulder", "r_wrist"});
  auto s = BuildSkeleton(raw);
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("does not descend"), std::string::npos);
  raw.chains.back() = {"bad", "l_shoulder", "nope"};
  EXPECT_FALSE(BuildSkeleton(raw).has_value());
}

TEST(Skeleton, ToRawRebuildsTheSameSkeleton) {
  const Skeleton a = DefaultHumanoid();
  auto b = BuildSkeleton(a.ToRaw());
  ASSERT_TRUE(b.has_value());
  ASSERT_EQ(a.num_joints(), b->num_joints());
  for (int j = 0; j < a.num_joints(); ++j) {
    EXPECT_EQ(a.name(j), b->name(j));
    EXPECT_EQ(a.parent(j), b->parent(j));
    EXPECT_EQ(a.rest_locals()[static_cast<size_t>(j)].translation_m,
              b->rest_locals()[static_cast<size_t>(j)].translation_m);
  }
  EXPECT_EQ(b->chains().size(), 4u);
}

}  // namespace
}  // namespace pb
