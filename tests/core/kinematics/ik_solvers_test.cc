// The iterative IK solvers (CCD, FABRIK, DLS) against the contract in
// core/kinematics/ik_solver.h: reachable targets are reached, limits are
// never violated, unreachable targets give the closest pose with a note,
// only the targeted chains move, and bad input is an error.
//
// Reachable targets come from forward kinematics of random joint rotations
// within the limits (each DOF sampled uniformly over its range, then
// ClampToLimit), so a solution within the limits always exists. Success is
// an effector within 0.1 mm. The success rates are printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/ik_ccd.h"
#include "core/kinematics/ik_dls.h"
#include "core/kinematics/ik_fabrik.h"
#include "core/kinematics/ik_solver.h"
#include "core/kinematics/joint_limits.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

constexpr double kSuccess_m = 1e-4;  // 0.1 mm
constexpr double kLimitTolerance_rad = 1e-7;

size_t U(int i) { return static_cast<size_t>(i); }

std::unique_ptr<IkSolver> Solver(const std::string& name) {
  Result<std::unique_ptr<IkSolver>> solver = MakeIkSolver(name);
  EXPECT_TRUE(solver.has_value()) << name;
  return std::move(solver).value();
}

const std::vector<std::string>& IterativeSolvers() {
  static const std::vector<std::string> names = {"ccd", "fabrik", "dls"};
  return names;
}

// A rotation relative to rest within `limit`: every DOF uniform over its
// range, then clamped (the ellipse corners of a ball's swing).
Quat RandomDelta(const JointLimit& limit, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
  switch (limit.type) {
    case JointType::kHinge:
      return AxisAngle(limit.hinge_axis, uniform(limit.min_rad, limit.max_rad));
    case JointType::kBall: {
      const Vec3 b = limit.twist_axis.cross(limit.swing_axis_a);
      const Vec3 rv = uniform(-limit.swing_a_neg_rad, limit.swing_a_pos_rad) * limit.swing_axis_a +
                      uniform(-limit.swing_b_neg_rad, limit.swing_b_pos_rad) * b;
      const Quat swing = rv.norm() > 0.0 ? AxisAngle(rv.normalized(), rv.norm()) : Quat::Identity();
      return ClampToLimit(limit, swing * AxisAngle(limit.twist_axis, uniform(limit.twist_min_rad,
                                                                             limit.twist_max_rad)));
    }
    case JointType::kFree: {
      std::normal_distribution<double> n;
      return QuatFromWxyz(n(rng), n(rng), n(rng), n(rng)).normalized();
    }
  }
  return Quat::Identity();
}

// `pose` with the given joints set to random in-limit rotations.
void Randomize(const Skeleton& s, const std::vector<int>& joints, std::mt19937& rng, Pose* pose) {
  for (int j : joints) {
    pose->local_rotations[U(j)] =
        (s.rest_locals()[U(j)].rotation * RandomDelta(s.limits()[U(j)], rng)).normalized();
  }
}

std::vector<int> AllJoints(const Skeleton& s) {
  std::vector<int> all;
  for (int j = 0; j < s.num_joints(); ++j) all.push_back(j);
  return all;
}

// Fails the test (with context) when any joint of `pose` leaves its limit.
void ExpectWithinLimits(const Skeleton& s, const Pose& pose, const std::string& context) {
  ASSERT_EQ(pose.local_rotations.size(), U(s.num_joints()));
  for (int j = 0; j < s.num_joints(); ++j) {
    const Quat& local = pose.local_rotations[U(j)];
    ASSERT_TRUE(local.coeffs().allFinite()) << context << " " << s.name(j);
    const Quat delta = s.rest_locals()[U(j)].rotation.conjugate() * local;
    EXPECT_TRUE(WithinLimit(s.limits()[U(j)], delta, kLimitTolerance_rad))
        << context << ": " << s.name(j) << " outside its limit";
  }
}

