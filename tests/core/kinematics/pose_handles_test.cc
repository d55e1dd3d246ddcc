#include "core/kinematics/pose_handles.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/joint_limits.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// A uniformly random rotation inside a ball or hinge limit (rejection
// sampling in the limit's swing-twist coordinates).
Quat RandomWithin(const JointLimit& l, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto in = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  if (l.type == JointType::kHinge) return AxisAngle(l.hinge_axis, in(l.min_rad, l.max_rad));
  const Vec3 b = l.twist_axis.cross(l.swing_axis_a);
  for (;;) {
    const double sa = in(-l.swing_a_neg_rad, l.swing_a_pos_rad);
    const double sb = in(-l.swing_b_neg_rad, l.swing_b_pos_rad);
    const double ra = sa >= 0 ? l.swing_a_pos_rad : l.swing_a_neg_rad;
    const double rb = sb >= 0 ? l.swing_b_pos_rad : l.swing_b_neg_rad;
    if ((sa / ra) * (sa / ra) + (sb / rb) * (sb / rb) > 1.0) continue;
    const Vec3 rv = sa * l.swing_axis_a + sb * b;
    const Quat swing = rv.norm() > 0 ? AxisAngle(rv.normalized(), rv.norm()) : Quat::Identity();
    const Quat q = swing * AxisAngle(l.twist_axis, in(l.twist_min_rad, l.twist_max_rad));
    if (WithinLimit(l, q, 0.0)) return q;
  }
}

Pose RandomArmPose(const Skeleton& s, const Chain& c, std::mt19937& rng) {
  Pose p = Pose::Rest(s);
  for (int j : c.joints) {
    p.local_rotations[static_cast<size_t>(j)] = RandomWithin(s.limits()[static_cast<size_t>(j)], rng);
  }
  return p;
}

Transform Model(const Skeleton& s, const Pose& p, int joint) {
  std::vector<Transform> m(static_cast<size_t>(s.num_joints()));
  EXPECT_TRUE(LocalToModel(s, p, m));
  return m[static_cast<size_t>(joint)];
}

bool ChainWithinLimits(const Skeleton& s, const Chain& c, const Pose& p) {
  for (int j : c.joints) {
    if (!WithinLimit(s.limits()[static_cast<size_t>(j)], p.local_rotations[static_cast<size_t>(j)])) {
      return false;
    }
  }
  return true;
}

double Wrap(double a) { return std::remainder(a, 2 * kPi); }

bool Inside(const std::vector<SwivelInterval>& iv, double x, double margin) {
  for (const SwivelInterval& v : iv) {
    if (x >= v.lo_rad + margin && x <= v.hi_rad - margin) return true;
  }
  return false;
}

TEST(SetSwivel, KeepsTheWristAndTheHandWithinTheAllowedRange) {
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> any(-kPi, kPi);
  double worst_wrist_m = 0.0, worst_hand_rad = 0.0;
  int inside = 0, clamped = 0;
  for (int i = 0; i < 1000; ++i) {
    const Chain& c = s.chains()[static_cast<size_t>(i % 2)];
    const int wrist = c.joints[2];
    const Pose pose = RandomArmPose(s, c, rng);
    const auto iv = *AllowedSwivelIntervals(s, pose, c.name);
    const double want = any(rng);
    auto r = SetSwivel(s, pose, c.name, want);
    ASSERT_TRUE(r.has_value()) << r.error().ToString();
    EXPECT_TRUE(ChainWithinLimits(s, c, r->pose)) << i;
    const Transform before = Model(s, pose, wrist), after = Model(s, r->pose, wrist);
    worst_wrist_m = std::max(worst_wrist_m, (before.translation_m - after.translation_m).norm());
    worst_hand_rad = std::max(worst_hand_rad, AngleBetween(before.rotation, after.rotation));
    const double got = *GetSwivel(s, r->pose, c.name);
    if (Inside(iv, want, 1e-6)) {
      EXPECT_FALSE(r->clamped) << r->note;
      EXPECT_NEAR(Wrap(got - want), 0.0, 1e-9);
      ++inside;
    } else if (!Inside(iv, want, -1e-6)) {
      // Outside: the nearest allowed swivel, a boundary of an interval.
      EXPECT_TRUE(r->clamped);
      EXPECT_NE(r->note.find("not allowed"), std::string::npos) << r->note;
      EXPECT_TRUE(Inside(iv, got, -1e-6)) << got;
      double nearest = 1e300;
      for (const SwivelInterval& v : iv) {
        nearest = std::min({nearest, std::abs(Wrap(v.lo_rad - want)), std::abs(Wrap(v.hi_rad - want))});
      }
      EXPECT_NEAR(std::abs(Wrap(got - want)), nearest, 1e-6);
      ++clamped;
    }
    // Shoulder and elbow move; nothing else does.
    for (int j = 0; j < s.num_joints(); ++j) {
      if (j == c.joints[0] || j == c.joints[1] || j == c.joints[2]) continue;
      EXPECT_EQ(pose.local_rotations[static_cast<size_t>(j)].coeffs(),
                r->pose.local_rotations[static_cast<size_t>(j)].coeffs());
    }
  }
  EXPECT_LT(worst_wrist_m, 1e-9);
  EXPECT_LT(worst_hand_rad, 1e-9);
  EXPECT_GT(inside, 150);
  EXPECT_GT(clamped, 150);
}

