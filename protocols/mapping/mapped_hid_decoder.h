// protocols/mapping/mapped_hid_decoder.h: joystick-class HID reports ->
// puppet frames, through a mapping file.
//
// The host side of a DIY encoder board: Create() binds a DeviceMapping
// (mapping_file.h) to the board's report descriptor, and Feed() turns each
// input report into a PuppetFrame, the same value the posebridge profile
// decoder returns, so PuppetMapper and everything after it work unchanged.
// The layout is known at once (no joint directory): joints in the order the
// file first names them, each joint's DOFs in file order (they compose
// intrinsically, as the puppet profile's do), parents -1 (they come from
// the skeleton), and no parts or frame counter (PuppetLayout::parts is
// empty; frame_counter counts decoded frames).
//
// Every input report that carries a mapped value yields a frame with the
// latest value of every mapped input, once each report that carries one has
// been seen (a board that splits its axes over several report IDs). Reports
// shorter than the descriptor says, with an unknown report ID or with a
// mapped value outside its logical range are counted in stats() and
// returned as kCorrupt; they change no state (in particular no unwrap).
//
// Pure: no clock, no I/O. Thread safety: one thread at a time.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/result.h"
#include "protocols/hid/report_descriptor.h"
#include "protocols/mapping/mapping_file.h"
#include "protocols/puppet/puppet_decoder.h"
#include "protocols/puppet/puppet_profile.h"

namespace pb {

class MappedHidDecoder {
 public:
  // Parses `report_descriptor` and binds every usage of `mapping` to one
  // input value. Errors carry the mapping file's line and column: kNotFound
  // for a usage the descriptor lacks (the message lists the inputs it has),
  // kInvalidArgument for a usage that matches several values without
  // 'report' or 'instance', an empty logical range or a 'scale = physical'
  // on a field without a rotation unit. `mapping` is only read here.
  static Result<MappedHidDecoder> Create(std::span<const uint8_t> report_descriptor,
                                         const DeviceMapping& mapping);

  // Decodes one input report (report ID first when the device uses IDs).
  Result<std::optional<PuppetFrame>> Feed(std::span<const uint8_t> report);

  // Forgets the unwrap history (multi-turn axes start again within half a
  // turn of their zero) and which reports were seen.
  void Reset();

  const PuppetLayout& layout() const { return layout_; }
  const PuppetDecoderStats& stats() const { return stats_; }

 private:
  struct Input {
    HidField field;
    uint32_t index = 0;         // value index within the field
  };
  struct Axis {
    Input in;
    size_t dof = 0;             // index into layout_.dofs
    int sign = 1;
    std::optional<int64_t> zero;
    double offset_deg = 0.0;
    std::optional<double> scale_deg_per_unit;  // nullopt: physical
    MappingWrap wrap = MappingWrap::kNone;
    int64_t turn = 0;           // logical units per turn (unwrap)
    // Unwrap state.
    std::optional<int64_t> last_raw;
    int64_t unwrapped = 0;
  };
  struct Button {
    Input in;
    uint32_t bit = 0;           // puppet::kButton*
    bool held = false;          // its value was non-zero in the last report
  };

  MappedHidDecoder() = default;
  double RawDegrees(const Axis& a, int64_t logical) const;
  double AngleRad(const Axis& a, int64_t unwrapped) const;

  bool uses_report_ids_ = false;
  std::vector<HidReportInfo> reports_;   // input reports of the descriptor
  std::vector<uint8_t> mapped_reports_;  // report IDs that carry a mapped value
  std::vector<bool> seen_;               // per mapped_reports_
  std::vector<Axis> axes_;
  std::vector<Button> buttons_;
  PuppetLayout layout_;
  PuppetFrame frame_;
  PuppetDecoderStats stats_;
};

}  // namespace pb
