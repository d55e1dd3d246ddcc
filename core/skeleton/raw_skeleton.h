// core/skeleton/raw_skeleton.h: the editable skeleton that importers produce.
//
// A RawSkeleton is a plain tree of joints that is easy to build and change
// (importers, the studio, scaling). It is never used at run time: pass it to
// BuildSkeleton() (core/skeleton/skeleton_builder.h), which validates it once
// and returns the frozen, flat Skeleton that FK, IK and sampling use.
#pragma once

#include <string>
#include <vector>

#include "core/kinematics/joint_limits.h"
#include "core/math/transform.h"

namespace pb {

struct RawJoint {
  // Unique, non-empty. H-Anim names for the default humanoid ("l_elbow").
  std::string name;
  // Rest transform relative to the parent joint (model space for a root).
  // Metres; rotation must be a unit quaternion.
  Transform rest_local;
  std::vector<RawJoint> children;
  // What rotations relative to the rest rotation the joint allows
  // (core/kinematics/joint_limits.h). Free by default.
  JointLimit limit = JointLimit::Free();
};

// A kinematic chain: the joints from `root` down to `tip`, for IK and for
// grouping (e.g. "l_arm": l_shoulder -> l_wrist). `tip` must descend from
// `root`.
struct RawChain {
  std::string name;
  std::string root;
  std::string tip;
  // The end effector, in the tip joint's local frame (metres): what IK
  // places on a target, e.g. the middle of the hand beyond the wrist.
  Vec3 effector_offset_m = Vec3::Zero();
};

struct RawSkeleton {
  std::vector<RawJoint> roots;
  std::vector<RawChain> chains;
};

}  // namespace pb
