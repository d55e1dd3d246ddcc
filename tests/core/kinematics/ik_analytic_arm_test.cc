#include "core/kinematics/ik_analytic_arm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/joint_limits.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// A uniformly random rotation inside `limit` (rejection sampling in the
// limit's own swing-twist coordinates; checked with WithinLimit).
Quat RandomWithin(const JointLimit& l, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto in = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  switch (l.type) {
    case JointType::kFree:
      return QuatFromWxyz(in(-1, 1), in(-1, 1), in(-1, 1), in(-1, 1)).normalized();
    case JointType::kHinge:
      return AxisAngle(l.hinge_axis, in(l.min_rad, l.max_rad));
    case JointType::kBall:
      break;
  }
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

// `base` with the chain's joints at random in-limit rotations.
Pose RandomArmPose(const Skeleton& s, const Chain& c, const Pose& base, std::mt19937& rng) {
  Pose p = base;
  for (int j : c.joints) {
    const auto u = static_cast<size_t>(j);
    p.local_rotations[u] = s.rest_locals()[u].rotation * RandomWithin(s.limits()[u], rng);
  }
  return p;
}

std::vector<Transform> Fk(const Skeleton& s, const Pose& p) {
  std::vector<Transform> m(static_cast<size_t>(s.num_joints()));
  EXPECT_TRUE(LocalToModel(s, p, m));
  return m;
}

Vec3 Effector(const Skeleton& s, const Chain& c, const Pose& p) {
  return Fk(s, p)[static_cast<size_t>(c.joints.back())].Apply(c.effector_offset_m);
}

Quat Hand(const Skeleton& s, const Chain& c, const Pose& p) {
  return Fk(s, p)[static_cast<size_t>(c.joints.back())].rotation;
}

Vec3 JointPos(const Skeleton& s, const Pose& p, int joint) {
  return Fk(s, p)[static_cast<size_t>(joint)].translation_m;
}

bool ChainWithinLimits(const Skeleton& s, const Chain& c, const Pose& p, double tol = 1e-9) {
  for (int j : c.joints) {
    const auto u = static_cast<size_t>(j);
    if (!WithinLimit(s.limits()[u], s.rest_locals()[u].rotation.conjugate() * p.local_rotations[u],
                     tol)) {
      return false;
    }
  }
  return true;
}

IkTarget Target(const std::string& chain, const Vec3& p) {
  IkTarget t;
  t.chain = chain;
  t.position_m = p;
  return t;
}

IkResult SolveOne(const Skeleton& s, const Pose& start, const IkTarget& t,
                  const IkOptions& o = {}) {
  const auto solver = MakeAnalyticArmSolver();
  auto r = solver->Solve(s, start, std::span<const IkTarget>(&t, 1), o);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().ToString());
  return r ? *r : IkResult{};
}

double Wrap(double a) { return std::remainder(a, 2 * kPi); }

// Random reachable targets (FK of random in-limit poses), solved from rest
// or from random in-limit poses: returns the share reached within 0.1 mm
// (the first misses go to `misses`); every pose must be within limits,
// leave the other joints alone and report its error honestly.
double ReachRate(const Skeleton& s, int n, bool random_start, uint32_t seed,
                 std::string* misses, std::vector<std::string> chains = {}) {
  std::mt19937 rng(seed);
  const Pose rest = Pose::Rest(s);
  if (chains.empty()) chains = {s.chains()[0].name, s.chains()[1].name};
  int reached = 0;
  for (int i = 0; i < n; ++i) {
    const Chain& c = *s.FindChain(chains[static_cast<size_t>(i) % chains.size()]);
    const Pose goal = RandomArmPose(s, c, rest, rng);
    const Pose start = random_start ? RandomArmPose(s, c, rest, rng) : rest;
    const Vec3 target = Effector(s, c, goal);
    const IkResult r = SolveOne(s, start, Target(c.name, target));
    EXPECT_TRUE(ChainWithinLimits(s, c, r.pose)) << "case " << i;
    const Vec3 got = Effector(s, c, r.pose);
    EXPECT_NEAR((got - target).norm(), r.error_m, 1e-12) << "case " << i;
    EXPECT_EQ(r.reached, r.error_m <= IkOptions{}.tolerance_m) << "case " << i;
    for (int j = 0; j < s.num_joints(); ++j) {
      if (std::find(c.joints.begin(), c.joints.end(), j) != c.joints.end()) continue;
      const auto u = static_cast<size_t>(j);
      EXPECT_EQ(start.local_rotations[u].coeffs(), r.pose.local_rotations[u].coeffs());
    }
    if ((got - target).norm() < 1e-4) {
      ++reached;
    } else if (misses->size() < 2000) {
      *misses += "case " + std::to_string(i) + " (" + c.name + ") missed by " +
                 std::to_string((got - target).norm()) + " m: " + r.note + "\n";
    }
  }
  return static_cast<double>(reached) / n;
}

