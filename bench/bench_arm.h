// bench/bench_arm.h: the 7-DOF arm that every IK benchmark solves.
//
// The "bench arm" is a posebridge skeleton with one chain, "l_arm":
//   base (fixed root at the origin, not in the chain)
//   l_shoulder  ball (3 DOF)           at the origin
//   l_elbow     hinge about X (1 DOF)  0.30 m below the shoulder
//   l_wrist     ball (3 DOF: the forearm twist is its twist, plus 2 swings)
//               0.27 m below the elbow
//   effector    0.08 m below the wrist (Chain::effector_offset_m)
// Rest rotations are the identity, the arm hangs along -Y, and the limits
// are the default humanoid's left arm (core/skeleton/default_humanoid.h).
//
// The same kinematics as 7 revolute joints (bench/kdl_arm.h builds the KDL
// chain from this description), in chain order:
//   0 shoulder swing about a (X), 1 shoulder swing about b (Z),
//   2 shoulder twist about -Y, 3 elbow about X, 4 forearm twist about -Y,
//   5 wrist swing about a (X), 6 wrist swing about b (Z).
// A joint vector maps onto a Pose by composing the revolute rotations per
// joint: shoulder = R0 R1 R2, elbow = R3, wrist = R4 R5 R6 (ArmPose()).
// Each revolute joint has a box range taken from the ball or hinge limit
// (swing a in [-a_neg, a_pos], b in [-b_neg, b_pos], twist in [min, max]);
// the box contains the ball's elliptic swing range but is larger, so a
// joint vector inside the box may still violate the JointLimit
// (ArmWithinLimits() is the authority).
//
// Ownership: a BenchArm owns its Skeleton and is move-only; `chain` points
// into the Skeleton's chain vector, which a move keeps in place.
// Thread safety: const after MakeBenchArm(); share freely.
#pragma once

#include <array>
#include <span>

#include "core/animation/pose.h"
#include "core/math/quat.h"
#include "core/math/transform.h"
#include "core/skeleton/raw_skeleton.h"
#include "core/skeleton/skeleton.h"

namespace pb::bench {

inline constexpr int kArmDofs = 7;
// Revolute joint values in chain order (see above), radians.
using ArmJoints = std::array<double, kArmDofs>;

struct BenchArm {
  Skeleton skeleton;
  const Chain* chain = nullptr;  // "l_arm", inside `skeleton`
  int shoulder = 0, elbow = 0, wrist = 0;  // joint indices
  // Per revolute DOF: its unit axis in the owning joint's local frame.
  std::array<Vec3, kArmDofs> axes;
  // Per revolute DOF: its box range, radians.
  ArmJoints min_rad{}, max_rad{};
};

// The bench arm as an editable skeleton (limits from DefaultHumanoidRaw()).
RawSkeleton BenchArmRaw();

// Builds the bench arm. Asserts on failure (the description is fixed).
BenchArm MakeBenchArm();

// The pose of the bench arm for joint values `q` (all other joints rest).
Pose ArmPose(const BenchArm& arm, const ArmJoints& q);

// The model-space end effector of `pose`, by posebridge FK. `models` is
// scratch space of num_joints() transforms.
Vec3 ArmEffector(const BenchArm& arm, const Pose& pose, std::span<Transform> models);

// True when every joint of `pose` is within its JointLimit (to 1e-9 rad).
bool ArmWithinLimits(const BenchArm& arm, const Pose& pose);

}  // namespace pb::bench