TEST(SetSwivel, RoundTripRestoresThePose) {
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(2);
  const Chain& c = *s.FindChain("l_arm");
  int n = 0;
  for (int i = 0; i < 300; ++i) {
    const Pose pose = RandomArmPose(s, c, rng);
    const double own = *GetSwivel(s, pose, "l_arm");
    const auto iv = *AllowedSwivelIntervals(s, pose, "l_arm");
    const double other = own + 5 * kDeg;
    if (!Inside(iv, other, 1e-6)) continue;
    auto there = SetSwivel(s, pose, "l_arm", other);
    ASSERT_TRUE(there.has_value());
    auto back = SetSwivel(s, there->pose, "l_arm", own);
    ASSERT_TRUE(back.has_value());
    EXPECT_FALSE(back->clamped);
    for (int j : c.joints) {
      EXPECT_QUAT_NEAR(pose.local_rotations[static_cast<size_t>(j)],
                       back->pose.local_rotations[static_cast<size_t>(j)], 1e-7)
          << s.name(j) << " case " << i;
    }
    ++n;
  }
  EXPECT_GT(n, 100);
}

TEST(BendElbow, MovesOnlyTheForearmAndHand) {
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(3);
  const Chain& c = *s.FindChain("r_arm");
  const int sh = c.joints[0], el = c.joints[1], wr = c.joints[2];
  for (int i = 0; i < 200; ++i) {
    const Pose pose = RandomArmPose(s, c, rng);
    const double before = *GetElbowAngle(s, pose, "r_arm");
    auto r = BendElbow(s, pose, "r_arm", -10 * kDeg);
    ASSERT_TRUE(r.has_value());
    const double wanted = before - 10 * kDeg;
    const double expected = std::max(wanted, -150 * kDeg);
    EXPECT_NEAR(*GetElbowAngle(s, r->pose, "r_arm"), expected, 1e-12);
    EXPECT_EQ(r->clamped, wanted < -150 * kDeg);
    // The shoulder and the wrist keep their local rotations, so the upper
    // arm (shoulder and elbow positions) does not move and the hand turns
    // with the forearm.
    EXPECT_EQ(pose.local_rotations[static_cast<size_t>(sh)].coeffs(),
              r->pose.local_rotations[static_cast<size_t>(sh)].coeffs());
    EXPECT_EQ(pose.local_rotations[static_cast<size_t>(wr)].coeffs(),
              r->pose.local_rotations[static_cast<size_t>(wr)].coeffs());
    EXPECT_VEC3_NEAR(Model(s, pose, el).translation_m, Model(s, r->pose, el).translation_m, 1e-15);
    EXPECT_TRUE(ChainWithinLimits(s, c, r->pose));
    // The wrist moved on a circle about the elbow.
    const Vec3 e = Model(s, pose, el).translation_m;
    EXPECT_NEAR((Model(s, pose, wr).translation_m - e).norm(),
                (Model(s, r->pose, wr).translation_m - e).norm(), 1e-12);
  }
  // Absolute angles, clamped at both ends of the hinge.
  const Pose rest = Pose::Rest(s);
  EXPECT_NEAR(*GetElbowAngle(s, BendElbow(s, rest, "r_arm", -90 * kDeg, ElbowBend::kTo)->pose,
                             "r_arm"),
              -90 * kDeg, 1e-12);
  auto over = BendElbow(s, rest, "r_arm", 30 * kDeg, ElbowBend::kTo);
  EXPECT_TRUE(over->clamped);
  EXPECT_NE(over->note.find("limited"), std::string::npos);
  EXPECT_NEAR(*GetElbowAngle(s, over->pose, "r_arm"), 5 * kDeg, 1e-12);
  EXPECT_EQ(BendElbow(s, rest, "r_arm", NAN).error().code, ErrorCode::kInvalidArgument);
}