TEST(AnalyticArm, ReachesRandomReachableTargetsFromRest) {
  const Skeleton s = DefaultHumanoid();
  std::string misses;
  EXPECT_GE(ReachRate(s, 10000, false, 11, &misses), 0.999) << misses;
}

TEST(AnalyticArm, ReachesRandomReachableTargetsFromRandomStarts) {
  const Skeleton s = DefaultHumanoid();
  std::string misses;
  EXPECT_GE(ReachRate(s, 10000, true, 12, &misses), 0.999) << misses;
}

TEST(AnalyticArm, AlsoSolvesLegsOfTheSameShape) {
  // Hip (ball), knee (hinge), ankle (2-DOF ball), no effector offset.
  const Skeleton s = DefaultHumanoid();
  std::string misses;
  EXPECT_GE(ReachRate(s, 2000, true, 15, &misses, {"l_leg", "r_leg"}), 0.999) << misses;
}

// An arm whose rest frames are all rotated (and whose hinge is not
// perpendicular to the upper arm): the closed form must not depend on the
// default humanoid's identity rest rotations.
Skeleton SkewedArm() {
  RawSkeleton raw = DefaultHumanoidRaw();
  RawSkeleton out;
  RawJoint base;
  base.name = "base";
  base.rest_local.translation_m = Vec3(0.1, 1.2, -0.3);
  base.rest_local.rotation = AxisAngle(Vec3(1, 2, 3).normalized(), 0.7);
  // The default's left arm, re-rooted, with rotated rest frames.
  RawJoint arm = raw.roots[0].children[0].children[0].children[1];
  EXPECT_EQ(arm.name, "l_shoulder");
  arm.rest_local.rotation = AxisAngle(Vec3(-1, 0.5, 0.2).normalized(), 0.4);
  arm.children[0].rest_local.rotation = AxisAngle(Vec3(0.3, 1, -0.4).normalized(), 0.3);
  arm.children[0].rest_local.translation_m = Vec3(0.02, -0.30, 0.01);
  arm.children[0].children[0].rest_local.rotation = AxisAngle(Vec3(0, 0, 1), -0.5);
  base.children.push_back(arm);
  out.roots.push_back(base);
  out.chains.push_back({"arm", "l_shoulder", "l_wrist", Vec3(0.01, -0.08, 0.02)});
  out.chains.push_back({"arm2", "l_shoulder", "l_wrist", Vec3(0.0, -0.08, 0.0)});
  auto s = BuildSkeleton(out);
  EXPECT_TRUE(s.has_value());
  return std::move(*s);
}

TEST(AnalyticArm, ReachesRandomTargetsWithRotatedRestFrames) {
  const Skeleton s = SkewedArm();
  std::string misses;
  EXPECT_GE(ReachRate(s, 5000, false, 13, &misses), 0.999) << misses;
  EXPECT_GE(ReachRate(s, 5000, true, 14, &misses), 0.999) << misses;
}

TEST(AnalyticArm, OrientationAndSwivelOfAPoseGiveThatPoseBack) {
  // With the hand orientation and the swivel of an in-limit pose, the arm is
  // determined: the solver must return that very pose.
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(21);
  const Pose rest = Pose::Rest(s);
  int exact = 0, flexed = 0;
  const int n = 3000;
  for (int i = 0; i < n; ++i) {
    const Chain& c = s.chains()[static_cast<size_t>(i) % 2];
    const Pose goal = RandomArmPose(s, c, rest, rng);
    IkTarget t = Target(c.name, Effector(s, c, goal));
    t.orientation = Hand(s, c, goal);
    t.swivel_rad = *GetSwivel(s, goal, c.name);
    const IkResult r = SolveOne(s, rest, t);
    ASSERT_TRUE(ChainWithinLimits(s, c, r.pose)) << i;
    EXPECT_QUAT_NEAR(*t.orientation, Hand(s, c, r.pose), 1e-9) << i;
    EXPECT_LT(r.error_m, 1e-12) << i;
    EXPECT_TRUE(r.reached);
    EXPECT_EQ(r.note, "") << i;
    // An elbow within 5 degrees of straight has two roots for one distance
    // (flexed and hyperextended); from rest the solver takes the flexed one.
    const auto e = static_cast<size_t>(c.joints[1]);
    const double theta = 2 * std::atan2(Canonicalize(goal.local_rotations[e]).x(),
                                        Canonicalize(goal.local_rotations[e]).w());
    if (theta > -5.5 * kDeg && theta > 0.0) continue;
    ++flexed;
    bool same = true;
    for (int j : c.joints) {
      const auto u = static_cast<size_t>(j);
      same = same && AngleBetween(goal.local_rotations[u], r.pose.local_rotations[u]) < 1e-7;
    }
    exact += same ? 1 : 0;
  }
  EXPECT_GT(flexed, n * 9 / 10);
  EXPECT_EQ(exact, flexed);
}

