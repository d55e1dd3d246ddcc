// tests/fuzz/puppet_decoder_fuzz.cc: libFuzzer target for the puppet report
// decoder, fed garbage reports for the default puppet's descriptor.
//
// The input is a sequence of reports, each prefixed by its length byte.
// Decoding may reject any of them, but never crash, and every frame it does
// return has finite angles inside each DOF's declared range.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "protocols/puppet/puppet_decoder.h"
#include "protocols/puppet/puppet_profile.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<uint8_t> descriptor =
      *pb::BuildPuppetDescriptor(pb::DefaultPuppetSpec());
  auto decoder = pb::PuppetDecoder::Create(descriptor);
  if (!decoder) std::abort();
  // Start from a named layout half of the time, so frames come out.
  if (size > 0 && (data[0] & 1)) {
    const auto pages = pb::EncodeDirectoryReports(pb::DefaultPuppetSpec());
    for (const auto& p : *pages) (void)decoder->Feed(p);
  }
  size_t pos = size > 0 ? 1 : 0;
  while (pos < size) {
    const size_t len = data[pos++];
    const size_t n = len < size - pos ? len : size - pos;
    auto frame = decoder->Feed(std::span<const uint8_t>(data + pos, n));
    pos += n;
    if (!frame || !frame->has_value()) continue;
    const auto& angles = (*frame)->dof_angles_rad;
    if (angles.size() != decoder->layout().dofs.size()) std::abort();
    for (size_t d = 0; d < angles.size(); ++d) {
      const auto& dof = decoder->layout().dofs[d];
      if (!std::isfinite(angles[d]) || angles[d] < dof.min_rad - 1e-9 ||
          angles[d] > dof.max_rad + 1e-9) {
        std::abort();
      }
    }
  }
  return 0;
}
