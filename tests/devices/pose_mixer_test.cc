// Several sources on one skeleton: a pose (puppet) source and an IK (touch)
// source under each mixing rule.
#include "devices/pose_mixer.h"

#include <gtest/gtest.h>

#include "core/kinematics/ik_solver.h"
#include "core/math/quat.h"
#include "core/skeleton/default_humanoid.h"

namespace pb {
namespace {

constexpr double kDeg = 3.141592653589793 / 180.0;

class PoseMixerTest : public ::testing::Test {
 protected:
  PoseMixerTest() : skel_(DefaultHumanoid()), arm_(skel_.FindChain("l_arm")) {}

  int J(const char* name) const { return *skel_.FindJoint(name); }

  // The puppet: every joint of the body and both arms bent a little, the
  // left elbow by `elbow_deg`, the chest by `chest_deg`.
  Pose Puppet(double elbow_deg, double chest_deg = 0.0) const {
    Pose p = Pose::Rest(skel_);
    p.local_rotations[static_cast<size_t>(J("waist"))] = AxisAngle(Vec3::UnitY(), 10 * kDeg);
    p.local_rotations[static_cast<size_t>(J("chest"))] = AxisAngle(Vec3::UnitX(), chest_deg * kDeg);
    p.local_rotations[static_cast<size_t>(J("l_elbow"))] = AxisAngle(Vec3::UnitX(), elbow_deg * kDeg);
    p.local_rotations[static_cast<size_t>(J("r_elbow"))] = AxisAngle(Vec3::UnitX(), 30 * kDeg);
    return p;
  }

  PoseCommand Grab(const Vec3& target) const {
    PoseCommand c;
    c.ik_targets.push_back(IkTarget{"l_arm", target, std::nullopt, std::nullopt, 1.0});
    return c;
  }

  Vec3 Hand(const Pose& p) const { return EffectorPosition(skel_, *arm_, p); }

  double ElbowDeg(const Pose& p) const {
    return AngleBetween(p.local_rotations[static_cast<size_t>(J("l_elbow"))], Quat::Identity()) / kDeg;
  }