TEST(AnalyticArm, SwivelConvention) {
  const Skeleton s = DefaultHumanoid();
  const Pose rest = Pose::Rest(s);
  // The rest pose (arm hanging, elbow pointing back) has swivel 0.
  EXPECT_NEAR(*GetSwivel(s, rest, "l_arm"), 0.0, 1e-12);
  EXPECT_NEAR(*GetSwivel(s, rest, "r_arm"), 0.0, 1e-12);
  const int sh = *s.FindJoint("l_shoulder"), el = *s.FindJoint("l_elbow");
  const Vec3 shoulder = JointPos(s, rest, sh);

  // Reaching forward with swivel 0: the elbow hangs below the
  // shoulder-wrist line; +90 deg turns it to the figure's left (+X) for
  // the left arm, -90 to its right... (right-hand rule about shoulder->wrist).
  const Vec3 forward = shoulder + Vec3(0.0, 0.0, 0.50);
  for (double swivel_deg : {0.0, 60.0, -45.0}) {
    IkTarget t = Target("l_arm", forward);
    t.swivel_rad = swivel_deg * kDeg;
    const IkResult r = SolveOne(s, rest, t);
    ASSERT_TRUE(r.reached) << r.note;
    const Vec3 w = JointPos(s, r.pose, *s.FindJoint("l_wrist"));
    const Vec3 n = (w - shoulder).normalized();
    const Vec3 e = JointPos(s, r.pose, el) - shoulder;
    const Vec3 out = (e - e.dot(n) * n).normalized();  // where the elbow points
    // z0(n): -Y carried by the shortest rotation from +Z (forward) to n,
    // then turned by the swivel about n.
    const Vec3 z0 = Quat::FromTwoVectors(Vec3::UnitZ(), n) * Vec3(-Vec3::UnitY());
    EXPECT_LT(z0.dot(Vec3::UnitY()), -0.95) << "nearly straight down";
    EXPECT_VEC3_NEAR(Vec3(AxisAngle(n, swivel_deg * kDeg) * z0), out, 1e-9)
        << "swivel " << swivel_deg;
    EXPECT_NEAR(*GetSwivel(s, r.pose, "l_arm"), swivel_deg * kDeg, 1e-9);
  }
  // Hanging with the elbow bent: a positive swivel moves the left elbow out.
  IkTarget t = Target("l_arm", shoulder + Vec3(0.0, -0.45, 0.05));
  t.swivel_rad = 20 * kDeg;
  const IkResult r = SolveOne(s, rest, t);
  ASSERT_TRUE(r.reached) << r.note;
  EXPECT_GT(JointPos(s, r.pose, el).x(), shoulder.x() + 0.01);
}

TEST(AnalyticArm, KeepsTheCurrentSwivelWhenNoneIsGiven) {
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(31);
  const Chain& c = *s.FindChain("l_arm");
  int kept = 0, n = 0;
  for (int i = 0; i < 500; ++i) {
    const Pose start = RandomArmPose(s, c, Pose::Rest(s), rng);
    const Pose goal = RandomArmPose(s, c, Pose::Rest(s), rng);
    const IkResult r = SolveOne(s, start, Target("l_arm", Effector(s, c, goal)));
    if (!r.reached || r.note.find("swivel") != std::string::npos) continue;
    ++n;
    const double d = Wrap(*GetSwivel(s, r.pose, "l_arm") - *GetSwivel(s, start, "l_arm"));
    kept += std::abs(d) < 1e-9 ? 1 : 0;
  }
  EXPECT_GT(n, 250);
  EXPECT_EQ(kept, n);
}