// Checks what every result must satisfy, and returns the largest distance.
double CheckResult(const Skeleton& s, std::span<const IkTarget> targets, const IkResult& r,
                   const IkOptions& options, const std::string& context) {
  ExpectWithinLimits(s, r.pose, context);
  double worst = 0.0;
  for (const IkTarget& t : targets) {
    const Vec3 effector = EffectorPosition(s, *s.FindChain(t.chain), r.pose);
    worst = std::max(worst, (effector - t.position_m).norm());
  }
  EXPECT_TRUE(std::isfinite(r.error_m)) << context;
  EXPECT_NEAR(r.error_m, worst, 1e-12) << context << ": error_m is the largest distance";
  EXPECT_EQ(r.reached, worst <= options.tolerance_m) << context;
  EXPECT_EQ(r.converged, r.reached) << context;
  if (!r.reached) {
    EXPECT_NE(r.note.find("not reached"), std::string::npos) << context << r.note;
  }
  EXPECT_LE(r.iterations, options.max_iterations) << context;
  return worst;
}

struct Rate {
  int solved = 0;
  int total = 0;
  double worst_m = 0.0;
  long iterations = 0;
  double fraction() const { return total == 0 ? 0.0 : static_cast<double>(solved) / total; }
};

// Solves `n` random reachable targets on each of `chains`, from the rest pose.
Rate RandomReachable(const std::string& solver_name, const Skeleton& s,
                     const std::vector<std::string>& chains, int n, unsigned seed) {
  const std::unique_ptr<IkSolver> solver = Solver(solver_name);
  std::mt19937 rng(seed);
  Rate rate;
  const IkOptions options;
  for (const std::string& name : chains) {
    const Chain* chain = s.FindChain(name);
    for (int i = 0; i < n; ++i) {
      Pose goal = Pose::Rest(s);
      Randomize(s, chain->joints, rng, &goal);
      const IkTarget target{name, EffectorPosition(s, *chain, goal), std::nullopt, std::nullopt,
                            1.0};
      Result<IkResult> r = solver->Solve(s, Pose::Rest(s), std::span(&target, 1), options);
      if (!r.has_value()) {
        ADD_FAILURE() << r.error().message;
        return rate;
      }
      const double error =
          CheckResult(s, std::span(&target, 1), *r, options, solver_name + " " + name);
      ++rate.total;
      if (error < kSuccess_m) ++rate.solved;
      rate.worst_m = std::max(rate.worst_m, error);
      rate.iterations += r->iterations;
    }
  }
  std::printf(
      "[ rate     ] %s on %s...: %d/%d = %.2f%% within 0.1 mm, worst %.3g m, "
      "%.1f iterations on average\n",
      solver_name.c_str(), chains.front().c_str(), rate.solved, rate.total, 100.0 * rate.fraction(),
      rate.worst_m, static_cast<double>(rate.iterations) / std::max(rate.total, 1));
  return rate;
}

TEST(CcdSolver, ReachesRandomReachableArmTargets) {
  const Skeleton s = DefaultHumanoid();
  const Rate rate = RandomReachable("ccd", s, {"l_arm", "r_arm"}, 600, 1);
  EXPECT_GE(rate.fraction(), 0.99);
}

TEST(CcdSolver, ReachesMostRandomReachableLegTargets) {
  // The legs' hip has to sit at its flexion limit with the knee nearly
  // straight for many targets, where plain CCD stalls: measured ~92%.
  const Skeleton s = DefaultHumanoid();
  const Rate rate = RandomReachable("ccd", s, {"l_leg", "r_leg"}, 250, 2);
  EXPECT_GE(rate.fraction(), 0.88);
}

TEST(FabrikSolver, ReachesRandomReachableArmTargets) {
  const Skeleton s = DefaultHumanoid();
  const Rate rate = RandomReachable("fabrik", s, {"l_arm", "r_arm"}, 600, 3);
  EXPECT_GE(rate.fraction(), 0.99);
}