  Skeleton skel_;
  const Chain* arm_;
  const Vec3 target_{0.30, 1.10, 0.20};
};

TEST_F(PoseMixerTest, SplitsTheSkeletonIntoChainsAndTheBody) {
  auto m = PoseMixer::Create(skel_, {});
  ASSERT_TRUE(m) << m.error().ToString();
  EXPECT_EQ(m->regions(), (std::vector<std::string>{"body", "l_arm", "r_arm", "l_leg", "r_leg"}));
  EXPECT_EQ(m->region_of(J("chest")), "body");
  EXPECT_EQ(m->region_of(J("head")), "body");
  EXPECT_EQ(m->region_of(J("l_wrist")), "l_arm");
  EXPECT_EQ(m->region_of(J("r_knee")), "r_leg");

  MixConfig bad;
  bad.owners["tail"] = "touch";
  auto b = PoseMixer::Create(skel_, bad);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("'tail', which is not a region (body, l_arm, r_arm, l_leg, r_leg)"),
            std::string::npos)
      << b.error().message;
}

TEST_F(PoseMixerTest, OwnershipGivesEachRegionToItsOwnerOnly) {
  MixConfig c;
  c.owners["l_arm"] = "touch";
  c.default_owner = "puppet";
  auto m = PoseMixer::Create(skel_, c);
  ASSERT_TRUE(m);
  ASSERT_TRUE(m->OfferPose("puppet", Puppet(45.0), 0.0));
  EXPECT_NEAR(ElbowDeg(m->pose()), 0.0, 1e-9) << "the puppet does not own the left arm";
  ASSERT_TRUE(m->OfferCommand("touch", Grab(target_), 0.01));
  EXPECT_LT((Hand(m->pose()) - target_).norm(), 1e-5);
  // The body and the other arm are the puppet's.
  EXPECT_NEAR(AngleBetween(m->pose().local_rotations[static_cast<size_t>(J("waist"))],
                           AxisAngle(Vec3::UnitY(), 10 * kDeg)),
              0.0, 1e-12);
  EXPECT_NEAR(AngleBetween(m->pose().local_rotations[static_cast<size_t>(J("r_elbow"))],
                           AxisAngle(Vec3::UnitX(), 30 * kDeg)),
              0.0, 1e-12);
  // The touch cannot move what it does not own.
  PoseCommand right;
  right.ik_targets.push_back(IkTarget{"r_arm", Vec3(-0.3, 1.1, 0.2), std::nullopt, std::nullopt, 1.0});
  const Pose before = m->pose();
  ASSERT_TRUE(m->OfferCommand("touch", right, 0.02));
  EXPECT_NEAR(AngleBetween(m->pose().local_rotations[static_cast<size_t>(J("r_elbow"))],
                           before.local_rotations[static_cast<size_t>(J("r_elbow"))]),
              0.0, 1e-12);
  EXPECT_EQ(m->owner("l_arm"), "touch");
  EXPECT_EQ(m->owner("body"), "puppet");
}

TEST_F(PoseMixerTest, AHeldHandStaysPutWhileThePuppetBendsTheTorso) {
  MixConfig c;
  c.owners["l_arm"] = "touch";
  c.default_owner = "puppet";
  auto m = PoseMixer::Create(skel_, c);
  ASSERT_TRUE(m);
  ASSERT_TRUE(m->OfferPose("puppet", Puppet(0.0), 0.0));
  ASSERT_TRUE(m->OfferCommand("touch", Grab(target_), 0.01));
  // The annotator leans the puppet's chest forward 15 degrees; no new
  // touch frame comes (the finger is still), yet the hand stays on target.
  ASSERT_TRUE(m->OfferPose("puppet", Puppet(0.0, 15.0), 0.02));
  EXPECT_LT((Hand(m->pose()) - target_).norm(), 1e-5);
  // The shoulder did move with the chest, so the arm was solved again.
  Pose leaned_only = Puppet(0.0, 15.0);
  EXPECT_GT((Hand(leaned_only) - Hand(Puppet(0.0))).norm(), 0.01);
}

TEST_F(PoseMixerTest, TheLastWriterWinsAndAStillPuppetTakesNothingBack) {
  MixConfig c;
  c.rule = MixRule::kLastWriter;
  auto m = PoseMixer::Create(skel_, c);
  ASSERT_TRUE(m);
  ASSERT_TRUE(m->OfferPose("puppet", Puppet(20.0), 0.0));
  EXPECT_EQ(m->owner("l_arm"), "puppet");
  EXPECT_NEAR(ElbowDeg(m->pose()), 20.0, 1e-9);
  ASSERT_TRUE(m->OfferCommand("touch", Grab(target_), 0.1));
  EXPECT_EQ(m->owner("l_arm"), "touch");
  // The puppet keeps streaming the same pose: it moved nothing.
  for (int k = 1; k <= 10; ++k) ASSERT_TRUE(m->OfferPose("puppet", Puppet(20.0), 0.1 + 0.01 * k));
  EXPECT_EQ(m->owner("l_arm"), "touch");
  EXPECT_LT((Hand(m->pose()) - target_).norm(), 1e-5);
  // The finger lifts: the hand stays where it was put.
  ASSERT_TRUE(m->OfferCommand("touch", PoseCommand{}, 0.3));
  ASSERT_TRUE(m->OfferPose("puppet", Puppet(20.0), 0.31));
  EXPECT_LT((Hand(m->pose()) - target_).norm(), 1e-5);
  // The annotator bends the puppet's elbow slowly, 0.1 degree a frame:
  // under the 0.5 degree threshold per frame, but it adds up.
  int frames = 0;
  while (m->owner("l_arm") != "puppet" && frames < 20) {
    ++frames;
    ASSERT_TRUE(m->OfferPose("puppet", Puppet(20.0 + 0.1 * frames), 0.31 + 0.01 * frames));
  }
  EXPECT_EQ(m->owner("l_arm"), "puppet");
  EXPECT_EQ(frames, 5);  // 0.5 degrees moved passes the 0.0087 rad (0.4985 degree) threshold
  EXPECT_NEAR(ElbowDeg(m->pose()), 20.0 + 0.1 * frames, 1e-9);
  // The body was the puppet's throughout.
  EXPECT_EQ(m->owner("body"), "puppet");
}

TEST_F(PoseMixerTest, PriorityLetsTheHigherSourceHoldARegionWhileItIsActive) {
  MixConfig c;
  c.rule = MixRule::kPriority;
  c.priorities["puppet"] = 10;
  c.hold_s = 0.5;
  auto m = PoseMixer::Create(skel_, c);
  ASSERT_TRUE(m);
  // The puppet's arm is moving: the touch cannot take it.
  for (int k = 0; k <= 10; ++k) ASSERT_TRUE(m->OfferPose("puppet", Puppet(20.0 + k), 0.01 * k));
  ASSERT_TRUE(m->OfferCommand("touch", Grab(target_), 0.1));
  EXPECT_EQ(m->owner("l_arm"), "puppet");
  EXPECT_NEAR(ElbowDeg(m->pose()), 30.0, 1e-9);
  // Held still for longer than hold_s, the puppet is no longer active on
  // the arm, and the finger (still down) gets it.
  ASSERT_TRUE(m->OfferPose("puppet", Puppet(30.0), 0.7));
  ASSERT_TRUE(m->OfferCommand("touch", Grab(target_), 0.71));
  EXPECT_EQ(m->owner("l_arm"), "touch");
  EXPECT_LT((Hand(m->pose()) - target_).norm(), 1e-5);
  // The puppet moves again: being higher, it takes the arm back at once.
  ASSERT_TRUE(m->OfferPose("puppet", Puppet(35.0), 0.8));
  EXPECT_EQ(m->owner("l_arm"), "puppet");
  EXPECT_NEAR(ElbowDeg(m->pose()), 35.0, 1e-9);
}

TEST_F(PoseMixerTest, RefusesPosesOfAnotherSizeAndSourcesThatChangeKind) {
  auto m = PoseMixer::Create(skel_, {});
  ASSERT_TRUE(m);
  auto r = m->OfferPose("puppet", Pose{}, 0.0);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("has 0 joints; the skeleton has 17"), std::string::npos)
      << r.error().message;
  ASSERT_TRUE(m->OfferPose("puppet", Puppet(10.0), 0.0));
  auto c = m->OfferCommand("puppet", Grab(target_), 0.1);
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().code, ErrorCode::kInvalidArgument);
}

TEST_F(PoseMixerTest, RefusesTargetsForChainsTheSkeletonLacks) {
  auto m = PoseMixer::Create(skel_, {});
  ASSERT_TRUE(m);
  PoseCommand c;
  c.ik_targets.push_back(IkTarget{"tail", Vec3::Zero(), std::nullopt, std::nullopt, 1.0});
  auto r = m->OfferCommand("touch", c, 0.0);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
}

}  // namespace
}  // namespace pb
