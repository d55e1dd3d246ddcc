// tests/helpers/pose_json.h: the pose of one `--jsonl` pose line
// ({"joints":{name:[w,x,y,z]}, ...}), for tests that check where a replay
// put a joint.
#pragma once

#include <nlohmann/json.hpp>

#include "core/animation/pose.h"
#include "core/math/quat.h"
#include "core/skeleton/skeleton.h"

namespace pb::testing {

inline Pose PoseFromJsonLine(const Skeleton& skeleton, const nlohmann::json& line) {
  Pose pose = Pose::Rest(skeleton);
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const auto& q = line["joints"][skeleton.name(j)];
    pose.local_rotations[static_cast<size_t>(j)] = QuatFromWxyz(
        q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
  }
  return pose;
}

}  // namespace pb::testing