TEST(AnalyticArm, HonoursARequestedSwivelOrSaysWhichOneItUsed) {
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> any(-kPi, kPi);
  const Chain& c = *s.FindChain("r_arm");
  int honoured = 0, moved = 0;
  for (int i = 0; i < 1000; ++i) {
    const Pose goal = RandomArmPose(s, c, Pose::Rest(s), rng);
    IkTarget t = Target("r_arm", Effector(s, c, goal));
    t.swivel_rad = any(rng);
    const IkResult r = SolveOne(s, Pose::Rest(s), t);
    ASSERT_TRUE(ChainWithinLimits(s, c, r.pose));
    if (!r.reached) continue;
    const double got = *GetSwivel(s, r.pose, "r_arm");
    if (r.note.find("not allowed") == std::string::npos) {
      EXPECT_NEAR(Wrap(got - *t.swivel_rad), 0.0, 1e-9) << r.note;
      ++honoured;
    } else {
      EXPECT_GT(std::abs(Wrap(got - *t.swivel_rad)), 1e-9) << r.note;
      ++moved;
    }
  }
  EXPECT_GT(honoured, 100);
  EXPECT_GT(moved, 100);
}

double DistanceToIntervals(const std::vector<SwivelInterval>& iv, double x) {
  double best = 1e300;
  for (const SwivelInterval& i : iv) {
    if (x >= i.lo_rad && x <= i.hi_rad) return 0.0;
    best = std::min({best, std::abs(Wrap(x - i.lo_rad)), std::abs(Wrap(x - i.hi_rad))});
  }
  return best;
}

TEST(AnalyticArm, AllowedSwivelIntervalsMatchTheLimits) {
  // Independent check: pose the arm at many swivels without limits and ask
  // WithinLimit; inside the intervals every pose must pass, outside fail.
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(51);
  const Chain& c = *s.FindChain("l_arm");
  IkOptions free;
  free.respect_limits = false;
  int inside = 0, outside = 0;
  for (int i = 0; i < 60; ++i) {
    const Pose goal = RandomArmPose(s, c, Pose::Rest(s), rng);
    // One elbow root only (the unlimited solve keeps the start's root).
    const Quat e = Canonicalize(goal.local_rotations[static_cast<size_t>(c.joints[1])]);
    if (2 * std::atan2(e.x(), e.w()) > -5.5 * kDeg) continue;
    auto iv = AllowedSwivelIntervals(s, goal, "l_arm");
    ASSERT_TRUE(iv.has_value());
    ASSERT_FALSE(iv->empty()) << "the pose's own swivel is allowed";
    EXPECT_EQ(DistanceToIntervals(*iv, *GetSwivel(s, goal, "l_arm")), 0.0);
    for (const SwivelInterval& v : *iv) {
      EXPECT_LE(-kPi, v.lo_rad);
      EXPECT_LE(v.lo_rad, v.hi_rad);
      EXPECT_LE(v.hi_rad, kPi);
    }
    for (int k = 0; k < 90; ++k) {
      const double phi = -kPi + (k + 0.5) * 2 * kPi / 90;
      IkTarget t = Target("l_arm", Effector(s, c, goal));
      t.orientation = Hand(s, c, goal);
      t.swivel_rad = phi;
      const IkResult r = SolveOne(s, goal, t, free);
      ASSERT_LT(r.error_m, 1e-12);
      ASSERT_NEAR(Wrap(*GetSwivel(s, r.pose, "l_arm") - phi), 0.0, 1e-9);
      const bool ok = ChainWithinLimits(s, c, r.pose, 1e-9);
      bool in = false;
      for (const SwivelInterval& v : *iv) in = in || (phi >= v.lo_rad && phi <= v.hi_rad);
      const double gap = DistanceToIntervals(*iv, phi);
      bool near_edge = false;
      for (const SwivelInterval& v : *iv) {
        near_edge = near_edge || std::abs(Wrap(phi - v.lo_rad)) < 1e-6 ||
                    std::abs(Wrap(phi - v.hi_rad)) < 1e-6;
      }
      if (near_edge) continue;
      EXPECT_EQ(ok, in) << "pose " << i << " swivel " << phi / kDeg << " gap " << gap;
      (in ? inside : outside) += 1;
    }
  }
  EXPECT_GT(inside, 500);
  EXPECT_GT(outside, 500);
}