TEST(FabrikSolver, ReachesRandomReachableLegTargets) {
  const Skeleton s = DefaultHumanoid();
  const Rate rate = RandomReachable("fabrik", s, {"l_leg", "r_leg"}, 250, 4);
  EXPECT_GE(rate.fraction(), 0.96);
}

TEST(DlsSolver, ReachesRandomReachableArmTargets) {
  // Measured ~98-99%: the misses are arms raised against the shoulder's
  // flexion limit, where the linearisation keeps pushing into the limit.
  const Skeleton s = DefaultHumanoid();
  const Rate rate = RandomReachable("dls", s, {"l_arm", "r_arm"}, 600, 5);
  EXPECT_GE(rate.fraction(), 0.98);
}

TEST(DlsSolver, ReachesRandomReachableLegTargets) {
  const Skeleton s = DefaultHumanoid();
  const Rate rate = RandomReachable("dls", s, {"l_leg", "r_leg"}, 250, 6);
  EXPECT_GE(rate.fraction(), 0.95);
}

TEST(IkSolvers, NeverViolateLimitsOnReachableOrUnreachableTargets) {
  const Skeleton s = DefaultHumanoid();
  const Chain* arm = s.FindChain("l_arm");
  const Vec3 shoulder(0.19, 1.47, 0.0);  // l_shoulder at rest, model space
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Vec3> targets;
  for (int i = 0; i < 40; ++i) {
    Pose goal = Pose::Rest(s);
    Randomize(s, arm->joints, rng, &goal);
    targets.push_back(EffectorPosition(s, *arm, goal));  // reachable
    const Vec3 direction = Vec3(unit(rng), unit(rng), unit(rng)).normalized();
    targets.push_back(shoulder + 2.0 * direction);                          // 2 m away
    targets.push_back(Vec3(unit(rng) * 0.3, 1.0 + 0.5 * unit(rng), -0.6));  // behind the back
    targets.push_back(Vec3(-0.3, 1.2, 0.02 * unit(rng)));                   // inside the chest
  }
  for (const std::string& name : IterativeSolvers()) {
    const std::unique_ptr<IkSolver> solver = Solver(name);
    for (size_t i = 0; i < targets.size(); ++i) {
      // Start from a random pose of the whole body (within limits).
      Pose start = Pose::Rest(s);
      Randomize(s, AllJoints(s), rng, &start);
      const IkTarget target{"l_arm", targets[i], std::nullopt, std::nullopt, 1.0};
      const IkOptions options;
      Result<IkResult> r = solver->Solve(s, start, std::span(&target, 1), options);
      ASSERT_TRUE(r.has_value()) << r.error().message;
      CheckResult(s, std::span(&target, 1), *r, options, name + " target " + std::to_string(i));
    }
  }
}

