// tests/fuzz/mapping_file_fuzz.cc: libFuzzer target for mapping files and
// the mapped HID decoder.
//
// The input is a mapping file. Parsing may reject it, but never crash; a
// rejection always names a line. A file that parses is bound to the AS5600
// test board's descriptor (tests/helpers/as5600_board.h) and, when it binds,
// fed reports cut from the same bytes: every frame has one finite angle per
// DOF of the layout.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "protocols/mapping/mapped_hid_decoder.h"
#include "protocols/mapping/mapping_file.h"
#include "tests/helpers/as5600_board.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<uint8_t> descriptor = pb::testing::As5600Descriptor();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto mapping = pb::ParseMappingFile(text, "fuzz.map");
  if (!mapping) {
    if (mapping.error().line < 1) std::abort();
    return 0;
  }
  auto decoder = pb::MappedHidDecoder::Create(descriptor, *mapping);
  if (!decoder) return 0;
  for (size_t pos = 0; pos < size; pos += 11) {
    std::vector<uint8_t> report(data + pos, data + std::min(size, pos + 11));
    if (!report.empty()) report[0] = 1;  // mostly the board's one report ID
    auto frame = decoder->Feed(report);
    if (!frame || !frame->has_value()) continue;
    const auto& angles = (*frame)->dof_angles_rad;
    if (angles.size() != decoder->layout().dofs.size()) std::abort();
    for (double a : angles) {
      if (!std::isfinite(a)) std::abort();
    }
  }
  return 0;
}
