// tests/fuzz/anvil_annotation_fuzz.cc: libFuzzer target for the ANVIL
// annotation reader and the pose attribute.
//
// Any input may fail, but never crash or hang. Whatever parses must
// serialize to something that parses again with the same tracks, and
// reading key poses from any element either fails cleanly or yields unit
// quaternions.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/formats/anvil_annotation.h"
#include "core/math/quat.h"
#include "core/skeleton/default_humanoid.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const pb::Skeleton skeleton = pb::DefaultHumanoid();
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto doc = pb::AnvilAnnotation::Parse(bytes, "fuzz.anvil");
  if (!doc) return 0;
  const auto tracks = doc->Tracks();
  auto again = pb::AnvilAnnotation::Parse(doc->Serialize(), "reserialized.anvil");
  if (!again || again->Tracks().size() != tracks.size()) std::abort();
  for (const pb::AnvilTrackInfo& t : tracks) {
    for (const pb::AnvilElementInfo& e : t.elements) {
      auto keys = doc->ReadKeyPoses(skeleton, t.name, e.index);
      if (!keys) continue;
      for (const pb::KeyPose& k : keys->keys()) {
        for (const pb::Quat& q : k.pose.local_rotations) {
          if (!pb::IsUnit(q)) std::abort();
        }
      }
    }
  }
  return 0;
}
