// core/kinematics/pose_handles.h: fine-tuning handles for an arm, as in the
// original Pose Editor.
//
// After IK (or a puppet) has placed a hand, the annotator adjusts the pose
// with a few direct handles: swing the elbow about the shoulder-wrist axis
// (the swivel angle) without moving the hand, bend the elbow, set the hand's
// orientation, or return a chain (or the whole figure) to its rest pose.
// Each handle is a pure function of (skeleton, pose, chain name): it returns
// a new pose in which only the chain's joints changed, every changed joint
// within its JointLimit. When a limit changes what was asked for, the result
// says so (HandleResult::clamped, note) instead of failing.
//
// Arm chains are those FindArmChain() accepts (core/kinematics/
// ik_analytic_arm.h: shoulder, hinge elbow, wrist), like "l_arm" / "r_arm".
// The swivel convention, GetSwivel() (the swivel a GUI shows) and
// AllowedSwivelIntervals() (the range SetSwivel can reach) are declared
// there, next to the solver that shares them.
//
// Errors: kNotFound for an unknown chain, kUnsupported for a chain that is
// not an arm, kInvalidArgument for a pose that does not fit the skeleton or
// a value that is not finite (or a rotation that is not unit).
//
// Ownership: borrows its arguments for the call; returns new poses.
// Thread safety: pure functions; call from any thread.
#pragma once

#include <string>
#include <string_view>

#include "core/animation/pose.h"
#include "core/kinematics/ik_analytic_arm.h"
#include "core/math/quat.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

struct HandleResult {
  Pose pose;             // the whole pose; only the chain's joints differ
  bool clamped = false;  // a joint limit changed the request
  std::string note;      // what was limited, for a status line; else empty
};

// Turns the arm about its shoulder->wrist axis to `swivel_rad` (the
// convention of ik_analytic_arm.h), keeping the wrist position and the
// model-space hand orientation. A swivel outside AllowedSwivelIntervals()
// becomes the nearest allowed one (clamped = true). `pose` should be within
// the limits (then the wrist stays put to rounding, ~1e-15 m).
Result<HandleResult> SetSwivel(const Skeleton& skeleton, const Pose& pose, std::string_view chain,
                               double swivel_rad);

// The elbow's hinge angle relative to rest, radians about the limit's hinge
// axis (default humanoid: 0 straight, negative flexes, -150 deg at most).
Result<double> GetElbowAngle(const Skeleton& skeleton, const Pose& pose, std::string_view chain);

enum class ElbowBend {
  kBy,  // angle_rad is added to the current hinge angle
  kTo,  // angle_rad is the new hinge angle
};

// Bends the elbow, clamped to its hinge limit. Only the forearm and the hand
// move: the shoulder and the wrist keep their local rotations, so the hand
// turns with the forearm.
Result<HandleResult> BendElbow(const Skeleton& skeleton, const Pose& pose, std::string_view chain,
                               double angle_rad, ElbowBend mode = ElbowBend::kBy);

enum class HandFrame {
  kModel,  // `rotation` is the wrist joint's model-space rotation
  kLocal,  // `rotation` is the wrist's local rotation (relative to the forearm)
};

// Sets the hand (wrist joint) orientation. The wrist's flexion/extension,
// radial/ulnar deviation and twist (the forearm's pronation/supination) are
// clamped to its limit (ClampToLimit), so a model-space orientation the
// wrist cannot take gives the nearest one it can. Shoulder and elbow do not
// move.
Result<HandleResult> SetHandOrientation(const Skeleton& skeleton, const Pose& pose,
                                        std::string_view chain, const Quat& rotation,
                                        HandFrame frame = HandFrame::kModel);

// `pose` with the joints of any chain (not only arms) at their rest
// rotations. kNotFound for an unknown chain.
Result<Pose> ResetToNeutral(const Skeleton& skeleton, const Pose& pose, std::string_view chain);

// The whole skeleton's rest pose (Pose::Rest).
Pose ResetToNeutral(const Skeleton& skeleton);

}  // namespace pb