TEST(IkSolvers, UnreachableTargetGivesTheClosestPose) {
  const Skeleton s = DefaultHumanoid();
  const Chain* arm = s.FindChain("l_arm");
  std::vector<Transform> models(U(s.num_joints()));
  ASSERT_TRUE(LocalToModel(s, Pose::Rest(s), models));
  const Vec3 shoulder = models[U(arm->joints.front())].translation_m;
  const double reach = 0.30 + 0.26 + 0.08;
  // Straight ahead at shoulder height, 2 m out: the straight arm pointing
  // forward (90 degrees of flexion, within the limits) is the closest pose.
  const Vec3 ahead = shoulder + Vec3(0.0, 0.0, 2.0);
  // Far behind and above: the limits forbid pointing at it; whatever is
  // closest is at least (distance - reach) away.
  const Vec3 behind = shoulder + Vec3(-0.5, 0.8, -1.5);
  for (const std::string& name : IterativeSolvers()) {
    const std::unique_ptr<IkSolver> solver = Solver(name);
    const IkOptions options;
    for (const Vec3& goal : {ahead, behind}) {
      const IkTarget target{"l_arm", goal, std::nullopt, std::nullopt, 1.0};
      Result<IkResult> r = solver->Solve(s, Pose::Rest(s), std::span(&target, 1), options);
      ASSERT_TRUE(r.has_value()) << r.error().message;
      const double error = CheckResult(s, std::span(&target, 1), *r, options, name);
      EXPECT_FALSE(r->reached) << name;
      EXPECT_NE(r->note.find("beyond the chain's reach"), std::string::npos) << r->note;
      EXPECT_GE(error, (goal - shoulder).norm() - reach - 1e-9) << name;
      EXPECT_LT(error, (EffectorPosition(s, *arm, Pose::Rest(s)) - goal).norm()) << name;
      // Compare with the best of 3000 random poses within the limits. CCD,
      // which only ever accepts a turn that brings the hand nearer, does at
      // least as well. FABRIK stretches each bone towards the target as far
      // as its limit lets it, and DLS follows the gradient into the limits,
      // so neither minimises the distance under limits; measured: FABRIK
      // 7.4 cm and DLS 3.7 cm farther than the sampled best behind the body.
      std::mt19937 rng(11);
      double sampled = std::numeric_limits<double>::infinity();
      for (int i = 0; i < 3000; ++i) {
        Pose pose = Pose::Rest(s);
        Randomize(s, arm->joints, rng, &pose);
        sampled = std::min(sampled, (EffectorPosition(s, *arm, pose) - goal).norm());
      }
      std::printf("[ closest  ] %s: %.4f m from the target (best random pose: %.4f m)\n",
                  name.c_str(), error, sampled);
      EXPECT_LE(error, sampled + (name == "ccd" ? 1e-6 : 0.1))
          << name << ": a random pose came closer";
    }
    Result<IkResult> r = solver->Solve(
        s, Pose::Rest(s), std::vector<IkTarget>{{"l_arm", ahead, std::nullopt, std::nullopt, 1.0}},
        options);
    ASSERT_TRUE(r.has_value());
    EXPECT_NEAR(r->error_m, (ahead - shoulder).norm() - reach, 1e-4) << name;
  }
}

TEST(IkSolvers, OnlyTheTargetedChainsJointsChange) {
  const Skeleton s = DefaultHumanoid();
  const Chain* arm = s.FindChain("r_arm");
  std::mt19937 rng(13);
  for (const std::string& name : IterativeSolvers()) {
    const std::unique_ptr<IkSolver> solver = Solver(name);
    for (int i = 0; i < 20; ++i) {
      Pose start = Pose::Rest(s);
      Randomize(s, AllJoints(s), rng, &start);
      start.root_translation_m = Vec3(0.1 * i, 0.9, -0.2);
      Pose goal = start;
      Randomize(s, arm->joints, rng, &goal);
      const IkTarget target{"r_arm", EffectorPosition(s, *arm, goal), std::nullopt, std::nullopt,
                            1.0};
      Result<IkResult> r = solver->Solve(s, start, std::span(&target, 1), IkOptions{});
      ASSERT_TRUE(r.has_value());
      EXPECT_EQ(r->pose.root_translation_m, start.root_translation_m);
      for (int j = 0; j < s.num_joints(); ++j) {
        const bool in_chain =
            std::find(arm->joints.begin(), arm->joints.end(), j) != arm->joints.end();
        if (in_chain) continue;
        EXPECT_EQ(r->pose.local_rotations[U(j)].coeffs(), start.local_rotations[U(j)].coeffs())
            << name << ": " << s.name(j) << " changed";
      }
    }
  }
}

