#include "core/kinematics/pose_handles.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <span>
#include <vector>

#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/ik_solver.h"
#include "core/kinematics/joint_limits.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::string Deg(double rad) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f deg", rad / kDeg);
  return buf;
}

Result<ArmChain> CheckedArm(const Skeleton& skeleton, const Pose& pose, std::string_view chain) {
  auto arm = FindArmChain(skeleton, chain);
  if (!arm) return Fail(arm.error());
  if (pose.local_rotations.size() != static_cast<size_t>(skeleton.num_joints())) {
    return Fail(ErrorCode::kInvalidArgument, "pose does not fit the skeleton");
  }
  return arm;
}

std::vector<Transform> Models(const Skeleton& skeleton, const Pose& pose) {
  std::vector<Transform> models(static_cast<size_t>(skeleton.num_joints()));
  const bool ok = LocalToModel(skeleton, pose, models);
  (void)ok;  // sizes were checked by CheckedArm
  return models;
}

double HingeAngle(const JointLimit& hinge, const Quat& delta) {
  Quat swing, twist;
  SwingTwist(delta, hinge.hinge_axis, &swing, &twist);
  const Quat c = Canonicalize(twist);
  return 2.0 * std::atan2(c.vec().dot(hinge.hinge_axis), c.w());
}

}  // namespace

Result<HandleResult> SetSwivel(const Skeleton& skeleton, const Pose& pose, std::string_view chain,
                               double swivel_rad) {
  auto arm = CheckedArm(skeleton, pose, chain);
  if (!arm) return Fail(arm.error());
  if (!std::isfinite(swivel_rad)) return Fail(ErrorCode::kInvalidArgument, "swivel is not finite");
  const double want = std::remainder(swivel_rad, 2.0 * std::numbers::pi);
  // The nearest allowed swivel, by the same intervals the GUI shows.
  auto intervals = AllowedSwivelIntervals(skeleton, pose, chain);
  if (!intervals) return Fail(intervals.error());
  double use = want, gap = 1e300;
  for (const SwivelInterval& v : *intervals) {
    if (want >= v.lo_rad && want <= v.hi_rad) {
      gap = 0.0;
      use = want;
      break;
    }
    for (double edge : {v.lo_rad, v.hi_rad}) {
      const double g = std::abs(std::remainder(edge - want, 2.0 * std::numbers::pi));
      if (g < gap) {
        gap = g;
        use = edge;
      }
    }
  }
  const std::vector<Transform> models = Models(skeleton, pose);
  const Transform& wrist = models[static_cast<size_t>(arm->wrist)];
  // The analytic solver with the hand's own position and orientation as the
  // target: the wrist point is then the current wrist, and only the swivel
  // changes.
  IkTarget target;
  target.chain = arm->chain->name;
  target.position_m = wrist.Apply(arm->chain->effector_offset_m);
  target.orientation = wrist.rotation;
  target.swivel_rad = use;
  const auto solver = MakeAnalyticArmSolver();
  auto solved = solver->Solve(skeleton, pose, std::span<const IkTarget>(&target, 1), IkOptions{});
  if (!solved) return Fail(solved.error());
  HandleResult out;
  out.pose = std::move(solved->pose);
  out.clamped = gap > 0.0;
  if (intervals->empty()) {
    out.note = "no swivel keeps this hand within the limits: " + solved->note;
  } else if (out.clamped) {
    out.note = "swivel " + Deg(want) + " not allowed by the shoulder and wrist limits; used " +
               Deg(use) + " (nearest allowed)";
  }
  return out;
}

Result<double> GetElbowAngle(const Skeleton& skeleton, const Pose& pose, std::string_view chain) {
  auto arm = CheckedArm(skeleton, pose, chain);
  if (!arm) return Fail(arm.error());
  const auto e = static_cast<size_t>(arm->elbow);
  return HingeAngle(skeleton.limits()[e],
                    skeleton.rest_locals()[e].rotation.conjugate() * pose.local_rotations[e]);
}

Result<HandleResult> BendElbow(const Skeleton& skeleton, const Pose& pose, std::string_view chain,
                               double angle_rad, ElbowBend mode) {
  auto current = GetElbowAngle(skeleton, pose, chain);
  if (!current) return Fail(current.error());
  if (!std::isfinite(angle_rad)) {
    return Fail(ErrorCode::kInvalidArgument, "elbow angle is not finite");
  }
  const ArmChain arm = *FindArmChain(skeleton, chain);
  const auto e = static_cast<size_t>(arm.elbow);
  const JointLimit& hinge = skeleton.limits()[e];
  const double wanted = mode == ElbowBend::kBy ? *current + angle_rad : angle_rad;
  const double angle = std::clamp(wanted, hinge.min_rad, hinge.max_rad);
  HandleResult out;
  out.pose = pose;
  out.pose.local_rotations[e] =
      skeleton.rest_locals()[e].rotation * AxisAngle(hinge.hinge_axis, angle);
  if (angle != wanted) {
    out.clamped = true;
    out.note = "elbow angle " + Deg(wanted) + " limited to " + Deg(angle);
  }
  return out;
}

Result<HandleResult> SetHandOrientation(const Skeleton& skeleton, const Pose& pose,
                                        std::string_view chain, const Quat& rotation,
                                        HandFrame frame) {
  auto arm = CheckedArm(skeleton, pose, chain);
  if (!arm) return Fail(arm.error());
  if (!IsUnit(rotation)) {
    return Fail(ErrorCode::kInvalidArgument, "hand orientation is not a unit quaternion");
  }
  const auto w = static_cast<size_t>(arm->wrist);
  Quat local = rotation.normalized();
  if (frame == HandFrame::kModel) {
    const std::vector<Transform> models = Models(skeleton, pose);
    local = models[static_cast<size_t>(arm->elbow)].rotation.conjugate() * local;
  }
  const Quat rest = skeleton.rest_locals()[w].rotation;
  const Quat delta = rest.conjugate() * local;
  const Quat allowed = ClampToLimit(skeleton.limits()[w], delta);
  HandleResult out;
  out.pose = pose;
  out.pose.local_rotations[w] = (rest * allowed).normalized();
  const double off = AngleBetween(delta, allowed);
  if (off > 1e-9) {
    out.clamped = true;
    out.note = "hand orientation limited by the wrist (" + Deg(off) + " off)";
  }
  return out;
}

Result<Pose> ResetToNeutral(const Skeleton& skeleton, const Pose& pose, std::string_view chain) {
  const Chain* c = skeleton.FindChain(chain);
  if (c == nullptr) {
    return Fail(ErrorCode::kNotFound, "no chain '" + std::string(chain) + "' in the skeleton");
  }
  if (pose.local_rotations.size() != static_cast<size_t>(skeleton.num_joints())) {
    return Fail(ErrorCode::kInvalidArgument, "pose does not fit the skeleton");
  }
  Pose out = pose;
  for (int j : c->joints) {
    out.local_rotations[static_cast<size_t>(j)] =
        skeleton.rest_locals()[static_cast<size_t>(j)].rotation;
  }
  return out;
}

Pose ResetToNeutral(const Skeleton& skeleton) { return Pose::Rest(skeleton); }

}  // namespace pb
