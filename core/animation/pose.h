// core/animation/pose.h: one pose of a skeleton.
//
// A Pose holds every joint's full local rotation (relative to its parent,
// replacing the rest rotation, so the rest pose is the skeleton's rest
// rotations) and the model-space translation of the first root joint.
// Indices follow the Skeleton's joint order; size with num_joints().
#pragma once

#include <vector>

#include "core/math/quat.h"
#include "core/skeleton/skeleton.h"

namespace pb {

struct Pose {
  std::vector<Quat> local_rotations;
  Vec3 root_translation_m = Vec3::Zero();

  // The rest pose of `skeleton`.
  static Pose Rest(const Skeleton& skeleton);
};

}  // namespace pb