TEST(IkSolvers, RejectBadInput) {
  const Skeleton s = DefaultHumanoid();
  const Pose rest = Pose::Rest(s);
  const Vec3 somewhere(0.3, 1.2, 0.3);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const std::string& name : IterativeSolvers()) {
    const std::unique_ptr<IkSolver> solver = Solver(name);
    auto solve = [&](const Pose& start, std::vector<IkTarget> targets) {
      return solver->Solve(s, start, targets, IkOptions{});
    };
    auto code = [](const Result<IkResult>& r) {
      return r.has_value() ? std::string("ok") : std::string(ErrorCodeName(r.error().code));
    };
    const IkTarget good{"l_arm", somewhere, std::nullopt, std::nullopt, 1.0};
    EXPECT_EQ(code(solve(rest, {good})), "ok");
    EXPECT_EQ(code(solve(rest, {{"tail", somewhere, std::nullopt, std::nullopt, 1.0}})),
              ErrorCodeName(ErrorCode::kNotFound))
        << name;
    EXPECT_EQ(code(solve(rest, {{"l_arm", Vec3(nan, 1, 0), std::nullopt, std::nullopt, 1.0}})),
              ErrorCodeName(ErrorCode::kInvalidArgument))
        << name;
    EXPECT_EQ(code(solve(rest, {{"l_arm", Vec3(0, inf, 0), std::nullopt, std::nullopt, 1.0}})),
              ErrorCodeName(ErrorCode::kInvalidArgument))
        << name;
    EXPECT_EQ(
        code(solve(rest, {{"l_arm", somewhere, QuatFromWxyz(nan, 0, 0, 0), std::nullopt, 1.0}})),
        ErrorCodeName(ErrorCode::kInvalidArgument))
        << name;
    EXPECT_EQ(
        code(solve(rest, {{"l_arm", somewhere, QuatFromWxyz(2, 0, 0, 0), std::nullopt, 1.0}})),
        ErrorCodeName(ErrorCode::kInvalidArgument))
        << name;
    EXPECT_EQ(code(solve(rest, {{"l_arm", somewhere, std::nullopt, std::nullopt, 0.0}})),
              ErrorCodeName(ErrorCode::kInvalidArgument))
        << name;
    EXPECT_EQ(code(solve(rest, {good, good})), ErrorCodeName(ErrorCode::kInvalidArgument)) << name;
    EXPECT_EQ(code(solve(rest, {})), ErrorCodeName(ErrorCode::kInvalidArgument)) << name;
    Pose short_pose = rest;
    short_pose.local_rotations.pop_back();
    EXPECT_EQ(code(solve(short_pose, {good})), ErrorCodeName(ErrorCode::kInvalidArgument)) << name;
    Pose long_pose = rest;
    long_pose.local_rotations.push_back(Quat::Identity());
    EXPECT_EQ(code(solve(long_pose, {good})), ErrorCodeName(ErrorCode::kInvalidArgument)) << name;
    Pose nan_pose = rest;
    nan_pose.local_rotations[3] = QuatFromWxyz(nan, 0, 0, 0);
    EXPECT_EQ(code(solve(nan_pose, {good})), ErrorCodeName(ErrorCode::kInvalidArgument)) << name;
    Pose moved_root = rest;
    moved_root.root_translation_m.x() = inf;
    EXPECT_EQ(code(solve(moved_root, {good})), ErrorCodeName(ErrorCode::kInvalidArgument)) << name;
    // An all-zero orientation means "none".
    EXPECT_EQ(
        code(solve(rest, {{"l_arm", somewhere, QuatFromWxyz(0, 0, 0, 0), std::nullopt, 1.0}})),
        "ok")
        << name;
  }
}

