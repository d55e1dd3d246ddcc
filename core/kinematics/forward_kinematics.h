// core/kinematics/forward_kinematics.h: local joint rotations -> model space.
//
// One loop over the skeleton's flat parent array: model[j] =
// model[parent(j)] * local[j], where local[j] is the joint's rest translation
// with the pose's rotation (and, for joint 0, the pose's root translation).
// Borrows everything; allocates nothing.
#pragma once

#include <span>

#include "core/animation/pose.h"
#include "core/math/transform.h"
#include "core/skeleton/skeleton.h"

namespace pb {

// Fills `models` (size num_joints()) with model-space joint transforms.
// Returns false, leaving `models` untouched, when a buffer has the wrong size.
[[nodiscard]] bool LocalToModel(const Skeleton& skeleton, const Pose& pose,
                                std::span<Transform> models);

}  // namespace pb
