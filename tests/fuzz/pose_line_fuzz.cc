// tests/fuzz/pose_line_fuzz.cc: libFuzzer target for the pose lines that
// `posebridge render --pose` reads (cli::ParsePoseLine).
//
// Any line may fail, with a message; one that reads is a pose of the
// skeleton: a unit rotation per joint and a finite root translation.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "cli/common.h"
#include "core/skeleton/default_humanoid.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const pb::Skeleton skeleton = pb::DefaultHumanoid();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const pb::Result<pb::Pose> pose = pb::cli::ParsePoseLine(text, skeleton);
  if (!pose) {
    if (pose.error().message.empty()) std::abort();
    return 0;
  }
  if (pose->local_rotations.size() != static_cast<size_t>(skeleton.num_joints())) std::abort();
  for (const pb::Quat& q : pose->local_rotations) {
    if (!(std::abs(q.norm() - 1.0) < 1e-9)) std::abort();
  }
  if (!pose->root_translation_m.allFinite()) std::abort();
  return 0;
}
