// core/skeleton/skeleton_builder.h: RawSkeleton -> validated runtime Skeleton.
#pragma once

#include "core/result.h"
#include "core/skeleton/raw_skeleton.h"
#include "core/skeleton/skeleton.h"

namespace pb {

// Validates `raw` and flattens it depth-first. Fails with kInvalidArgument
// when the skeleton has no joint, a joint name is empty or repeated, a rest
// rotation is not a unit quaternion, a translation is not finite, or a chain
// names an unknown joint or a tip that does not descend from its root.
Result<Skeleton> BuildSkeleton(const RawSkeleton& raw);

}  // namespace pb
