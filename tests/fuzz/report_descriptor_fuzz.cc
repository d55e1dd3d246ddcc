// tests/fuzz/report_descriptor_fuzz.cc: libFuzzer target for the HID report
// descriptor parser and the puppet layout built on it.
//
// Any input may fail, but never crash, hang or read out of bounds. Whatever
// parses must give fields that extract within their reports.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "protocols/hid/report_descriptor.h"
#include "protocols/puppet/puppet_profile.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto parsed = pb::ParseReportDescriptor(std::span<const uint8_t>(data, size));
  if (!parsed) {
    if (parsed.error().byte_offset < 0 ||
        static_cast<size_t>(parsed.error().byte_offset) > size) {
      std::abort();
    }
    return 0;
  }
  for (const pb::HidField& f : parsed->fields) {
    const pb::HidReportInfo* r = parsed->FindReport(f.type, f.report_id);
    if (!r) std::abort();
    std::vector<uint8_t> payload((r->size_bits + 7) / 8, 0xA5);
    const uint32_t n = f.count < 64 ? f.count : 64;
    for (uint32_t i = 0; i < n; ++i) {
      if (f.bit_size >= 1 && f.bit_size <= 32 && !pb::ExtractField(f, payload, i)) std::abort();
    }
    (void)pb::ToPhysical(f, f.logical_max);
  }
  (void)pb::PuppetLayoutFromDescriptor(*parsed);
  return 0;
}
