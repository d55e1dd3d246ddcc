#include "bench/bench_arm.h"

#include <cassert>
#include <string>
#include <utility>

#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/joint_limits.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"

namespace pb::bench {
namespace {

// The limit of the default humanoid's joint `name`.
JointLimit HumanoidLimit(const Skeleton& humanoid, const char* name) {
  const std::optional<int> j = humanoid.FindJoint(name);
  assert(j.has_value());
  return humanoid.limits()[static_cast<size_t>(*j)];
}

RawJoint Joint(std::string name, const Vec3& translation_m, JointLimit limit,
               std::vector<RawJoint> children = {}) {
  RawJoint j;
  j.name = std::move(name);
  j.rest_local.translation_m = translation_m;
  j.limit = limit;
  j.children = std::move(children);
  return j;
}

Vec3 SwingB(const JointLimit& ball) { return ball.twist_axis.cross(ball.swing_axis_a); }

}  // namespace

RawSkeleton BenchArmRaw() {
  const Skeleton humanoid = DefaultHumanoid();
  RawSkeleton raw;
  raw.roots.push_back(Joint(
      "base", Vec3::Zero(), JointLimit::Free(),
      {Joint("l_shoulder", Vec3::Zero(), HumanoidLimit(humanoid, "l_shoulder"),
             {Joint("l_elbow", Vec3(0.0, -0.30, 0.0), HumanoidLimit(humanoid, "l_elbow"),
                    {Joint("l_wrist", Vec3(0.0, -0.27, 0.0),
                           HumanoidLimit(humanoid, "l_wrist"))})})}));
  raw.chains.push_back({"l_arm", "l_shoulder", "l_wrist", Vec3(0.0, -0.08, 0.0)});
  return raw;
}

BenchArm MakeBenchArm() {
  Result<Skeleton> built = BuildSkeleton(BenchArmRaw());
  assert(built.has_value());
  BenchArm arm{std::move(built).value(), nullptr, 0, 0, 0, {}, {}, {}};
  arm.chain = arm.skeleton.FindChain("l_arm");
  assert(arm.chain != nullptr && arm.chain->joints.size() == 3);
  arm.shoulder = arm.chain->joints[0];
  arm.elbow = arm.chain->joints[1];
  arm.wrist = arm.chain->joints[2];

  const auto limits = arm.skeleton.limits();
  const JointLimit& sh = limits[static_cast<size_t>(arm.shoulder)];
  const JointLimit& el = limits[static_cast<size_t>(arm.elbow)];
  const JointLimit& wr = limits[static_cast<size_t>(arm.wrist)];
  assert(sh.type == JointType::kBall && el.type == JointType::kHinge &&
         wr.type == JointType::kBall);
  // Shoulder: swing a, swing b, twist (delta = swing * twist, as the ball).
  arm.axes[0] = sh.swing_axis_a;
  arm.min_rad[0] = -sh.swing_a_neg_rad;
  arm.max_rad[0] = sh.swing_a_pos_rad;
  arm.axes[1] = SwingB(sh);
  arm.min_rad[1] = -sh.swing_b_neg_rad;
  arm.max_rad[1] = sh.swing_b_pos_rad;
  arm.axes[2] = sh.twist_axis;
  arm.min_rad[2] = sh.twist_min_rad;
  arm.max_rad[2] = sh.twist_max_rad;
  // Elbow hinge.
  arm.axes[3] = el.hinge_axis;
  arm.min_rad[3] = el.min_rad;
  arm.max_rad[3] = el.max_rad;
  // Wrist: the forearm twist first, then the wrist's two swings.
  arm.axes[4] = wr.twist_axis;
  arm.min_rad[4] = wr.twist_min_rad;
  arm.max_rad[4] = wr.twist_max_rad;
  arm.axes[5] = wr.swing_axis_a;
  arm.min_rad[5] = -wr.swing_a_neg_rad;
  arm.max_rad[5] = wr.swing_a_pos_rad;
  arm.axes[6] = SwingB(wr);
  arm.min_rad[6] = -wr.swing_b_neg_rad;
  arm.max_rad[6] = wr.swing_b_pos_rad;
  return arm;
}

Pose ArmPose(const BenchArm& arm, const ArmJoints& q) {
  Pose pose = Pose::Rest(arm.skeleton);
  const auto r = [&](size_t i) { return AxisAngle(arm.axes[i], q[i]); };
  pose.local_rotations[static_cast<size_t>(arm.shoulder)] = r(0) * r(1) * r(2);
  pose.local_rotations[static_cast<size_t>(arm.elbow)] = r(3);
  pose.local_rotations[static_cast<size_t>(arm.wrist)] = r(4) * r(5) * r(6);
  return pose;
}

Vec3 ArmEffector(const BenchArm& arm, const Pose& pose, std::span<Transform> models) {
  const bool ok = LocalToModel(arm.skeleton, pose, models);
  assert(ok);
  (void)ok;
  return models[static_cast<size_t>(arm.wrist)].Apply(arm.chain->effector_offset_m);
}

bool ArmWithinLimits(const BenchArm& arm, const Pose& pose) {
  const auto rest = arm.skeleton.rest_locals();
  const auto limits = arm.skeleton.limits();
  for (const int j : arm.chain->joints) {
    const auto i = static_cast<size_t>(j);
    const Quat delta = rest[i].rotation.conjugate() * pose.local_rotations[i];
    if (!WithinLimit(limits[i], delta)) return false;
  }
  return true;
}

}  // namespace pb::bench