// Random reachable targets for two chains at once, solved together.
Rate BothAtOnce(const std::string& solver_name, const Skeleton& s, const std::string& left,
                const std::string& right, const std::vector<int>& posed, int n, unsigned seed) {
  const std::unique_ptr<IkSolver> solver = Solver(solver_name);
  std::mt19937 rng(seed);
  Rate rate;
  const IkOptions options;
  for (int i = 0; i < n; ++i) {
    Pose goal = Pose::Rest(s);
    Randomize(s, posed, rng, &goal);
    const std::vector<IkTarget> targets = {
        {left, EffectorPosition(s, *s.FindChain(left), goal), std::nullopt, std::nullopt, 1.0},
        {right, EffectorPosition(s, *s.FindChain(right), goal), std::nullopt, std::nullopt, 1.0}};
    Result<IkResult> r = solver->Solve(s, Pose::Rest(s), targets, options);
    if (!r.has_value()) {
      ADD_FAILURE() << r.error().message;
      return rate;
    }
    const double error = CheckResult(s, targets, *r, options, solver_name + " both hands");
    // Joints outside both chains keep their rest rotations.
    for (int j = 0; j < s.num_joints(); ++j) {
      const Chain* a = s.FindChain(left);
      const Chain* b = s.FindChain(right);
      const bool in_chains = std::find(a->joints.begin(), a->joints.end(), j) != a->joints.end() ||
                             std::find(b->joints.begin(), b->joints.end(), j) != b->joints.end();
      if (!in_chains) {
        EXPECT_EQ(r->pose.local_rotations[U(j)].coeffs(), Quat::Identity().coeffs()) << s.name(j);
      }
    }
    ++rate.total;
    if (error < kSuccess_m) ++rate.solved;
    rate.worst_m = std::max(rate.worst_m, error);
    rate.iterations += r->iterations;
  }
  std::printf(
      "[ rate     ] %s, %s + %s together: %d/%d = %.2f%% within 0.1 mm, worst %.3g m, "
      "%.1f iterations on average\n",
      solver_name.c_str(), left.c_str(), right.c_str(), rate.solved, rate.total,
      100.0 * rate.fraction(), rate.worst_m,
      static_cast<double>(rate.iterations) / std::max(rate.total, 1));
  return rate;
}

// The default humanoid plus two arm chains that start at the waist, so
// they share the waist and the chest (the sub-base where they split).
Skeleton HumanoidWithSpineArms() {
  RawSkeleton raw = DefaultHumanoidRaw();
  raw.chains.push_back({"l_reach", "waist", "l_wrist", Vec3(0.0, -0.08, 0.0)});
  raw.chains.push_back({"r_reach", "waist", "r_wrist", Vec3(0.0, -0.08, 0.0)});
  Result<Skeleton> s = BuildSkeleton(raw);
  EXPECT_TRUE(s.has_value());
  return std::move(s).value();
}

TEST(FabrikSolver, SolvesBothHandsAtOnce) {
  const Skeleton s = DefaultHumanoid();
  std::vector<int> arms = s.FindChain("l_arm")->joints;
  for (int j : s.FindChain("r_arm")->joints) arms.push_back(j);
  const Rate rate = BothAtOnce("fabrik", s, "l_arm", "r_arm", arms, 200, 17);
  EXPECT_GE(rate.fraction(), 0.985);
}

TEST(FabrikSolver, SolvesBothHandsThroughTheSharedSpine) {
  const Skeleton s = HumanoidWithSpineArms();
  // Targets from random poses of the spine and both arms.
  std::vector<int> posed = s.FindChain("l_reach")->joints;
  for (int j : s.FindChain("r_arm")->joints) posed.push_back(j);
  // Measured 93.5% in the default 100 iterations (98.5% in 300): the rigid
  // chest between the arms converges slowly under the centroid rule.
  const Rate rate = BothAtOnce("fabrik", s, "l_reach", "r_reach", posed, 200, 19);
  EXPECT_GE(rate.fraction(), 0.90);
}