TEST(SetHandOrientation, SetsReachableOrientationsAndClampsTheRest) {
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(4);
  const Chain& c = *s.FindChain("l_arm");
  const int el = c.joints[1], wr = c.joints[2];
  const JointLimit& wrist = s.limits()[static_cast<size_t>(wr)];
  int limited = 0;
  for (int i = 0; i < 300; ++i) {
    const Pose pose = RandomArmPose(s, c, rng);
    const Quat forearm = Model(s, pose, el).rotation;
    // Within the limit: exactly that orientation, model or local.
    const Quat local = RandomWithin(wrist, rng);
    auto m = SetHandOrientation(s, pose, "l_arm", forearm * local, HandFrame::kModel);
    ASSERT_TRUE(m.has_value());
    EXPECT_FALSE(m->clamped) << m->note;
    EXPECT_QUAT_NEAR(Quat(forearm * local), Model(s, m->pose, wr).rotation, 1e-12);
    auto l = SetHandOrientation(s, pose, "l_arm", local, HandFrame::kLocal);
    EXPECT_QUAT_NEAR(local, l->pose.local_rotations[static_cast<size_t>(wr)], 1e-12);
    // Shoulder and elbow stay.
    for (int j : {c.joints[0], el}) {
      EXPECT_EQ(pose.local_rotations[static_cast<size_t>(j)].coeffs(),
                m->pose.local_rotations[static_cast<size_t>(j)].coeffs());
    }
    // Any orientation: within the limit afterwards, the nearest allowed.
    std::normal_distribution<double> g;
    const Quat wild = QuatFromWxyz(g(rng), g(rng), g(rng), g(rng)).normalized();
    auto w = SetHandOrientation(s, pose, "l_arm", wild, HandFrame::kModel);
    ASSERT_TRUE(w.has_value());
    EXPECT_TRUE(ChainWithinLimits(s, c, w->pose));
    const Quat want_local = forearm.conjugate() * wild;
    EXPECT_EQ(w->clamped, !WithinLimit(wrist, want_local));
    EXPECT_QUAT_NEAR(ClampToLimit(wrist, want_local),
                     w->pose.local_rotations[static_cast<size_t>(wr)], 1e-12);
    limited += w->clamped ? 1 : 0;
  }
  EXPECT_GT(limited, 100);
  EXPECT_EQ(SetHandOrientation(s, Pose::Rest(s), "l_arm", QuatFromWxyz(0, 0, 0, 0)).error().code,
            ErrorCode::kInvalidArgument);
}

TEST(ResetToNeutral, RestoresTheChainOrTheWholeSkeleton) {
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(5);
  const Chain& l = *s.FindChain("l_arm");
  const Chain& r = *s.FindChain("r_arm");
  Pose pose = RandomArmPose(s, l, rng);
  for (int j : r.joints) {
    pose.local_rotations[static_cast<size_t>(j)] = RandomWithin(s.limits()[static_cast<size_t>(j)], rng);
  }
  pose.root_translation_m = Vec3(0.1, 0.9, 0.2);
  auto reset = ResetToNeutral(s, pose, "l_arm");
  ASSERT_TRUE(reset.has_value());
  for (int j = 0; j < s.num_joints(); ++j) {
    const auto u = static_cast<size_t>(j);
    const bool in_l = j == l.joints[0] || j == l.joints[1] || j == l.joints[2];
    EXPECT_EQ(reset->local_rotations[u].coeffs(),
              (in_l ? s.rest_locals()[u].rotation : pose.local_rotations[u]).coeffs())
        << s.name(j);
  }
  EXPECT_EQ(reset->root_translation_m, pose.root_translation_m);
  EXPECT_NEAR(*GetSwivel(s, *reset, "l_arm"), 0.0, 1e-12);
  // Legs are chains too.
  EXPECT_TRUE(ResetToNeutral(s, pose, "r_leg").has_value());
  const Pose all = ResetToNeutral(s);
  const Pose rest = Pose::Rest(s);
  for (int j = 0; j < s.num_joints(); ++j) {
    EXPECT_EQ(all.local_rotations[static_cast<size_t>(j)].coeffs(),
              rest.local_rotations[static_cast<size_t>(j)].coeffs());
  }
  EXPECT_EQ(all.root_translation_m, rest.root_translation_m);
  EXPECT_EQ(ResetToNeutral(s, pose, "tail").error().code, ErrorCode::kNotFound);
}

TEST(PoseHandles, RejectBadInput) {
  const Skeleton s = DefaultHumanoid();
  const Pose rest = Pose::Rest(s);
  Pose short_pose = rest;
  short_pose.local_rotations.pop_back();
  EXPECT_EQ(SetSwivel(s, rest, "tail", 0.0).error().code, ErrorCode::kNotFound);
  EXPECT_EQ(SetSwivel(s, short_pose, "l_arm", 0.0).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(SetSwivel(s, rest, "l_arm", INFINITY).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(GetElbowAngle(s, short_pose, "l_arm").error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(BendElbow(s, rest, "tail", 0.1).error().code, ErrorCode::kNotFound);
  EXPECT_EQ(SetHandOrientation(s, short_pose, "l_arm", Quat::Identity()).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(ResetToNeutral(s, short_pose, "l_arm").error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace pb
