#include "core/kinematics/forward_kinematics.h"

namespace pb {

Pose Pose::Rest(const Skeleton& skeleton) {
  Pose pose;
  pose.local_rotations.reserve(static_cast<size_t>(skeleton.num_joints()));
  for (const Transform& t : skeleton.rest_locals()) {
    pose.local_rotations.push_back(t.rotation);
  }
  pose.root_translation_m = skeleton.rest_locals()[0].translation_m;
  return pose;
}

bool LocalToModel(const Skeleton& skeleton, const Pose& pose,
                  std::span<Transform> models) {
  const auto n = static_cast<size_t>(skeleton.num_joints());
  if (models.size() != n || pose.local_rotations.size() != n) return false;
  const auto parents = skeleton.parents();
  const auto rest = skeleton.rest_locals();
  for (size_t j = 0; j < n; ++j) {
    const Transform local{
        j == 0 ? pose.root_translation_m : rest[j].translation_m,
        pose.local_rotations[j]};
    const int p = parents[j];
    models[j] = p == Skeleton::kNoParent
                    ? local
                    : models[static_cast<size_t>(p)] * local;
  }
  return true;
}

}  // namespace pb
