// core/skeleton/default_humanoid.h: the default annotation skeleton.
//
// The humanoid of the original ANVIL pose-annotation work, with H-Anim joint
// names, plus a head joint:
//   pelvis_root, waist, chest, neck, head,
//   l_shoulder, l_elbow, l_wrist, r_shoulder, r_elbow, r_wrist,
//   l_hip, l_knee, l_ankle, r_hip, r_knee, r_ankle
// Proportions are those of a 1.75 m adult standing with the arms hanging,
// in metres, Y up, facing +Z (so the figure's left is +X). Every rest
// rotation is the identity, so a joint's local rotation *is* its bend.
// Chains: "l_arm" (l_shoulder -> l_wrist, effector 8 cm past the wrist),
// "r_arm", "l_leg" (l_hip -> l_ankle) and "r_leg". Every joint but the root
// has anatomical limits (docs/kinematics/joint-limits.md): 3-DOF balls for
// spine, neck, head, shoulders, hips and wrists (the wrist's twist is the
// forearm's pronation), hinges for elbows and knees, a 2-DOF ankle.
#pragma once

#include <string_view>

#include "core/skeleton/raw_skeleton.h"
#include "core/skeleton/skeleton.h"

namespace pb {

inline constexpr std::string_view kDefaultSkeletonName = "default";

RawSkeleton DefaultHumanoidRaw();
Skeleton DefaultHumanoid();

}  // namespace pb
