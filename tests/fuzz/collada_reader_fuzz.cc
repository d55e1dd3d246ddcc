// tests/fuzz/collada_reader_fuzz.cc: libFuzzer target for the COLLADA
// skeleton reader (core/formats/collada_reader.h), fed from memory.
//
// Any input may fail, but never crash or hang; an error names the file and
// its line (or byte offset) lies within the input. Whatever reads must be a
// skeleton BuildSkeleton() accepts, in the reader's joint order: parents
// before children, unique non-empty names, skin joints in range. Inputs
// that read are read once more with the bind pose as rest pose.
//
// The instancing limits are a tenth of the defaults: the reader is linear in
// them, but 200'000 joints under the sanitizers take longer than the 10 s
// timeout, which should flag work that grows faster than that.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <unordered_set>

#include "core/formats/collada_reader.h"
#include "core/skeleton/skeleton_builder.h"

namespace {

void CheckError(const pb::Error& e, std::string_view bytes) {
  if (e.file != "fuzz.dae") std::abort();
  // Every line the decoded text has ends in a '\n' that the input holds in
  // some encoding (one 0x0A byte in UTF-8 and ISO-8859-1, one in each
  // UTF-16 code unit 0x000A).
  const auto lines = static_cast<int64_t>(std::count(bytes.begin(), bytes.end(), '\n')) + 1;
  if (e.line < 0 || e.line > lines) std::abort();
  if (e.line > 0 && e.column < 1) std::abort();
  if (e.byte_offset > static_cast<int64_t>(bytes.size())) std::abort();
}

size_t CountRaw(const pb::RawJoint& j) {
  size_t n = 1;
  for (const pb::RawJoint& c : j.children) n += CountRaw(c);
  return n;
}

void CheckSkeleton(const pb::ColladaSkeleton& s) {
  const size_t n = s.joints.size();
  if (n == 0) std::abort();
  std::unordered_set<std::string> names;
  size_t roots = 0;
  for (size_t j = 0; j < n; ++j) {
    const pb::ColladaJoint& joint = s.joints[j];
    if (joint.name.empty() || !names.insert(joint.name).second) std::abort();
    if (joint.parent != pb::Skeleton::kNoParent &&
        (joint.parent < 0 || static_cast<size_t>(joint.parent) >= j)) {
      std::abort();
    }
    if (joint.parent == pb::Skeleton::kNoParent) ++roots;
  }
  if (s.roots.size() != roots || s.skeleton.roots.size() != roots) std::abort();
  size_t raw = 0;
  for (const pb::RawJoint& r : s.skeleton.roots) raw += CountRaw(r);
  if (raw != n) std::abort();
  for (const pb::ColladaSkin& skin : s.skins) {
    if (skin.joints.size() != skin.joint_names.size()) std::abort();
    for (int j : skin.joints) {
      if (j < -1 || j >= static_cast<int>(n)) std::abort();
    }
  }
  auto built = pb::BuildSkeleton(s.skeleton);
  if (!built || static_cast<size_t>(built->num_joints()) != n) std::abort();
  for (size_t j = 0; j < n; ++j) {
    const int i = static_cast<int>(j);
    if (built->name(i) != s.joints[j].name) std::abort();
    if (built->parent(i) != s.joints[j].parent) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  pb::ColladaReadOptions options;
  options.max_scene_nodes = 20'000;
  options.max_skin_joints = 20'000;
  auto scene = pb::ReadColladaSkeleton(bytes, "fuzz.dae", options);
  if (!scene) {
    CheckError(scene.error(), bytes);
    return 0;
  }
  CheckSkeleton(*scene);
  pb::ColladaReadOptions bind = options;
  bind.rest_pose = pb::ColladaRestPose::kBindPose;
  auto bound = pb::ReadColladaSkeleton(bytes, "fuzz.dae", bind);
  if (!bound) {
    CheckError(bound.error(), bytes);
    return 0;
  }
  CheckSkeleton(*bound);
  return 0;
}
