// tests/fuzz/hid_recording_fuzz.cc: libFuzzer target for the hid-recorder
// text parser (protocols/hid/hid_recording.h).
//
// Any input may fail to parse, but must never crash or hang. Whatever parses
// must validate, serialize back byte for byte, and survive a regeneration
// (the writer's own output parses back to equal devices).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "protocols/hid/hid_recording.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto parsed = pb::ParseHidRecording(text, "fuzz");
  if (!parsed) {
    if (parsed.error().line < 1 || parsed.error().column < 1) std::abort();
    return 0;
  }
  if (!pb::ValidateHidRecording(*parsed)) std::abort();
  if (pb::SerializeHidRecording(*parsed) != text) std::abort();
  pb::HidRecording fresh = *parsed;
  fresh.source = nullptr;
  auto again = pb::ParseHidRecording(pb::SerializeHidRecording(fresh), "regenerated");
  if (!again || *again != *parsed) std::abort();
  return 0;
}