TEST(IkSolvers, SolveBothHandsAtOnce) {
  const Skeleton s = DefaultHumanoid();
  std::vector<int> arms = s.FindChain("l_arm")->joints;
  for (int j : s.FindChain("r_arm")->joints) arms.push_back(j);
  const Skeleton spine = HumanoidWithSpineArms();
  std::vector<int> posed = spine.FindChain("l_reach")->joints;
  for (int j : spine.FindChain("r_arm")->joints) posed.push_back(j);
  for (const std::string name : {"ccd", "dls"}) {
    EXPECT_GE(BothAtOnce(name, s, "l_arm", "r_arm", arms, 100, 23).fraction(), 0.94) << name;
    EXPECT_GE(BothAtOnce(name, spine, "l_reach", "r_reach", posed, 100, 29).fraction(), 0.85)
        << name;
  }
}

TEST(IkSolvers, ReachPositionAndOrientation) {
  const Skeleton s = DefaultHumanoid();
  const Chain* arm = s.FindChain("l_arm");
  const int wrist = arm->joints.back();
  for (const std::string& name : IterativeSolvers()) {
    const std::unique_ptr<IkSolver> solver = Solver(name);
    std::mt19937 rng(31);
    int solved = 0;
    const int n = 100;
    double worst_angle = 0.0;
    for (int i = 0; i < n; ++i) {
      Pose goal = Pose::Rest(s);
      Randomize(s, arm->joints, rng, &goal);
      std::vector<Transform> models(U(s.num_joints()));
      ASSERT_TRUE(LocalToModel(s, goal, models));
      const IkTarget target{"l_arm", EffectorPosition(s, *arm, goal), models[U(wrist)].rotation,
                            std::nullopt, 1.0};
      const IkOptions options;
      Result<IkResult> r = solver->Solve(s, Pose::Rest(s), std::span(&target, 1), options);
      ASSERT_TRUE(r.has_value());
      const double error = CheckResult(s, std::span(&target, 1), *r, options, name);
      ASSERT_TRUE(LocalToModel(s, r->pose, models));
      const double angle = AngleBetween(models[U(wrist)].rotation, *target.orientation);
      if (error < kSuccess_m && angle < 1e-3) ++solved;
      worst_angle = std::max(worst_angle, error < kSuccess_m ? angle : 0.0);
    }
    std::printf(
        "[ rate     ] %s with orientation: %d/%d within 0.1 mm and 1 mrad (worst angle "
        "when placed: %.3g rad)\n",
        name.c_str(), solved, n, worst_angle);
    // Position and orientation pin the 7-DOF arm down to one free DOF, and
    // the wrist's limits decide which shoulder/elbow poses leave the hand
    // orientation possible. Measured: CCD 87, FABRIK 98, DLS 91 of 100.
    EXPECT_GE(solved, name == "fabrik" ? 95 : 82) << name;
  }
}

TEST(IkSolvers, StartAtTheTargetTakesNoIterations) {
  const Skeleton s = DefaultHumanoid();
  const Chain* arm = s.FindChain("l_arm");
  std::mt19937 rng(37);
  Pose start = Pose::Rest(s);
  Randomize(s, AllJoints(s), rng, &start);
  const IkTarget target{"l_arm", EffectorPosition(s, *arm, start), std::nullopt, std::nullopt, 1.0};
  for (const std::string& name : IterativeSolvers()) {
    Result<IkResult> r = Solver(name)->Solve(s, start, std::span(&target, 1), IkOptions{});
    ASSERT_TRUE(r.has_value());
    EXPECT_TRUE(r->reached) << name;
    EXPECT_EQ(r->iterations, 0) << name;
    EXPECT_TRUE(r->note.empty()) << r->note;
    for (int j = 0; j < s.num_joints(); ++j) {
      EXPECT_QUAT_NEAR(start.local_rotations[U(j)], r->pose.local_rotations[U(j)], 1e-12) << name;
    }
  }
}

