// tests/fuzz/eaf_reader_fuzz.cc: libFuzzer target for the ELAN EAF reader.
// Any input may fail, but never crash or hang; errors name the file, and
// what reads is consistent: every time resolved in order, every referring
// annotation's reference on its parent tier. What reads is imported into an
// ANVIL annotation too (pb::ImportEaf, inferring the spec), which must
// succeed whenever there is a tier: what does not map is a warning.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <unordered_map>

#include "core/formats/eaf_import.h"
#include "core/formats/eaf_reader.h"
#include "core/skeleton/default_humanoid.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto doc = pb::ReadEaf(bytes, "fuzz.eaf");
  if (!doc) {
    if (doc.error().file != "fuzz.eaf") std::abort();
    return 0;
  }
  std::unordered_map<std::string_view, const pb::EafTier*> tier_of;
  for (const pb::EafTier& t : doc->tiers) {
    for (const pb::EafAnnotation& a : t.annotations) tier_of[a.id] = &t;
  }
  for (const pb::EafTier& t : doc->tiers) {
    if (!t.parent.empty() && doc->FindTier(t.parent) == nullptr) std::abort();
    for (const pb::EafAnnotation& a : t.annotations) {
      if (a.end_ms < a.start_ms || a.start_ms < 0) std::abort();
      if (!a.alignable && tier_of.at(a.ref)->id != t.parent) std::abort();
    }
  }
  static const pb::Skeleton skeleton = pb::DefaultHumanoid();
  pb::EafImportOptions options;
  options.skeleton = &skeleton;
  auto imported = pb::ImportEaf(*doc, options);
  if (!imported && !doc->tiers.empty()) std::abort();
  return 0;
}
