// protocols/mapping/hid_frame_decoder.h: one decoder type for every HID
// puppet, profile or mapped.
//
// A HID device becomes joint angles in one of two ways: it speaks the
// posebridge puppet profile (PuppetDecoder, which learns everything from the
// device), or a mapping file says what its joystick axes mean
// (MappedHidDecoder). Devices that read HID reports (replays, hidapi) hold a
// HidFrameDecoder and do not care which one it is.
//
// Pure: no clock, no I/O. Thread safety: one thread at a time.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <variant>

#include "core/result.h"
#include "protocols/mapping/mapped_hid_decoder.h"
#include "protocols/mapping/mapping_file.h"
#include "protocols/puppet/puppet_decoder.h"

namespace pb {

class HidFrameDecoder {
 public:
  // With `mapping` null: the puppet profile (fails with kUnsupported, "not a
  // posebridge puppet", for any other device). Otherwise the mapping, bound
  // to this descriptor (fails as MappedHidDecoder::Create). `mapping` is
  // only read during the call.
  static Result<HidFrameDecoder> Create(std::span<const uint8_t> report_descriptor,
                                        const DeviceMapping* mapping);

  Result<std::optional<PuppetFrame>> Feed(std::span<const uint8_t> report);

  bool is_mapped() const { return std::holds_alternative<MappedHidDecoder>(impl_); }
  const PuppetLayout& layout() const;
  // A mapped layout is complete from the start (generation 1).
  bool directory_complete() const;
  uint32_t directory_generation() const;
  const PuppetDecoderStats& stats() const;

 private:
  explicit HidFrameDecoder(std::variant<PuppetDecoder, MappedHidDecoder> impl)
      : impl_(std::move(impl)) {}
  std::variant<PuppetDecoder, MappedHidDecoder> impl_;
};

}  // namespace pb