TEST(IkSolvers, AreDeterministic) {
  const Skeleton s = DefaultHumanoid();
  // Behind the back: unreachable, so every restart is used.
  const IkTarget target{"l_arm", Vec3(0.2, 1.3, -0.8), std::nullopt, std::nullopt, 1.0};
  for (const std::string& name : IterativeSolvers()) {
    const std::unique_ptr<IkSolver> solver = Solver(name);
    Result<IkResult> a = solver->Solve(s, Pose::Rest(s), std::span(&target, 1), IkOptions{});
    Result<IkResult> b = solver->Solve(s, Pose::Rest(s), std::span(&target, 1), IkOptions{});
    ASSERT_TRUE(a.has_value() && b.has_value());
    EXPECT_EQ(a->error_m, b->error_m) << name;
    EXPECT_EQ(a->iterations, b->iterations) << name;
    for (size_t j = 0; j < a->pose.local_rotations.size(); ++j) {
      EXPECT_EQ(a->pose.local_rotations[j].coeffs(), b->pose.local_rotations[j].coeffs()) << name;
    }
  }
}

TEST(IkSolvers, WithoutLimitsReachWhatTheLimitsForbid) {
  const Skeleton s = DefaultHumanoid();
  const Chain* arm = s.FindChain("l_arm");
  // The hand behind the shoulder blade: the elbow bent backwards.
  Pose goal = Pose::Rest(s);
  goal.local_rotations[U(arm->joints[1])] = AxisAngle(Vec3::UnitX(), 2.0);
  const IkTarget target{"l_arm", EffectorPosition(s, *arm, goal), std::nullopt, std::nullopt, 1.0};
  IkOptions free;
  free.respect_limits = false;
  for (const std::string& name : IterativeSolvers()) {
    const std::unique_ptr<IkSolver> solver = Solver(name);
    Result<IkResult> r = solver->Solve(s, Pose::Rest(s), std::span(&target, 1), free);
    ASSERT_TRUE(r.has_value());
    EXPECT_TRUE(r->reached) << name << ": " << r->note;
    EXPECT_LE(r->error_m, free.tolerance_m) << name;
    Result<IkResult> limited = solver->Solve(s, Pose::Rest(s), std::span(&target, 1), IkOptions{});
    ASSERT_TRUE(limited.has_value());
    ExpectWithinLimits(s, limited->pose, name);
  }
}

TEST(IkSolvers, MakeIkSolverKnowsEverySolver) {
  for (const std::string& name : IterativeSolvers()) {
    EXPECT_EQ(Solver(name)->name(), name);
  }
  EXPECT_EQ(MakeCcdSolver()->name(), "ccd");
  EXPECT_EQ(MakeFabrikSolver()->name(), "fabrik");
  EXPECT_EQ(MakeDlsSolver()->name(), "dls");
  Result<std::unique_ptr<IkSolver>> analytic = MakeIkSolver("analytic");
  ASSERT_TRUE(analytic.has_value());
  EXPECT_EQ((*analytic)->name(), "analytic");
  Result<std::unique_ptr<IkSolver>> unknown = MakeIkSolver("jacobian-transpose");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_EQ(unknown.error().code, ErrorCode::kNotFound);
}

TEST(IkSolvers, EffectorPositionIsForwardKinematicsPlusTheOffset) {
  const Skeleton s = DefaultHumanoid();
  std::mt19937 rng(41);
  std::vector<Transform> models(U(s.num_joints()));
  for (int i = 0; i < 50; ++i) {
    Pose pose = Pose::Rest(s);
    Randomize(s, AllJoints(s), rng, &pose);
    pose.root_translation_m = Vec3(0.01 * i, 1.0, -0.02 * i);
    ASSERT_TRUE(LocalToModel(s, pose, models));
    for (const Chain& chain : s.chains()) {
      const Vec3 expected = models[U(chain.joints.back())].Apply(chain.effector_offset_m);
      EXPECT_VEC3_NEAR(expected, EffectorPosition(s, chain, pose), 1e-12) << chain.name;
    }
  }
}

}  // namespace
}  // namespace pb
