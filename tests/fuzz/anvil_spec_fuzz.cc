// tests/fuzz/anvil_spec_fuzz.cc: libFuzzer target for the ANVIL spec reader.
// Any input may fail, but never crash or hang; errors carry a position.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/formats/anvil_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto spec = pb::AnvilSpec::Parse(bytes, "fuzz.xml");
  if (!spec) {
    if (spec.error().file != "fuzz.xml") std::abort();
    return 0;
  }
  for (const pb::AnvilTrackSpec& t : spec->tracks()) {
    if (spec->FindTrack(t.name) == nullptr) std::abort();
  }
  return 0;
}