TEST(AnalyticArm, AnOrientationTargetUsesTheNearestAllowedSwivel) {
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(61);
  std::uniform_real_distribution<double> any(-kPi, kPi);
  const Chain& c = *s.FindChain("l_arm");
  int checked = 0;
  for (int i = 0; i < 300; ++i) {
    const Pose goal = RandomArmPose(s, c, Pose::Rest(s), rng);
    const auto iv = *AllowedSwivelIntervals(s, goal, "l_arm");
    const double want = any(rng);
    if (DistanceToIntervals(iv, want) < 1 * kDeg) continue;
    double nearest = 0.0, gap = 1e300;
    for (const SwivelInterval& v : iv) {
      for (double edge : {v.lo_rad, v.hi_rad}) {
        if (std::abs(Wrap(edge - want)) < gap) {
          gap = std::abs(Wrap(edge - want));
          nearest = edge;
        }
      }
    }
    IkTarget t = Target("l_arm", Effector(s, c, goal));
    t.orientation = Hand(s, c, goal);
    t.swivel_rad = want;
    const IkResult r = SolveOne(s, goal, t);
    EXPECT_TRUE(r.reached);
    EXPECT_TRUE(ChainWithinLimits(s, c, r.pose));
    EXPECT_NE(r.note.find("not allowed"), std::string::npos) << r.note;
    EXPECT_NEAR(Wrap(*GetSwivel(s, r.pose, "l_arm") - nearest), 0.0, 1e-6) << r.note;
    EXPECT_QUAT_NEAR(*t.orientation, Hand(s, c, r.pose), 1e-9);
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(AnalyticArm, UnreachableFarTargetGivesTheStraightArmTowardIt) {
  const Skeleton s = DefaultHumanoid();
  const Pose rest = Pose::Rest(s);
  const Chain& c = *s.FindChain("l_arm");
  const Vec3 shoulder = JointPos(s, rest, *s.FindJoint("l_shoulder"));
  std::mt19937 rng(71);
  for (const Vec3& dir : {Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0.3, 1, 0.5).normalized(),
                          Vec3(0, -1, 0)}) {
    const Vec3 target = shoulder + 2.0 * dir;
    const Pose start = RandomArmPose(s, c, rest, rng);
    const IkResult r = SolveOne(s, start, Target("l_arm", target));
    EXPECT_FALSE(r.reached);
    EXPECT_FALSE(r.converged);
    EXPECT_TRUE(ChainWithinLimits(s, c, r.pose));
    EXPECT_NE(r.note.find("beyond reach"), std::string::npos) << r.note;
    // Upper arm 0.30 + forearm 0.26 + hand 0.08, all straight.
    const Vec3 got = Effector(s, c, r.pose);
    EXPECT_NEAR((got - shoulder).norm(), 0.64, 1e-9);
    EXPECT_VEC3_NEAR(dir, (got - shoulder).normalized(), 1e-9);
    EXPECT_NEAR(r.error_m, 2.0 - 0.64, 1e-9);
  }
}

TEST(AnalyticArm, UnreachableTargetsWithinReachGiveAValidPose) {
  const Skeleton s = DefaultHumanoid();
  const Pose rest = Pose::Rest(s);
  const Chain& c = *s.FindChain("l_arm");
  const Vec3 shoulder = JointPos(s, rest, *s.FindJoint("l_shoulder"));
  // The shoulder itself (the arm cannot fold that far) and a point behind
  // the back at the right arm's side (outside the shoulder's range).
  for (const Vec3& target : {shoulder, Vec3(shoulder + Vec3(-0.30, 0.10, -0.35))}) {
    const IkResult r = SolveOne(s, rest, Target("l_arm", target));
    EXPECT_FALSE(r.reached) << target.transpose();
    EXPECT_TRUE(ChainWithinLimits(s, c, r.pose));
    EXPECT_FALSE(r.note.empty());
    EXPECT_NEAR((Effector(s, c, r.pose) - target).norm(), r.error_m, 1e-12);
  }
}

TEST(AnalyticArm, OrientationOutsideTheWristLimitStillReachesThePosition) {
  const Skeleton s = DefaultHumanoid();
  const Pose rest = Pose::Rest(s);
  const Chain& c = *s.FindChain("l_arm");
  const Vec3 shoulder = JointPos(s, rest, *s.FindJoint("l_shoulder"));
  IkTarget t = Target("l_arm", shoulder + Vec3(0.05, -0.2, 0.35));
  // The hand pointing straight back along the arm's way: too much for the
  // wrist at any swivel.
  t.orientation = AxisAngle(Vec3::UnitX(), 170 * kDeg);
  const IkResult r = SolveOne(s, rest, t);
  EXPECT_TRUE(r.reached) << r.note;
  EXPECT_TRUE(ChainWithinLimits(s, c, r.pose));
  EXPECT_NE(r.note.find("hand orientation off by"), std::string::npos) << r.note;
  // Without limits, the orientation is met exactly.
  IkOptions free;
  free.respect_limits = false;
  const IkResult f = SolveOne(s, rest, t, free);
  EXPECT_TRUE(f.reached) << f.note;
  EXPECT_QUAT_NEAR(*t.orientation, Hand(s, c, f.pose), 1e-9);
}

TEST(AnalyticArm, SolvesBothArmsAtOnce) {
  const Skeleton s = DefaultHumanoid();
  const Pose rest = Pose::Rest(s);
  std::mt19937 rng(81);
  const Chain& l = *s.FindChain("l_arm");
  const Chain& r = *s.FindChain("r_arm");
  const Pose goal = RandomArmPose(s, r, RandomArmPose(s, l, rest, rng), rng);
  const std::vector<IkTarget> targets{Target("l_arm", Effector(s, l, goal)),
                                      Target("r_arm", Effector(s, r, goal))};
  auto res = MakeAnalyticArmSolver()->Solve(s, rest, targets, IkOptions{});
  ASSERT_TRUE(res.has_value());
  EXPECT_TRUE(res->reached) << res->note;
  EXPECT_LT((Effector(s, l, res->pose) - targets[0].position_m).norm(), 1e-9);
  EXPECT_LT((Effector(s, r, res->pose) - targets[1].position_m).norm(), 1e-9);
  EXPECT_GE(res->iterations, 2);
}

TEST(AnalyticArm, RejectsWhatItCannotSolve) {
  const Skeleton s = DefaultHumanoid();
  const Pose rest = Pose::Rest(s);
  const auto solver = MakeAnalyticArmSolver();
  EXPECT_EQ(solver->name(), "analytic");
  auto solve = [&](const std::vector<IkTarget>& t, const Pose& p = Pose{}) {
    return solver->Solve(s, p.local_rotations.empty() ? rest : p, t, IkOptions{});
  };
  EXPECT_EQ(solve({Target("tail", Vec3::Zero())}).error().code, ErrorCode::kNotFound);
  RawSkeleton raw = DefaultHumanoidRaw();
  raw.chains.push_back({"spine", "waist", "head", Vec3::Zero()});
  raw.chains.push_back({"neck", "chest", "head", Vec3::Zero()});
  const Skeleton with_spine = *BuildSkeleton(raw);
  auto spine = solver->Solve(with_spine, Pose::Rest(with_spine),
                             std::vector<IkTarget>{Target("spine", Vec3::Zero())}, IkOptions{});
  EXPECT_EQ(spine.error().code, ErrorCode::kUnsupported);
  // chest -> neck -> head: three joints, but the middle one is a ball.
  EXPECT_EQ(FindArmChain(with_spine, "neck").error().code, ErrorCode::kUnsupported);
  EXPECT_EQ(solve({Target("l_arm", Vec3(NAN, 0, 0))}).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(solve({Target("l_arm", Vec3::Zero()), Target("l_arm", Vec3::Zero())}).error().code,
            ErrorCode::kInvalidArgument);
  IkTarget bad_q = Target("l_arm", Vec3::Zero());
  bad_q.orientation = QuatFromWxyz(2, 0, 0, 0);
  EXPECT_EQ(solve({bad_q}).error().code, ErrorCode::kInvalidArgument);
  IkTarget bad_swivel = Target("l_arm", Vec3::Zero());
  bad_swivel.swivel_rad = INFINITY;
  EXPECT_EQ(solve({bad_swivel}).error().code, ErrorCode::kInvalidArgument);
  Pose short_pose = rest;
  short_pose.local_rotations.pop_back();
  EXPECT_EQ(solve({Target("l_arm", Vec3::Zero())}, short_pose).error().code,
            ErrorCode::kInvalidArgument);
  // An all-zero orientation means "none".
  IkTarget no_q = Target("l_arm", Vec3(0.3, 0.9, 0.2));
  no_q.orientation = QuatFromWxyz(0, 0, 0, 0);
  EXPECT_TRUE(solve({no_q}).has_value());
  EXPECT_EQ(FindArmChain(s, "tail").error().code, ErrorCode::kNotFound);
  EXPECT_EQ(GetSwivel(s, short_pose, "l_arm").error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace pb
