#include "protocols/mapping/hid_frame_decoder.h"

#include <utility>

namespace pb {

Result<HidFrameDecoder> HidFrameDecoder::Create(std::span<const uint8_t> report_descriptor,
                                                const DeviceMapping* mapping) {
  if (mapping) {
    auto d = MappedHidDecoder::Create(report_descriptor, *mapping);
    if (!d) return Fail(d.error());
    return HidFrameDecoder(std::move(*d));
  }
  auto d = PuppetDecoder::Create(report_descriptor);
  if (!d) return Fail(d.error());
  return HidFrameDecoder(std::move(*d));
}

Result<std::optional<PuppetFrame>> HidFrameDecoder::Feed(std::span<const uint8_t> report) {
  return std::visit([&](auto& d) { return d.Feed(report); }, impl_);
}

const PuppetLayout& HidFrameDecoder::layout() const {
  return std::visit([](const auto& d) -> const PuppetLayout& { return d.layout(); }, impl_);
}

bool HidFrameDecoder::directory_complete() const {
  if (const auto* p = std::get_if<PuppetDecoder>(&impl_)) return p->directory_complete();
  return true;
}

uint32_t HidFrameDecoder::directory_generation() const {
  if (const auto* p = std::get_if<PuppetDecoder>(&impl_)) return p->directory_generation();
  return 1;
}

const PuppetDecoderStats& HidFrameDecoder::stats() const {
  return std::visit([](const auto& d) -> const PuppetDecoderStats& { return d.stats(); }, impl_);
}

}  // namespace pb
